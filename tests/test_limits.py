"""Hard limits (solver="qp"): the compiled QP step against the plain-numpy reference solved
by daqp, the damper rows against finite differences, the guarantees on seeded random scenes
checked with coal, relaxation when the limits conflict, and the scenario tables."""

from __future__ import annotations

import numpy as np
import pytest

import redundancy as rd
from redundancy.exceptions import InputError, ScenarioError
from redundancy.limits import (
    JointAccelerationLimit,
    JointPositionLimit,
    JointVelocityLimit,
    ObstacleLimit,
    SelfCollisionLimit,
    joint_interval,
)
from redundancy.limits.obstacles import obstacle_rows
from redundancy.limits.self_collision import self_rows
from redundancy.random_scenes import crossing_scene
from redundancy.solver import solve_limited

pytest.importorskip("qpsolvers")
pytest.importorskip("daqp")

ALL = [
    JointPositionLimit(),
    JointVelocityLimit(),
    JointAccelerationLimit(),
    ObstacleLimit(),
    SelfCollisionLimit(),
]
ARMS = {"panda": rd.robots.panda, "rediestro": rd.robots.rediestro}


def _run_against_reference(robot, tasks, limits, steps, dt=0.01):
    """Run the compiled QP controller and solve every step again with the numpy reference;
    returns (largest relative difference, relaxed steps, steps with rows)."""
    damp = rd.FixedDamping(1.0)
    ctrl = rd.Controller(robot, tasks, damp, solver="qp", limits=limits, dt=dt)
    q = robot.home.copy()
    worst, relaxed, with_rows = 0.0, 0, 0
    for k in range(steps):
        t = k * dt
        ctrl.update_obstacles(t)
        qd_prev, obst = ctrl.qd.copy(), ctrl.obst.copy()
        pred = ctrl.predicted_distances(t)
        qd = ctrl.step(q, t).copy()
        ref, rel = solve_limited(
            rd.Configuration(robot, q), tasks, damp, t, limits, dt=dt, qd_prev=qd_prev,
            obst=obst, predicted=pred,
        )  # fmt: skip
        worst = max(worst, float(np.max(np.abs(qd - ref)) / max(1.0, np.max(np.abs(ref)))))
        assert ctrl.value("relaxed") == pytest.approx(float(np.max(rel, initial=0.0)), abs=1e-7)
        relaxed += ctrl.value("relaxed") > 0
        with_rows += ctrl.value("n_limit_rows") > 0
        q += dt * qd
    return worst, relaxed, with_rows


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_compiled_qp_equals_daqp_on_real_steps(arm):
    robot = ARMS[arm]()
    worst_all, rows_all = 0.0, 0
    for seed in range(3):
        scene = crossing_scene(robot, seed, speed=(0.2, 0.4))
        worst, _, rows = _run_against_reference(robot, scene.tasks, ALL, 120)
        worst_all, rows_all = max(worst_all, worst), rows_all + rows
    assert rows_all > 20  # the dampers were active, not only the joint intervals
    # numpy assembly + daqp against the compiled step: A's condition number (~1e7 with the
    # README's weights) turns 1e-16 differences in the rows into ~1e-8 in q_dot
    assert worst_all < 1e-7


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_compiled_solver_equals_daqp_on_qps_from_real_steps(arm):
    """The solver alone: the same QP (built once, in numpy, from real steps of crossing
    scenes) solved by the compiled dual active-set solver and by daqp agrees to 1e-9."""
    import qpsolvers

    from redundancy.compiled.qp import qp_workspace_size, solve_qp
    from redundancy.solver import limited_problem

    robot = ARMS[arm]()
    damp = rd.FixedDamping(1.0)
    compared = active = 0
    for seed in range(2):
        scene = crossing_scene(robot, 20 + seed, speed=(0.2, 0.4))
        ctrl = rd.Controller(robot, scene.tasks, damp, solver="qp", limits=ALL)
        q = robot.home.copy()
        for k in range(100):
            t = 0.01 * k
            ctrl.update_obstacles(t)
            prev, obst = ctrl.qd.copy(), ctrl.obst.copy()
            A, b, lo, hi, C, c_lo, _ = limited_problem(
                rd.Configuration(robot, q), scene.tasks, damp, t, ALL, qd_prev=prev, obst=obst,
                predicted=ctrl.predicted_distances(t),
            )  # fmt: skip
            n, m = A.shape[0], C.shape[0]
            nf, ni = qp_workspace_size(n, max(m, 1))
            x, lam = np.zeros(n), np.zeros(n + max(m, 1))
            Cb = np.zeros((max(m, 1), n))
            Cb[:m] = C
            st = solve_qp(
                A, -b, lo, hi, Cb, np.r_[c_lo, 0.0][: max(m, 1)], np.full(max(m, 1), np.inf),
                m, x, lam, np.zeros(nf), np.zeros(ni, dtype=np.int64), 200,
            )  # fmt: skip
            ref = qpsolvers.solve_qp(
                A, -b, -C if m else None, -c_lo if m else None, lb=lo, ub=hi, solver="daqp",
                primal_tol=1e-12, dual_tol=1e-12,
            )  # fmt: skip
            if ref is not None:
                assert st == 0
                scale = max(1.0, float(np.max(np.abs(ref))))
                assert np.max(np.abs(x - ref)) / scale < 1e-9
                compared += 1
                active += int(np.count_nonzero(lam))
            q += 0.01 * ctrl.step(q, t)
    assert compared > 150 and active > 50


