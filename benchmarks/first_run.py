"""First run and warm start of the README's QP controller (docs/performance.md, "First run").

Each measurement is a fresh Python process running the README block (import, Panda, path,
moving ball, the QP controller, 200 steps of 10 ms): with an empty ``NUMBA_CACHE_DIR``
("cold", once per first-run mode: ``interpret``, the default, and ``compile``), then with
that cache filled ("warm"). Printed: seconds to the first step, to the end of the 200 steps,
and (interpret) until the compiled kernels took over, with the run's clearance and final
position error, which the two modes must share.

    python benchmarks/first_run.py [--repeats 1] [--warm 3]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap

CHILD = textwrap.dedent(
    """
    import json, sys, time
    t0 = time.perf_counter()
    import numpy as np
    import redundancy as rd
    from redundancy.compiled import warmup
    t_import = time.perf_counter() - t0
    robot = rd.robots.panda()
    T0 = robot.fk(robot.home)
    path = rd.Path.linear(T0[:3, 3], T0[:3, :3], T0[:3, 3] + [0.1, 0.2, -0.1], T0[:3, :3], 2.0)
    ball = rd.MovingObstacle(rd.geometry.Sphere([0.3, 0.4, 0.5], 0.07), soi_margin=0.03,
                             motion=rd.Linear([0.0, -0.2, 0.0]))
    ctrl = rd.Controller(robot, [
        rd.PositionTask(path), rd.OrientationTask(path),
        rd.JointLimitTask(robot.lower, robot.upper, buffer=0.15),
        rd.ObstacleTask([ball], schedule="smooth"), rd.SelfCollisionTask(margin=0.04),
    ], rd.VariableDamping(gain=0.5, maximum=20.0), solver="qp")
    q = robot.home.copy()
    clearance = float("inf")
    first = None
    for k in range(200):
        t = 0.01 * k
        ctrl.update_obstacles(t)
        q += 0.01 * ctrl.step(q, t)
        first = first or time.perf_counter() - t0
        clearance = min(clearance, ctrl.value("dmin_obstacle"))
    loop = time.perf_counter() - t0
    interp = warmup.interpreting()
    while warmup.interpreting():
        time.sleep(0.1)
    switch = time.perf_counter() - t0 if interp else None
    while warmup.run_pending():
        time.sleep(0.1)
    print(json.dumps(dict(import_s=t_import, first_step_s=first, loop_s=loop, switch_s=switch,
                          clearance_mm=1e3 * clearance, ep_mm=1e3 * ctrl.value("ep_norm"))))
    """
)


def run(cache: str, mode: str) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, REDUNDANCY_FIRST_RUN=mode)
    env.pop("REDUNDANCY_BACKGROUND_COMPILE", None)
    out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True,
                         text=True, timeout=1800)  # fmt: skip
    if out.returncode:
        sys.exit(f"child failed:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def show(label: str, r: dict) -> None:
    sw = f"{r['switch_s']:6.1f}" if r["switch_s"] is not None else "     -"
    print(f"{label:<18} import {r['import_s']:5.2f}  first step {r['first_step_s']:6.2f}  "
          f"200 steps {r['loop_s']:6.2f}  compiled from {sw} s  clearance "
          f"{r['clearance_mm']:.3f} mm  e_P {r['ep_mm']:.4f} mm")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1, help="cold runs per mode")
    ap.add_argument("--warm", type=int, default=3, help="warm runs after the last cold one")
    args = ap.parse_args()
    for _ in range(args.repeats):
        for mode in ("interpret", "compile"):
            with tempfile.TemporaryDirectory() as cache:
                show(f"cold, {mode}", run(cache, mode))
                if mode == "compile":
                    for _ in range(args.warm):
                        show("warm", run(cache, mode))


if __name__ == "__main__":
    main()
