"""simulate() never reports a run whose floors gave way as a clean one in silence: one
LimitWarning per run, with the numbers, when a hard limit was relaxed or a pair penetrated
(the task-stack issue, part 4); none for a clean run."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import redundancy as rd

ROBOT = rd.robots.panda()


def _run(solver: str, velocity, centre=(0.3, 0.4, 0.5)):
    T0 = ROBOT.fk(ROBOT.home)
    path = rd.Path.linear(T0[:3, 3], T0[:3, :3], T0[:3, 3] + [0.1, 0.2, -0.1], T0[:3, :3], 2.0)
    ball = rd.MovingObstacle(rd.geometry.Sphere(list(centre), 0.07), soi_margin=0.03,
                             motion=rd.Linear(velocity))  # fmt: skip
    tasks = [rd.PositionTask(path), rd.OrientationTask(path), rd.ObstacleTask([ball])]
    ctrl = rd.Controller(ROBOT, tasks, solver=solver)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = rd.simulate(ctrl, ROBOT.home, 2.0)
    return res, [w for w in caught if issubclass(w.category, rd.LimitWarning)]


def test_penetration_warns_once_with_the_depth():
    res, caught = _run("wdls", [0.0, -0.2, 0.0])  # the book's scheme: the ball goes in
    depth = -float(np.min(res.columns["dmin_obstacle"]))
    assert res.completed and depth > 0.01
    assert len(caught) == 1
    msg = str(caught[0].message)
    assert "penetrated" in msg and f"obstacle {-1e3 * depth:.1f} mm" in msg


def test_relaxation_warns_once_with_its_size():
    W = ROBOT.bodies_world(ROBOT.home)
    inside = 0.5 * (W[2, 1:4] + W[2, 4:7])  # a standing ball on the upper arm: in contact
    res, caught = _run("qp", [0.0, 0.0, 0.0], inside)
    relax = float(np.nanmax(res.columns["relaxed"]))
    assert relax > 0.0
    assert len(caught) == 1 and f"largest {relax:.3g}" in str(caught[0].message)


@pytest.mark.parametrize("solver", ["qp"])
def test_a_clean_run_does_not_warn(solver):
    res, caught = _run(solver, [0.0, -0.2, 0.0])
    assert np.min(res.columns["dmin_obstacle"]) > 0.0
    assert np.nanmax(res.columns["relaxed"]) == 0.0 and caught == []
