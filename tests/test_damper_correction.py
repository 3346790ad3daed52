"""The collision dampers' prediction correction (``ObstacleLimit.correct``,
``SelfCollisionLimit.correct``; redundancy.limits.damper, compiled/stages/limits.py): each
step predicts every damper row's next distance to first order, and the next step tightens
the row by the error it measures, so the floor d_s holds where the linear row alone lets a
turning link end a step short of it."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
from test_limits import _coal_min, _scenario

import redundancy as rd
from redundancy.compiled import layout as L
from redundancy.exceptions import InputError, ScenarioError
from redundancy.reference.distance import prim_distance

ROBOT = rd.robots.panda()
T0 = ROBOT.fk(ROBOT.home)
PATH = rd.Path.linear(T0[:3, 3], T0[:3, :3], T0[:3, 3] + [0.1, 0.2, -0.1], T0[:3, :3], 2.0)
DS = 0.01  # m: ObstacleLimit's default floor


def _controller(correct: bool, centre, velocity, radius, dt=0.01) -> rd.Controller:
    """The README's controller (QP, library defaults) with one ball."""
    ball = rd.MovingObstacle(
        rd.geometry.Sphere(list(centre), radius), soi_margin=0.03, motion=rd.Linear(list(velocity))
    )
    limits = [
        rd.JointPositionLimit(),
        rd.JointVelocityLimit(),
        rd.ObstacleLimit(correct=correct),
        rd.SelfCollisionLimit(correct=correct),
    ]
    tasks = [
        rd.PositionTask(PATH),
        # W_O = 1e3, the default under which the correction was measured (before 2026-12-21):
        # the hand then turns while it slides past the ball, the case the correction is for
        rd.OrientationTask(PATH, weight=1e3),
        rd.JointLimitTask(ROBOT.lower, ROBOT.upper, buffer=0.15),
        rd.ObstacleTask([ball]),
        rd.SelfCollisionTask(margin=0.04),
    ]
    damping = rd.VariableDamping(gain=0.5, maximum=20.0)
    return rd.Controller(ROBOT, tasks, damping, solver="qp", limits=limits, dt=dt)


def _run(ctrl: rd.Controller, steps: int = 250, coal: bool = False) -> tuple[float, float, int]:
    """(smallest arm-ball distance m, largest position error m, relaxed steps); with
    ``coal``, the distance is coal's at every configuration reached (independent of ours)."""
    q = ROBOT.home.copy()
    clear, ep, relaxed = np.inf, 0.0, 0
    for k in range(steps):
        t = 0.01 * k
        ctrl.update_obstacles(t)
        q += 0.01 * ctrl.step(q, t)
        ep = max(ep, ctrl.value("ep_norm"))
        relaxed += ctrl.value("relaxed") > 0
        if coal:
            ctrl.update_obstacles(t + 0.01)  # the ball where it is when q is reached
            clear = min(clear, _coal_min(ROBOT, q, ctrl.obst[0, :8])[0])
        else:
            clear = min(clear, ctrl.value("dmin_obstacle"))
    return clear, ep, relaxed


README_BALL = ((0.3, 0.4, 0.5), (0.0, -0.2, 0.0), 0.07)


def _seeded_balls(count: int, seed: int = 1):
    """Balls aimed at a point of the path at a random time, from a random direction, at
    0.1-0.3 m/s, radius 4-8 cm, kept only when they start at least 0.1 m from the arm."""
    rng = np.random.default_rng(seed)
    W = ROBOT.bodies_world(ROBOT.home)
    out = []
    while len(out) < count:
        tm = rng.uniform(0.5, 1.8)
        p = T0[:3, 3] + (tm / 2.0) * np.array([0.1, 0.2, -0.1])
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        r, v = rng.uniform(0.04, 0.08), rng.uniform(0.1, 0.3)
        c = p - u * v * tm
        row = np.array([0.0, *c, *c, r])
        if min(prim_distance(w, row)[0] for w in W) >= 0.1:
            out.append((c, u * v, r))
    return out


def test_correction_keeps_the_floor_on_the_readme_scene():
    off = _run(_controller(False, *README_BALL), coal=True)
    on = _run(_controller(True, *README_BALL), coal=True)
    assert off[2] == on[2] == 0  # feasible all along: the floor is promised
    assert off[0] < DS - 2e-4  # the linear row alone ends 0.37 mm short (measured)
    assert on[0] > DS - 2e-5
    assert abs(on[1] - off[1]) < 0.01 * off[1]  # tracking is not what pays for it


def test_correction_on_seeded_balls_crossing_the_path():
    """Held to more than the scene it was measured on: balls from other directions, speeds
    and sizes (2026-12-19: 12 such scenes, worst 0.375 mm short without, 0.048 mm with)."""
    short_without = 0
    for c, v, r in _seeded_balls(5):
        off = _run(_controller(False, c, v, r))
        on = _run(_controller(True, c, v, r))
        if on[2]:
            continue  # a relaxed step gives no floor to check
        assert on[0] > DS - 1e-4, (c, v, r, on)
        assert on[0] >= off[0] - 1e-6
        assert on[1] < 1.05 * off[1]
        short_without += off[0] < DS - 1e-4
    assert short_without >= 2  # the scenes do test the correction