def test_relaxed_steps_equal_the_reference():
    """An obstacle faster than the arm may move (speed limits 0.3 rad/s): the rows conflict
    with the joint intervals, the slack QP gives up as little as it can, as daqp's does."""
    robot = rd.robots.panda()
    scene = crossing_scene(robot, 4, speed=(0.6, 0.6))
    limits = [JointPositionLimit(), JointVelocityLimit(np.full(7, 0.3)), ObstacleLimit()]
    worst, relaxed, _ = _run_against_reference(robot, scene.tasks, limits, 150)
    assert relaxed > 0
    assert worst < 1e-6


def test_joint_interval_priorities():
    """Past a limit and speed-limited: speed is kept, position is relaxed and reported;
    acceleration gives way to both."""
    q = np.array([0.0, 1.2, -1.3])
    lower, upper = np.full(3, -1.0), np.full(3, 1.0)
    pos = (lower, upper, np.zeros(3), "step", 1.0, 0.2)
    v = np.full(3, 2.0)
    lo, hi, rel = joint_interval(q, np.zeros(3), 0.01, pos, v, None)
    assert lo[0] == -2.0 and hi[0] == 2.0 and rel[0] == 0.0  # room both ways, speed binds
    assert lo[1] == hi[1] == -2.0  # must come back 20 rad/s: at most 2
    assert rel[1] == pytest.approx(-2.0 - (-20.0))
    assert lo[2] == hi[2] == 2.0
    a = np.full(3, 10.0)
    lo, hi, rel = joint_interval(q, np.array([2.0, 0.0, 0.0]), 0.01, pos, v, a)
    assert hi[0] <= np.sqrt(2 * 10.0 * 1.0) + 1e-12  # braking distance
    assert lo[1] == hi[1] == -2.0  # position beats acceleration (0.1 rad/s per step)


