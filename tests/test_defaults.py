"""The defaults a user gets without choosing (docs/design.md, "Choosing weights"): pose-task
gains min(100, 1/dt) 1/s, collision dampers closing 20 (obstacles) or 25 (self pairs) 1/s of
their gap, and, in QP mode, a JointLimitTask given no weight weighed 0 under a
JointPositionLimit. Each is checked in the compiled step against explicit values and, in QP
mode, against the numpy reference at a period where the defaults change."""

from __future__ import annotations

import numpy as np
import pytest

import redundancy as rd
from redundancy.compiled import layout as L
from redundancy.exceptions import InputError
from redundancy.limits import (
    JointPositionLimit,
    JointVelocityLimit,
    ObstacleLimit,
    SelfCollisionLimit,
)
from redundancy.random_scenes import crossing_scene
from redundancy.solver import qp_tasks, tasks_at_period

ROBOT = rd.robots.panda()


def _path():
    T0 = ROBOT.fk(ROBOT.home)
    return rd.Path.linear(T0[:3, 3], T0[:3, :3], T0[:3, 3] + [0.1, 0.1, -0.1], T0[:3, :3], 1.0)


def _first_steps(tasks, steps=20, **kw):
    """q_dot of the first ``steps`` steps (rad/s), the arm moved by them."""
    c = rd.Controller(ROBOT, tasks, rd.FixedDamping(1.0), **kw)
    q, out = ROBOT.home.copy(), []
    for k in range(steps):
        c.update_obstacles(k * c.dt)
        out.append(c.step(q, k * c.dt).copy())
        q += c.dt * out[-1]
    return np.array(out)


def test_pose_gain_default_is_dead_beat_and_follows_the_period():
    path = _path()
    free = [rd.PositionTask(path), rd.OrientationTask(path)]
    assert free[0].gain == free[1].gain == 100.0 and not free[0].gain_given
    c = rd.Controller(ROBOT, free)
    assert (c.prm[L.P_KP], c.prm[L.P_KO]) == (100.0, 100.0)  # dt = 10 ms: K dt = 1
    c.dt = 0.04
    assert (c.prm[L.P_KP], c.prm[L.P_KO]) == (25.0, 25.0)  # 1/dt: never K dt > 1
    c.dt = 0.001
    assert (c.prm[L.P_KP], c.prm[L.P_KO]) == (100.0, 100.0)
    given = rd.Controller(ROBOT, [rd.PositionTask(path, gain=50.0), rd.OrientationTask(path)])
    given.dt = 0.04
    assert (given.prm[L.P_KP], given.prm[L.P_KO]) == (50.0, 25.0)  # a gain given is kept
    # the step at dt = 40 ms with the default equals the step with K = 25 given, not K = 100
    for solver in ("wdls", "qp"):
        kw = {"solver": solver, "dt": 0.04}
        a = _first_steps(free, **kw)
        b = _first_steps([rd.PositionTask(path, gain=25.0), rd.OrientationTask(path, gain=25.0)],
                         **kw)  # fmt: skip
        c100 = _first_steps([rd.PositionTask(path, gain=100.0),
                             rd.OrientationTask(path, gain=100.0)], **kw)  # fmt: skip
        assert np.max(np.abs(a - b)) < 1e-12
        assert np.max(np.abs(a - c100)) > 1e-3
    assert [t.gain for t in tasks_at_period(free, 0.04)] == [25.0, 25.0]


def test_damper_speed_default_is_a_rate_and_follows_the_period():
    obs, slf = ObstacleLimit(), SelfCollisionLimit()
    assert obs.speed == pytest.approx(20.0 * (0.10 - 0.01)) and not obs.speed_given
    assert slf.speed == pytest.approx(25.0 * (0.05 - 0.005))
    assert ObstacleLimit(safety=0.02, influence=0.07).speed == pytest.approx(20.0 * 0.05)
    assert obs.at_period(0.01) is obs  # 20 % of the gap per step: kept
    long = obs.at_period(0.05)  # 100 % per step would be unstable: half the bound
    assert long.speed == pytest.approx(0.5 * 0.09 / 0.05) and not long.speed_given
    fixed = ObstacleLimit(speed=0.5)
    assert fixed.speed_given and fixed.at_period(0.05) is fixed
    with pytest.raises(InputError, match="speed"):
        ObstacleLimit(speed=5.0).check_period(0.05)
    # a controller at 50 ms builds with the defaults and packs the lowered speeds; back at
    # 10 ms they return to the default rate
    scene = crossing_scene(ROBOT, 3, speed=(0.2, 0.3))
    limits = [JointPositionLimit(), JointVelocityLimit(), obs, slf]
    c = rd.Controller(ROBOT, scene.tasks, solver="qp", limits=limits, dt=0.05)
    assert c.prm[L.P_LOXI] == pytest.approx(0.9) and c.prm[L.P_LSXI] == pytest.approx(0.45)
    c.dt = 0.01
    assert c.prm[L.P_LOXI] == pytest.approx(1.8) and c.prm[L.P_LSXI] == pytest.approx(1.125)
    assert obs.speed == pytest.approx(1.8)  # the user's limit is not changed