def test_correction_absorbs_a_wrong_obstacle_velocity():
    """A sensor that reports the ball's position but half or none of its velocity
    (``move_obstacle``): the feed-forward is wrong, the prediction error says by how much."""
    c0, v, r = np.array(README_BALL[0]), np.array(README_BALL[1]), README_BALL[2]
    for scale, short in ((0.5, 4e-3), (0.0, 8e-3)):  # measured: 5.2 and 0.8 mm without
        res = {}
        for correct in (False, True):
            ctrl = _controller(correct, c0, v, r)
            q = ROBOT.home.copy()
            clear = np.inf
            for k in range(250):
                t = 0.01 * k
                ctrl.move_obstacle(0, c0 + t * v, scale * v)
                q += 0.01 * ctrl.step(q, t)
                clear = min(clear, ctrl.value("dmin_obstacle"))
            res[correct] = clear
        assert res[False] < DS - short  # the damper trusts the velocity it is told
        assert res[True] > DS - 1e-4, (scale, res)  # measured 9.999 and 9.967 mm


def test_compiled_correction_equals_the_reference():
    pytest.importorskip("qpsolvers")
    ctrl = _controller(True, *README_BALL)
    q = ROBOT.home.copy()
    corrected = 0
    worst = 0.0
    for k in range(150):
        t = 0.01 * k
        ctrl.update_obstacles(t)
        obst, prev = ctrl.obst.copy(), ctrl.qd.copy()
        pred = ctrl.predicted_distances(t)
        qd = ctrl.step(q, t).copy()
        cfg = rd.Configuration(ROBOT, q)
        kw = dict(dt=0.01, qd_prev=prev, obst=obst)
        args = (cfg, ctrl.tasks, ctrl.damping, t, ctrl.limits)
        ref, _ = rd.solve_limited(*args, **kw, predicted=pred)
        plain, _ = rd.solve_limited(*args, **kw)
        scale = max(1.0, float(np.max(np.abs(ref))))
        worst = max(worst, float(np.max(np.abs(qd - ref))) / scale)
        corrected += float(np.max(np.abs(ref - plain))) > 1e-6
        q += 0.01 * qd
    assert worst < 1e-7
    assert corrected > 10  # the correction changed the step, and the reference agreed


def test_prediction_is_the_next_distance_to_first_order():
    """The stored prediction d + dt (r q_dot + u^T v) against the distance the next step
    measures: close (second-order in dt), and only for consecutive steps."""
    ctrl = _controller(True, *README_BALL)
    q = ROBOT.home.copy()
    compared = 0
    for k in range(120):
        t = 0.01 * k
        ctrl.update_obstacles(t)
        pred = ctrl.predicted_distances(t)
        q += 0.01 * ctrl.step(q, t)
        if pred is None:
            assert k == 0
            continue
        o = ctrl.obst.shape[0]
        for row in ctrl.lim:
            if row[0] == L.C_OBST and np.isfinite(pred[int(row[1]) * o + int(row[2])]):
                assert abs(row[3] - pred[int(row[1]) * o + int(row[2])]) < 1e-3
                compared += 1
    assert compared > 20
    assert ctrl.predicted_distances(1.19 + 0.01) is not None
    assert ctrl.predicted_distances(1.19 + 0.03) is None  # not the next step
    ctrl.reset()
    assert ctrl.predicted_distances(1.2) is None
    ctrl.step(q, 1.2)
    ctrl.dt = 0.02  # a prediction for the old period no longer applies
    assert ctrl.predicted_distances(1.21) is None
    with pytest.raises(InputError, match="^t"):
        ctrl.predicted_distances("soon")


def test_correct_flag_checked_in_python_and_scenarios(tmp_path):
    with pytest.raises(InputError, match="correct"):
        rd.ObstacleLimit(correct=1)
    with pytest.raises(InputError, match="correct"):
        rd.SelfCollisionLimit(correct="no")
    ctrl = _controller(False, *README_BALL)
    assert ctrl.prm[L.P_LOCORR] == 0.0 and ctrl.prm[L.P_LSCORR] == 0.0
    base = _scenario('[solver]\nmode = "qp"\n[limits.self_collision]\n')
    sc = rd.build_scenario(tomllib.loads(base + "correct = false\n"), tmp_path)
    assert sc.controller.limits[0].correct is False
    assert sc.controller.prm[L.P_LSCORR] == 0.0
    sc = rd.build_scenario(tomllib.loads(base), tmp_path)
    assert sc.controller.limits[0].correct is True
    assert sc.controller.prm[L.P_LSCORR] == 1.0
    with pytest.raises(ScenarioError) as err:
        rd.build_scenario(tomllib.loads(base + 'correct = "yes"\n'), tmp_path)
    assert "limits.self_collision.correct" in str(err.value) and "\n" not in str(err.value)
