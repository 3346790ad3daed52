"""Quantities held to their formula, not only checked to be safe (issue 24, "Tests that would
not notice a bug"): an outside mutation run found four one-line bugs that every test passed.

* the collision damper's bound -xi (d - d_s) / (d_i - d_s), per row of a real step, with the
  row's own distance (and the Python twin :meth:`Damper.lower_bound`);
* the position limit's braking bound (the discrete braking curve of the step form, since
  issue 24 "Hard limits where they could hold"): where it is the active bound, the compiled
  joint interval ends exactly there, the arm uses its whole braking distance, and the
  acceleration limit never has to give way to it;
* a step's ``relaxed`` when a joint interval and dampers both give way: the largest of all;
* ``redundancy verify`` on a corrupted log: q that does not follow from q_dot (Euler), and
  edited frames, each alone, must make it disagree.

Each was checked by applying the mutant by hand (docs/testing.md lists them).
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

import redundancy as rd
from redundancy.limits.damper import Damper
from redundancy.reproduce import scenario_dir

# one pytest-xdist worker runs the whole module: one logged run for the module
pytestmark = pytest.mark.xdist_group("test_exactness")

DT = 0.01


def _ball_scene(limits, velocity=(0.0, 0.0, 0.0), offset=0.12, q=None):
    """The Panda at home, holding its pose, a ball beside frame 4; one step at t = 0."""
    robot = rd.robots.panda()
    p = robot.frames(robot.home)[4, :3, 3]
    ball = rd.MovingObstacle(rd.geometry.Sphere(p + [0.0, offset, 0.0], 0.05), soi_margin=0.03,
                             motion=rd.Linear(list(velocity)))
    T0 = robot.fk(robot.home)
    path = rd.Path.hold(T0[:3, 3], T0[:3, :3])
    ctrl = rd.Controller(robot, [rd.PositionTask(path), rd.OrientationTask(path),
                                 rd.ObstacleTask([ball])],
                         rd.FixedDamping(1.0), solver="qp", limits=limits)
    ctrl.update_obstacles(0.0)
    ctrl.step(robot.home.copy() if q is None else q, 0.0)
    return robot, ctrl


# ------------------------------------------------------------------ (a) the damper's bound
OBST = dict(safety=0.02, influence=0.12, speed=0.6)
SELF = dict(safety=0.01, influence=0.06, speed=0.4)


def _expected(d, safety, influence, speed):
    return -speed * (d - safety) / (influence - safety)


def test_damper_rows_of_a_step_hold_their_formula():
    """Every damper row of a real step: lower = -xi (d - d_s) / (d_i - d_s) at the row's own
    d (a standing ball: no feed-forward; the first step: no correction). d_s > 0 here, so
    the normalisation by d_i instead of d_i - d_s shows."""
    limits = [rd.JointPositionLimit(), rd.JointVelocityLimit(),
              rd.ObstacleLimit(**OBST), rd.SelfCollisionLimit(**SELF)]
    _, ctrl = _ball_scene(limits)
    rows = [r for r in ctrl.limit_rows() if r.kind != "joint"]
    kinds = {r.kind for r in rows}
    assert kinds == {"obstacle", "self"}, kinds  # both kinds of row exercised
    for r in rows:
        prm = OBST if r.kind == "obstacle" else SELF
        assert r.value < prm["influence"]
        want = _expected(r.value, **prm)
        assert r.lower == pytest.approx(want, rel=1e-12, abs=1e-15), (r, want)
        assert r.upper == np.inf
    # rows on both sides of d_s: an approach speed allowed, and a push-out
    assert any(r.value > OBST["safety"] for r in rows if r.kind == "obstacle")
    assert any(r.value < OBST["safety"] for r in rows if r.kind == "obstacle")


def test_damper_lower_bound_twin_holds_its_formula():
    d = np.array([-0.01, 0.0, 0.005, 0.02, 0.07, 0.119])
    for prm in (OBST, SELF):
        got = Damper(prm["safety"], prm["influence"], prm["speed"]).lower_bound(d)
        np.testing.assert_allclose(got, _expected(d, **prm), rtol=1e-14, atol=1e-16)
    # at d_s the bound is 0, at d_i it is -xi
    dm = Damper(**OBST)
    assert dm.lower_bound(OBST["safety"]) == 0.0
    assert dm.lower_bound(OBST["influence"]) == pytest.approx(-OBST["speed"], rel=1e-14)


# ------------------------------------------------------------------ (b) the braking bound
def _braking(room, a, gain):
    """The step form's discrete braking bound (rad/s): v (v + a dt) = 2 a (room - c a dt^2),
    c = (2 - g)^2 / (8 g^2); 0 within c a dt^2 of the limit."""
    a = a * (1.0 - 1e-9)  # the curve's deceleration, a hair inside the limit
    r = room - (2.0 - gain) ** 2 / (8.0 * gain * gain) * a * DT * DT
    if r <= 0.0:
        return 0.0
    h = 0.5 * a * DT
    return float(np.sqrt(h * h + 2.0 * a * r) - h)


@pytest.mark.parametrize("a", [4.0, 13.05, 50.0])
def test_position_limit_lets_the_joint_use_its_whole_braking_distance(a):
    """Joint 1 driven at its upper limit under an acceleration limit a: in every step where
    the braking bound is the tightest of the joint's bounds (speed, position step,
    acceleration window around the last q_dot), the compiled interval's upper end is exactly
    it; the joint ends at the limit, not short of it; and no step has to give up the
    acceleration limit for the position limit (with the continuous sqrt(2 a room) of before
    issue 24, the step where the step form takes over asked up to 2 a dt of braking: the
    acceleration limit was relaxed by up to a dt, in 49 of 100 Panda and 7 of 100 REDIESTRO
    scenes of benchmarks/crossing_scenes.py --acceleration)."""
    robot = rd.robots.panda()
    gain = 0.95
    limits = [rd.JointPositionLimit(gain=gain), rd.JointVelocityLimit(),
              rd.JointAccelerationLimit(acceleration=a)]
    ctrl = rd.Controller(robot, [rd.JointTask([0], [robot.upper[0] + 1.0], weight=1e3,
                                              gain=10.0)],
                         rd.FixedDamping(1.0), solver="qp", limits=limits)
    q = robot.home.copy()
    q[0] = robot.upper[0] - 1.5
    prev = np.zeros(robot.n)
    braking = 0
    for k in range(300):
        qd = ctrl.step(q, k * DT).copy()
        row = ctrl.limit_rows()[0]
        assert row.kind == "joint" and row.i == 0 and row.value == q[0]
        assert row.relaxation == 0.0 and ctrl.value("relaxed") == 0.0, (k, row)
        assert abs(qd[0] - prev[0]) <= a * DT * (1 + 1e-12), k
        room = robot.upper[0] - q[0]
        bounds = {"speed": robot.velocity[0], "position": gain * room / DT,
                  "acceleration": prev[0] + a * DT,
                  "braking": _braking(room, a, gain) if room > 0 else np.inf}
        if min(bounds, key=bounds.get) == "braking" and bounds["braking"] < 0.99 * min(
            bounds["speed"], bounds["acceleration"]
        ):
            braking += 1
            assert row.upper == pytest.approx(bounds["braking"], rel=1e-12), (k, row, bounds)
            assert qd[0] == pytest.approx(row.upper, rel=1e-9)  # and the arm uses it
        prev = qd
        q = q + DT * qd
    assert braking >= 10  # the braking bound was the active one over a real stretch
    assert 0.0 <= robot.upper[0] - q[0] < 1e-3, robot.upper[0] - q[0]  # it reaches the limit


def test_braking_bound_is_consistent_with_the_acceleration_limit():
    """The step form's braking bound B and the acceleration limit together: from every room
    and every speed B allows, the next step's bound min(B, g room / dt) is at most a dt lower
    (so a joint on its braking curve never needs the acceleration limit relaxed), for gains
    0.05 ... 1; B never exceeds the continuous sqrt(2 a room) (no limit loosened)."""
    from redundancy.limits.joint_interval import braking_bound

    a = 10.0
    for gain in (0.05, 0.3, 0.95, 1.0):
        room = np.concatenate([np.linspace(0.0, 0.05, 20001), np.geomspace(0.05, 10.0, 2001)])
        for r in room:
            v = min(gain * r / DT, braking_bound(r, a, DT, gain))
            assert v <= np.sqrt(2 * a * r) + 1e-12
            r2 = r - DT * v
            nxt = min(gain * r2 / DT, braking_bound(r2, a, DT, gain))
            assert nxt >= v - a * DT - 1e-9, (gain, r, v, nxt)


# ------------------------------------------------------------------ (c) relaxed: the largest
def test_relaxed_is_the_largest_of_the_joint_and_damper_relaxations():
    """Joint 2 started 1 rad past its upper limit (position against speed: the interval gives
    way by 0.95 / dt - v) while the arm is in itself and a ball comes at 20 m/s (dampers
    that cannot hold): value('relaxed') is the largest relaxation of every row, joint
    rows included."""
    robot = rd.robots.panda()
    q = robot.home.copy()
    q[1] = robot.upper[1] + 1.0
    _, ctrl = _ball_scene(None, velocity=(0.0, -20.0, 0.0), offset=0.07, q=q)
    rows = ctrl.limit_rows()
    joint = max(r.relaxation for r in rows if r.kind == "joint")
    damper = max(r.relaxation for r in rows if r.kind != "joint")
    assert joint > 0.0 and damper > 0.0, (joint, damper)  # both gave way
    assert joint == pytest.approx(0.95 * 1.0 / DT - robot.velocity[1], rel=1e-12)
    assert ctrl.value("relaxed") == max(joint, damper)
    assert ctrl.value("qp_status") == 1.0
    assert {r.kind for r in ctrl.relaxed()} >= {"joint"} and len(ctrl.relaxed()) >= 2


# ------------------------------------------------------------------ (d) verify disagrees
@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A short logged run (0.5 s of panda_track, no figures), verified once as it is."""
    pytest.importorskip("pinocchio")
    pytest.importorskip("coal")
    import redundancy.outputs.plots as plots
    from redundancy.cli import main

    base = tmp_path_factory.mktemp("exact")
    text = (scenario_dir() / "panda_track.toml").read_text()
    f = base / "short.toml"
    f.write_text(text.replace("dt = 0.01", "dt = 0.01\nduration = 0.5", 1))
    mp = pytest.MonkeyPatch()
    mp.setattr(plots, "plot_run", lambda *a, **k: [])
    try:
        code = main(["run", str(f), "--out", str(base / "run"), "--quiet", "--no-replay",
                     "--verify"])
    finally:
        mp.undo()
    assert code == 0
    assert json.loads((base / "run" / "verify.json").read_text())["ok"]
    return base / "run"


