"""The trial's case: the Panda with the pose tasks only, diagnostics off, fixed damping, WDLS
(``benchmarks/bench_step.py``'s "pose" case), and the buffers its controller packs."""

from __future__ import annotations

import numpy as np


def controller():
    """The controller, its kernel's arguments (buf, idx, q, t) and the library's kernel."""
    import redundancy as rd
    from redundancy.compiled.step import step

    robot = rd.robots.panda()
    T0 = robot.fk(robot.home)
    path = rd.Path.linear(T0[:3, 3], T0[:3, :3], T0[:3, 3] + [0.1, 0.1, -0.05], T0[:3, :3], 2.0)
    tasks = [rd.PositionTask(path, 1e7, 10.0), rd.OrientationTask(path, 10.0, 10.0)]
    ctrl = rd.Controller(robot, tasks, rd.FixedDamping(1.0), diagnostics=False)
    rd.wait_compiled()
    q = robot.home + 0.05
    return ctrl, ctrl._buf, ctrl._idx, q, 0.5, step


def configurations(robot_n: int = 7, count: int = 50, seed: int = 0) -> list[np.ndarray]:
    """Joint vectors and times for the agreement check: around home, and far from it."""
    import redundancy as rd

    robot = rd.robots.panda()
    rng = np.random.default_rng(seed)
    qs = [robot.home + 0.05]
    for k in range(count):
        scale = 0.3 if k % 2 else 2.0
        qs.append(robot.home + scale * rng.standard_normal(robot_n))
    return qs