@pytest.mark.parametrize("dt", [0.01, 0.04])
def test_defaults_in_the_compiled_step_equal_the_reference(dt):
    """Default gains and damper speeds at a period where they change (40 ms) and at 10 ms:
    the compiled QP step equals the numpy reference (which resolves them the same way)."""
    pytest.importorskip("daqp")
    from test_limits import _run_against_reference

    scene = crossing_scene(ROBOT, 5, speed=(0.1, 0.2))
    path = scene.tasks[0].path
    tasks = [rd.PositionTask(path), rd.OrientationTask(path), *scene.tasks[2:]]
    limits = [JointPositionLimit(), JointVelocityLimit(), ObstacleLimit(), SelfCollisionLimit()]
    worst, _, rows = _run_against_reference(ROBOT, tasks, limits, int(1.5 / dt), dt=dt)
    assert worst < 1e-7 and rows > 5


def test_joint_limit_task_given_no_weight_is_off_under_the_position_limit():
    path = _path()
    lo, hi = ROBOT.lower, ROBOT.upper
    free = rd.JointLimitTask(lo, hi, buffer=0.8)
    given = rd.JointLimitTask(lo, hi, buffer=0.8, weight=100.0)
    assert free.weight[0] == given.weight[0] == 100.0
    assert not free.weight_given and given.weight_given
    pose = [rd.PositionTask(path), rd.OrientationTask(path)]

    def jw(task, **kw):
        c = rd.Controller(ROBOT, [*pose, task], **kw)
        return float(c.prm[L.P_SCALARS + L.B_JW * ROBOT.n])

    assert jw(free, solver="qp") == 0.0  # default limits include the position limit
    assert jw(given, solver="qp") == 100.0
    assert jw(free) == 100.0  # WDLS: the soft task is the only joint-limit avoidance
    assert jw(free, solver="qp", limits=[JointVelocityLimit()]) == 100.0
    assert [t.weight[0] for t in qp_tasks([free, given], [JointPositionLimit()])] == [0.0, 100.0]
    # the step: with a joint inside its 0.8 rad buffer, weightless = no task; given differs
    q0 = ROBOT.home.copy()
    assert np.any((q0 - lo < 0.8) | (hi - q0 < 0.8))
    a = _first_steps([*pose, free], solver="qp")
    b = _first_steps(pose, solver="qp")
    g = _first_steps([*pose, given], solver="qp")
    assert np.max(np.abs(a - b)) < 1e-12
    assert np.max(np.abs(a - g)) > 1e-6


def test_scenario_files_get_the_same_defaults():
    """A scenario file without a pose gain or a damper speed gets the library's defaults
    (the shipped files give both; here they are taken out)."""
    import tomllib

    from redundancy.reproduce import scenario_dir
    from redundancy.scenario import build_scenario

    raw = tomllib.loads((scenario_dir() / "fig3_17_w1e-5_qp.toml").read_text())
    assert raw["tasks"]["position"].pop("gain") != min(100.0, 1.0 / raw["dt"])
    raw["limits"]["obstacles"].pop("speed")
    sc = build_scenario(raw, scenario_dir(), "no-gains.toml")
    c = sc.controller
    k = min(100.0, 1.0 / sc.dt)
    assert c.prm[L.P_KP] == k
    span = 0.1 - 0.01  # the file's d_i - d_s, 100 mm and 10 mm
    assert c.prm[L.P_LOXI] == pytest.approx(min(20.0 * span, 0.5 * span / sc.dt))
    given = build_scenario(
        tomllib.loads((scenario_dir() / "fig3_17_w1e-5_qp.toml").read_text()), scenario_dir()
    )
    assert given.controller.prm[L.P_LOXI] == pytest.approx(0.5)  # 500 mm/s as written