def _copy(run_dir, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(run_dir, out)
    (out / "verify.json").unlink(missing_ok=True)
    return out


def _disagrees(out, capsys):
    from redundancy.cli import main
    from redundancy.verify import verify

    r = verify(out, write=False)
    assert main(["verify", str(out)]) == 1
    assert "DISAGREES" in capsys.readouterr().out
    return r


def test_verify_disagrees_when_q_does_not_follow_from_q_dot(run_dir, tmp_path, capsys):
    """One logged q_dot entry changed by 1e-6 rad/s: q, the pose and the distances still
    agree, only the Euler step q_{k+1} = q_k + dt q_dot_k does not."""
    out = _copy(run_dir, tmp_path)
    lines = (out / "log.csv").read_text().splitlines(keepends=True)
    head = [h.strip() for h in lines[0].split(",")]
    col = next(i for i, h in enumerate(head) if h.startswith("qd"))
    k = next(i for i, ln in enumerate(lines) if i > 0 and ln[:1].isdigit()) + 20
    row = lines[k].rstrip("\n").split(",")
    row[col] = repr(float(row[col]) + 1e-6)
    lines[k] = ",".join(row) + "\n"
    (out / "log.csv").write_text("".join(lines))
    r = _disagrees(out, capsys)
    assert r["euler_max_residual_rad"] == pytest.approx(1e-8, rel=1e-3)
    assert r["kinematics"]["max_position_diff_m"] <= 1e-9  # the rest still agrees


def test_verify_disagrees_on_edited_frames(run_dir, tmp_path, capsys):
    """One entry of one kept frame in trace.npz moved by 1e-6: only the frame comparison
    sees it (the log, and so the pose, the distances and Euler, are untouched)."""
    out = _copy(run_dir, tmp_path)
    with np.load(out / "trace.npz") as z:
        data = {k: z[k].copy() for k in z.files}
    assert len(data["frames"]) > 2
    data["frames"][len(data["frames"]) // 2, 3, 0, 3] += 1e-6
    np.savez(out / "trace.npz", **data)
    r = _disagrees(out, capsys)
    assert r["kinematics"]["max_frame_diff"] == pytest.approx(1e-6, rel=1e-3)
    assert r["euler_max_residual_rad"] <= 1e-12
    assert r["kinematics"]["max_position_diff_m"] <= 1e-9