def test_compiled_joint_interval_equals_reference():
    robot = rd.robots.rediestro()
    rng = np.random.default_rng(0)
    lims = [JointPositionLimit(margin=0.05), JointVelocityLimit(), JointAccelerationLimit()]
    T0 = robot.fk(robot.home)
    path = rd.Path.hold(T0[:3, 3], T0[:3, :3])
    tasks = [rd.PositionTask(path, 1e3, 10.0)]
    ctrl = rd.Controller(robot, tasks, rd.FixedDamping(1.0), solver="qp", limits=lims)
    posargs = (*lims[0].resolve(robot), "step", 0.95, 0.2)
    for _ in range(200):
        q = rng.uniform(robot.lower - 0.3, robot.upper + 0.3)
        prev = rng.uniform(-3, 3, 7)
        ctrl.qd[:] = prev
        ctrl.step(q, 0.0)
        lo, hi, rel = joint_interval(q, prev, 0.01, posargs, robot.velocity, 5 * robot.velocity)
        rows = ctrl.limit_rows()[:7]
        np.testing.assert_allclose([r.lower for r in rows], lo, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose([r.upper for r in rows], hi, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose([r.relaxation for r in rows], rel, rtol=1e-12, atol=1e-12)
        assert np.all(ctrl.qd >= lo - 1e-9) and np.all(ctrl.qd <= hi + 1e-9)


def _distance_at(robot, q, ia, ib=None, obstacle=None):
    from redundancy.tasks.base import row_distance

    W = robot.bodies_world(q)
    other = obstacle if obstacle is not None else W[ib]
    return row_distance(W[ia], other)[0]


def test_damper_rows_are_distance_gradients():
    """r = d(d)/dq by central differences, for obstacle pairs and self pairs."""
    robot = rd.robots.panda()
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(30):
        q = rng.uniform(robot.lower, robot.upper)
        cfg = rd.Configuration(robot, q)
        W = cfg.bodies_world()
        j = int(rng.integers(2, W.shape[0]))
        c = 0.5 * (W[j, 1:4] + W[j, 4:7]) + rng.normal(0, 1, 3) * 0.02
        ball = rd.geometry.Sphere(c + 0.15 * rng.normal(size=3) / 3, 0.05).packed()
        obst = np.zeros((1, 20))
        obst[0, :8] = ball
        obst[0, 8:16] = ball
        obst[0, 19] = 1.0
        C, _, info = obstacle_rows(cfg, obst, ObstacleLimit(influence=1.0))
        Cs, _, sinfo = self_rows(cfg, SelfCollisionLimit(influence=1.0))
        for row, (jb, _, d) in zip(C, info, strict=True):
            if d < 0.005:
                continue  # the gradient of a penetration depth is not what the FD sees
            fd = [
                (
                    _distance_at(robot, q + e, jb, obstacle=ball)
                    - _distance_at(robot, q - e, jb, obstacle=ball)
                )
                / 2e-6
                for e in np.eye(7) * 1e-6
            ]
            np.testing.assert_allclose(row, fd, atol=2e-5)
            checked += 1
        for row, (ia, ib, d) in zip(Cs[:5], sinfo[:5], strict=True):
            if d < 0.005:
                continue
            fd = [
                (_distance_at(robot, q + e, ia, ib) - _distance_at(robot, q - e, ia, ib)) / 2e-6
                for e in np.eye(7) * 1e-6
            ]
            np.testing.assert_allclose(row, fd, atol=2e-5)
            checked += 1
    assert checked > 50


def _coal_min(robot, q, ball_row):
    """(arm-obstacle, self) minimum distances by coal (independent of our geometry)."""
    coal = pytest.importorskip("coal")
    from redundancy.reference.kinematics import z_to

    def geom(row):
        kind, r, p0, p1 = int(row[0]), row[7], row[1:4], row[4:7]
        if kind == 0:
            return coal.Sphere(r), coal.Transform3s(np.eye(3), p0)
        u = p1 - p0
        length = float(np.linalg.norm(u))
        g = coal.Capsule(r, length) if kind == 1 else coal.Cylinder(r, length)
        return g, coal.Transform3s(z_to(u / length), 0.5 * (p0 + p1))

    req = coal.DistanceRequest()

    def dist(a, b):
        res = coal.DistanceResult()
        coal.distance(*a, *b, req, res)
        return float(res.min_distance)

    geo = [geom(w) for w in robot.bodies_world(q)]  # each body once per step, not per pair
    ball = geom(ball_row)
    d_obs = min(dist(g, ball) for g in geo)
    d_self = min(dist(geo[a], geo[b]) for a, b in robot.self_pairs)
    return d_obs, d_self


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_random_scenes_keep_every_limit(arm):
    """Seeded spheres crossing the arm at speeds it can outrun (up to 0.2 m/s): with the
    hard limits, coal finds no arm-obstacle distance below d_s - 1 mm, no self penetration,
    and no joint position, speed or acceleration limit is exceeded; without them (WDLS, the
    same tasks) most of these scenes penetrate."""
    robot = ARMS[arm]()
    lim_obs, lim_self = ObstacleLimit(), SelfCollisionLimit()
    acc = JointAccelerationLimit().resolve(robot)
    dt = 0.01
    penetrating_wdls = 0
    relaxed_seen: set[int] = set()
    scenes = 8
    for seed in range(scenes):
        scene = crossing_scene(robot, 100 + seed, speed=(0.05, 0.2))
        for solver in ("qp", "wdls"):
            ctrl = rd.Controller(
                robot, scene.tasks, rd.FixedDamping(1.0), solver=solver,
                limits=ALL if solver == "qp" else None, dt=dt,
            )  # fmt: skip
            q = robot.home.copy()
            prev = np.zeros(robot.n)
            d_min = np.inf
            for k in range(int(scene.duration / dt)):
                ctrl.update_obstacles(k * dt)
                qd = ctrl.step(q, k * dt).copy()
                if k % 2 == 0 or solver == "qp":
                    d_obs, d_self = _coal_min(robot, q, ctrl.obst[0, :8])
                    d_min = min(d_min, d_obs)
                if solver == "qp":
                    assert np.all(np.isfinite(qd))
                    relaxed = ctrl.relaxed()
                    if any(r.kind == "obstacle" for r in relaxed):
                        relaxed_seen.add(seed)
                    else:  # the guarantee, wherever the QP is feasible
                        assert d_obs > lim_obs.safety - 1e-3, (seed, k, d_obs)
                    # a self pair may have to give way where joint limits leave no room: it
                    # is then reported, and never penetrates
                    assert d_self > 0.0, (seed, k, d_self)
                    if d_self < lim_self.safety - 1e-3:
                        assert any(r.kind == "self" for r in relaxed)
                    assert np.all(np.abs(qd) <= robot.velocity * (1 + 1e-9))
                    assert np.all(q >= robot.lower - 1e-9) and np.all(q <= robot.upper + 1e-9)
                    gave_way = {r.i for r in relaxed if r.kind == "joint"}  # by priority
                    for i in set(range(robot.n)) - gave_way:
                        assert abs(qd[i] - prev[i]) <= acc[i] * dt * (1 + 1e-9) + 1e-12
                prev = qd
                q = q + dt * qd
            if solver == "wdls" and d_min < 0.0:
                penetrating_wdls += 1
    assert penetrating_wdls >= 2  # the scenes are real tests of the limits
    assert len(relaxed_seen) <= 1  # at these speeds the arm outruns the spheres


def test_fig3_17_w1e5_collides_in_wdls_not_in_qp(runs):
    wdls = runs("fig3_17_w1e-5")
    qp = runs("fig3_17_w1e-5_qp")
    assert np.min(wdls["dmin_obstacle"]) < 0.0
    assert np.min(qp["dmin_obstacle"]) > 0.01 - 1e-3


def test_readme_example_avoids_the_ball():
    """The README's Python example (the library's defaults) with solver='qp': the clearance
    over the whole run stays at the 10 mm floor (within 0.05 mm; 10.000 mm measured with the
    dampers' prediction correction), every joint within its speed limit (WDLS, same code,
    goes about 70 mm into the ball, too fast). With the orientation default W_O = 1e8 the
    hand gives way in position, not in orientation, and reaches its pose once the ball has
    passed (the task-stack issue: final error <= 1 mm and <= 0.01 rad), measured from the
    arm's own forward kinematics against the path."""
    robot = rd.robots.panda()
    T0 = robot.fk(robot.home)
    path = rd.Path.linear(T0[:3, 3], T0[:3, :3], T0[:3, 3] + [0.1, 0.2, -0.1], T0[:3, :3], 2.0)
    ball = rd.MovingObstacle(
        rd.geometry.Sphere([0.3, 0.4, 0.5], 0.07), soi_margin=0.03, motion=rd.Linear([0, -0.2, 0])
    )
    res = {}
    for solver in ("wdls", "qp"):
        ctrl = rd.Controller(
            robot,
            [
                rd.PositionTask(path),
                rd.OrientationTask(path),
                rd.JointLimitTask(robot.lower, robot.upper, buffer=0.15),
                rd.ObstacleTask([ball], schedule="smooth"),
                rd.SelfCollisionTask(margin=0.04),
            ],
            rd.VariableDamping(gain=0.5, maximum=20.0),
            solver=solver,
        )
        q = robot.home.copy()
        d, speed, eo_peak = np.inf, 0.0, 0.0
        for k in range(200):
            ctrl.update_obstacles(0.01 * k)
            qd = ctrl.step(q, 0.01 * k)
            q += 0.01 * qd
            d = min(d, ctrl.value("dmin_obstacle"))
            speed = max(speed, float(np.max(np.abs(qd) / robot.velocity)))
            _, Rd, _, _ = path(0.01 * (k + 1))
            R = robot.fk(q)[:3, :3]
            eo_peak = max(eo_peak, float(np.arccos(np.clip((np.trace(Rd @ R.T) - 1) / 2, -1, 1))))
        pd, Rd, _, _ = path(2.0)
        T = robot.fk(q)
        ep = float(np.linalg.norm(pd - T[:3, 3]))
        eo = float(np.arccos(np.clip((np.trace(Rd @ T[:3, :3].T) - 1) / 2, -1, 1)))
        res[solver] = d, speed, ep, eo, eo_peak
    assert res["wdls"][0] < -0.05 and res["wdls"][1] > 1.5  # into the ball, too fast
    assert res["qp"][0] > 0.01 - 5e-5 and res["qp"][1] <= 1.0 + 1e-9
    assert res["qp"][2] <= 1e-3 and res["qp"][3] <= 0.01  # reached after the ball passed
    assert res["qp"][4] <= 0.01  # the orientation was not given away meanwhile


def test_relaxation_is_reported_and_recovers():
    """A ball too fast for a speed-limited arm: a damper is relaxed (reported with its
    amount), no NaN, and once the ball has passed every limit holds again."""
    robot = rd.robots.panda()
    scene = crossing_scene(robot, 7, speed=(1.0, 1.0), duration=2.0)
    ctrl = rd.Controller(
        robot, scene.tasks, rd.FixedDamping(1.0), solver="qp",
        limits=[JointPositionLimit(), JointVelocityLimit(np.full(7, 0.2)), ObstacleLimit()],
    )  # fmt: skip
    q = robot.home.copy()
    relaxed = []
    for k in range(200):
        ctrl.update_obstacles(0.01 * k)
        qd = ctrl.step(q, 0.01 * k)
        assert np.all(np.isfinite(qd)) and np.all(np.abs(qd) <= 0.2 + 1e-12)
        relaxed.append(ctrl.value("relaxed"))
        if relaxed[-1] > 0:
            rows = ctrl.relaxed()
            assert rows and all(r.kind == "obstacle" and r.relaxation > 0 for r in rows)
        q += 0.01 * qd
    assert max(relaxed) > 0.0
    assert relaxed[-1] == 0.0 and ctrl.value("qp_status") == 0.0


def test_wdls_ignores_nothing_and_rejects_limits():
    robot = rd.robots.panda()
    T0 = robot.fk(robot.home)
    tasks = [rd.PositionTask(rd.Path.hold(T0[:3, 3], T0[:3, :3]), 1e3, 1.0)]
    with pytest.raises(InputError, match="limits need solver='qp'"):
        rd.Controller(robot, tasks, solver="wdls", limits=[JointVelocityLimit()])
    with pytest.raises(InputError, match="solver must be one of"):
        rd.Controller(robot, tasks, solver="osqp")
    with pytest.raises(InputError, match="at most one JointVelocityLimit"):
        rd.Controller(robot, tasks, solver="qp", limits=[JointVelocityLimit()] * 2)
    with pytest.raises(InputError, match="influence"):
        ObstacleLimit(safety=0.1, influence=0.05)
    with pytest.raises(InputError, match="speed"):
        rd.Controller(robot, tasks, solver="qp", limits=[ObstacleLimit(speed=50.0)])
    with pytest.raises(InputError, match="gain"):
        JointPositionLimit(gain=1.5)


def _scenario(extra: str) -> str:
    return f"""
name = "t"
robot = "panda"
duration = 0.05
[tasks.position]
weight = 1e3
gain = 1.0
{extra}
"""


@pytest.mark.parametrize(
    "extra, field",
    [
        ('[solver]\nmode = "quadprog"', "solver.mode"),
        ("[solver]\nfoo = 1", "solver.foo"),
        ("[limits.joint_velocity]", "limits"),  # limits without mode = "qp"
        ('[solver]\nmode = "qp"\n[limits.joint_speed]', "limits.joint_speed"),
        ('[solver]\nmode = "qp"\n[limits.joint_velocity]\nvelocity = [1, 2]', "velocity"),
        ('[solver]\nmode = "qp"\n[limits.joint_velocity]\nvelocity = -1', "velocity"),
        ('[solver]\nmode = "qp"\n[limits.obstacles]\nsafety = 0.2\ninfluence = 0.1', "obstacles"),
        ('[solver]\nmode = "qp"\n[limits.obstacles]\nspeed = "fast"', "limits.obstacles.speed"),
        ('[solver]\nmode = "qp"\n[limits.joint_position]\nform = "wall"', "form"),
        ('[solver]\nmode = "qp"\n[limits.joint_position]\ngain = 2.0', "joint_position"),
        ('[solver]\nmode = "qp"\n[limits.joint_position]\nmargin = nan', "margin"),
        ('[solver]\nmode = "qp"\n[limits.self_collision]\ninfluence = 0.0', "influence"),
        ('[solver]\nmode = "qp"\n[limits.obstacles]\nunknown = 1', "limits.obstacles.unknown"),
    ],
)
def test_malformed_limits_tables(tmp_path, extra, field):
    import tomllib

    raw = tomllib.loads(_scenario(extra))
    with pytest.raises(ScenarioError) as err:
        rd.build_scenario(raw, tmp_path)
    msg = str(err.value)
    assert "\n" not in msg and field in msg


def test_scenario_qp_defaults_and_tables(tmp_path):
    import tomllib

    sc = rd.build_scenario(tomllib.loads(_scenario('[solver]\nmode = "qp"')), tmp_path)
    assert sc.controller.solver == "qp"
    kinds = {type(lim).__name__ for lim in sc.controller.limits}
    assert kinds == {"JointPositionLimit", "JointVelocityLimit", "SelfCollisionLimit"}
    text = _scenario(
        '[solver]\nmode = "qp"\n[limits.obstacles]\nsafety = 0.02\n[limits.joint_velocity]'
    )
    sc = rd.build_scenario(tomllib.loads(text), tmp_path)
    kinds = [type(lim).__name__ for lim in sc.controller.limits]
    assert kinds == ["ObstacleLimit", "JointVelocityLimit"]
    assert sc.controller.limits[0].safety == 0.02
    res = sc.run()
    assert res.completed


_ALLOC_CODE = """
import numba as nb
import numpy as np
import redundancy as rd
from numba.core.runtime import rtsys
from redundancy.compiled.step import step as kernel
from redundancy.random_scenes import crossing_scene
robot = rd.robots.panda()
scene = crossing_scene(robot, 7, speed=(1.0, 1.0), duration=2.0)
lims = [rd.JointPositionLimit(), rd.JointVelocityLimit(np.full(7, 0.2)), rd.ObstacleLimit(),
        rd.SelfCollisionLimit()]
ctrl = rd.Controller(robot, scene.tasks, rd.FixedDamping(1.0), solver="qp", limits=lims)
q = robot.home.copy()
for k in range(200):  # to a step whose QP needs the slack (the longest path)
    ctrl.update_obstacles(0.01 * k)
    ctrl.step(q, 0.01 * k)
    if ctrl.value("relaxed") > 0:
        break
    q += 0.01 * ctrl.qd
assert ctrl.value("relaxed") > 0
t = 0.01 * k

@nb.njit
def loop(buf, idx, q, t, n):
    s = 0
    for _ in range(n):
        s += kernel(buf, idx, q, t)
    return s

loop(ctrl._buf, ctrl._idx, q, t, 1)
s0 = rtsys.get_allocation_stats()
loop(ctrl._buf, ctrl._idx, q, t, 1)
s1 = rtsys.get_allocation_stats()
loop(ctrl._buf, ctrl._idx, q, t, 1000)
s2 = rtsys.get_allocation_stats()
assert ctrl.value("relaxed") > 0
print(s1.alloc - s0.alloc, s2.alloc - s1.alloc)
"""


def test_qp_step_allocates_nothing_even_when_relaxed(tmp_path):
    """numba's own allocator (NRT statistics; tracemalloc cannot see it): 1000 QP steps that
    go through the slack QP, in one compiled loop, allocate what one does: only the loop's
    own argument wrappers."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, NUMBA_NRT_STATS="1")
    out = subprocess.run(
        [sys.executable, "-c", _ALLOC_CODE], env=env, capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr[-2000:]
    one, many = map(int, out.stdout.strip().splitlines()[-1].split())
    assert many == one <= 4


def test_collision_tasks_given_no_weight_are_off_under_their_dampers():
    """QP mode: an ObstacleTask / SelfCollisionTask given no weight is weighed 0 where its
    hard damper is on, in the compiled step and in the numpy reference alike; a weight
    given, WDLS, or QP without that damper keeps DEFAULT_WEIGHT."""
    from redundancy.compiled import layout as L
    from redundancy.solver import qp_tasks

    robot = rd.robots.panda()
    scene = crossing_scene(robot, 3, speed=(0.2, 0.3))
    ball = scene.obstacle
    pose = scene.tasks[:2]
    free = [*pose, rd.ObstacleTask([ball], schedule="smooth"), rd.SelfCollisionTask(0.04)]
    given = [*pose, rd.ObstacleTask([ball], weight=1e4, schedule="smooth"),
             rd.SelfCollisionTask(0.04, weight=1e4)]  # fmt: skip
    assert free[2].weight == given[2].weight == 1e4 and free[3].weight == 1e4
    assert not free[2].weight_given and given[2].weight_given and not free[3].weight_given

    def weights(tasks, **kw):
        c = rd.Controller(robot, tasks, rd.FixedDamping(1.0), **kw)
        return float(c.prm[L.P_OW]), float(c.prm[L.P_SW])

    assert weights(free, solver="qp") == (0.0, 0.0)  # default limits: both dampers
    assert weights(given, solver="qp") == (1e4, 1e4)
    assert weights(free) == (1e4, 1e4)  # WDLS
    assert weights(free, solver="qp", limits=[JointPositionLimit(), SelfCollisionLimit()]) == (
        1e4, 0.0)  # fmt: skip
    kinds = [type(t) for t in qp_tasks(free, [ObstacleLimit()])]
    assert kinds == [type(t) for t in free]
    assert [t.weight for t in qp_tasks(free, [ObstacleLimit()])[2:]] == [0.0, 1e4]
    # the compiled step and the reference weigh them alike, and differently from the given
    worst, _, rows = _run_against_reference(robot, free, ALL, 100)
    assert worst < 1e-7 and rows > 10
    cf = rd.Controller(robot, free, rd.FixedDamping(1.0), solver="qp", limits=ALL)
    cg = rd.Controller(robot, given, rd.FixedDamping(1.0), solver="qp", limits=ALL)
    q = robot.home.copy()
    differ = 0.0
    for k in range(100):
        for c in (cf, cg):
            c.update_obstacles(0.01 * k)
        a, b = cf.step(q, 0.01 * k).copy(), cg.step(q, 0.01 * k).copy()
        differ = max(differ, float(np.max(np.abs(a - b))))
        q += 0.01 * a
    assert differ > 1e-6
