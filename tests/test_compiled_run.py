"""A whole run in compiled chunks (obstacle motions, step, Euler, logging) against the Python
loop (the reference), and the compiled obstacle motions against :mod:`redundancy.motion`."""

from __future__ import annotations

import numpy as np
import pytest

import redundancy as rd
from redundancy.compiled import layout as L
from redundancy.reproduce import scenario_dir
from redundancy.simulation import simulate
from redundancy.tasks.obstacles import obstacle_rows

SCENARIOS = sorted(p.stem for p in scenario_dir().glob("*.toml"))


@pytest.mark.parametrize("name", SCENARIOS)
def test_compiled_run_equals_python_loop(name):
    runs = []
    for compiled in (True, False):
        sc = rd.load_scenario(scenario_dir() / f"{name}.toml")
        runs.append(
            simulate(
                sc.controller,
                sc.q0,
                min(sc.duration, 1.5),
                sc.dt,
                max_position_error=sc.max_position_error,
                compiled=compiled,
            )  # fmt: skip
        )
    a, b = runs
    assert len(a) == len(b) and a.stop_reason == b.stop_reason and a.active == b.active
    for col in a.columns:
        np.testing.assert_allclose(a.columns[col], b.columns[col], rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.frames, b.frames, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.obstacles, b.obstacles, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.critical, b.critical, rtol=0, atol=1e-12)


def test_compiled_run_stops_like_the_loop():
    """A diverging run (huge gain) stops at the same step with the same reason."""
    sc = rd.load_scenario(scenario_dir() / "fig3_12ab.toml")
    out = []
    for compiled in (True, False):
        sc = rd.load_scenario(scenario_dir() / "fig3_12ab.toml")
        for task in sc.controller.tasks:
            if isinstance(task, rd.PositionTask):
                sc.controller.prm[L.P_KP] = 1e6
        out.append(simulate(sc.controller, sc.q0, sc.duration, sc.dt, compiled=compiled))
    assert out[0].stop_reason and out[0].stop_reason == out[1].stop_reason
    assert len(out[0]) == len(out[1])


MOTIONS = [
    rd.Static(),
    rd.Linear([0.1, -0.2, 0.05]),
    rd.Linear([0.3, 0.0, -0.1], t_start=0.25, t_stop=0.9),
    rd.Waypoints([0.0, 0.3, 0.31, 1.2], [[0, 0, 0], [0.1, 0, 0], [0.1, 0.2, 0], [0, 0, 0.3]]),
    rd.Waypoints([0.5, 1.0], [[0.0, 0.1, 0.0], [0.2, 0.0, 0.0]]),
    rd.Periodic([0.05, 0.1, 0.0], 0.7, 0.3),
]


def test_compiled_motions_equal_python():
    robot = rd.robots.panda()
    T0 = robot.fk(robot.home)
    obstacles = [
        rd.MovingObstacle(rd.geometry.Sphere([0.4, 0.1 * k, 0.5], 0.05), soi_margin=0.02, motion=m)
        for k, m in enumerate(MOTIONS)
    ]
    tasks = [
        rd.PositionTask(rd.Path.hold(T0[:3, 3], T0[:3, :3]), 1e3, 1.0),
        rd.ObstacleTask(obstacles, weight=1e3),
    ]
    ctrl = rd.Controller(robot, tasks)
    assert ctrl._motions is not None
    for t in np.concatenate([np.linspace(-0.2, 2.0, 301), [0.25, 0.3, 0.31, 0.9, 1.2, 0.5, 1.0]]):
        ctrl.update_obstacles(float(t))
        np.testing.assert_array_equal(ctrl.obst, obstacle_rows(obstacles, float(t)))


def test_a_motion_of_ones_own_runs_the_python_loop():
    class Spin:
        def offset(self, t):
            return np.array([0.1 * np.cos(t), 0.1 * np.sin(t), 0.0])

        def velocity(self, t):
            return np.array([-0.1 * np.sin(t), 0.1 * np.cos(t), 0.0])

    robot = rd.robots.panda()
    T0 = robot.fk(robot.home)
    ob = rd.MovingObstacle(
        rd.geometry.Sphere([0.5, 0.0, 0.4], 0.05), soi_margin=0.02, motion=Spin()
    )
    tasks = [rd.PositionTask(rd.Path.hold(T0[:3, 3], T0[:3, :3]), 1e3, 1.0), rd.ObstacleTask([ob])]
    ctrl = rd.Controller(robot, tasks)
    assert ctrl._motions is None
    res = simulate(ctrl, robot.home, 0.2, 0.01)
    assert res.completed
    np.testing.assert_allclose(
        res.obstacles[-1][0, 1:4], [0.5 + 0.1 * np.cos(0.2), 0.1 * np.sin(0.2), 0.4]
    )
