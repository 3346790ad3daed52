"""The compiled Controller equals the plain-numpy task solve, and allocates nothing."""

import itertools
import tracemalloc
import zlib

import numpy as np
import pytest

import redundancy as rd
from redundancy.geometry import Capsule, Cylinder, Sphere

MIXES = [
    ("position",),
    ("position", "orientation"),
    ("position", "orientation", "joints"),
    ("position", "obstacles"),
    ("position", "orientation", "self"),
    ("position", "orientation", "joints", "obstacles", "self"),
    ("orientation", "obstacles", "self"),
]
DAMPINGS = {
    "fixed": lambda: rd.FixedDamping(np.linspace(0.5, 2.0, 7)),
    "svd": lambda: rd.VariableDamping(0.3, 0.01, 20.0),
    "gerschgorin": lambda: rd.VariableDamping(0.3, 0.01, 20.0, bound="gerschgorin"),
}


def make_tasks(robot, mix, rng, schedule):
    """Tasks of every kind, with weights of the damping's order so that A stays well
    conditioned (cond(A) < 1e4) and 1e-12 is a fair bar for two orders of rounding."""
    T0 = robot.fk(robot.home)
    path = rd.Path.linear(
        T0[:3, 3],
        T0[:3, :3],
        T0[:3, 3] + [0.1, -0.05, 0.08],
        T0[:3, :3] @ np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]]),
        2.0,
    )
    tasks = []
    if "position" in mix:
        tasks.append(rd.PositionTask(path, [100.0, 200.0, 300.0], 5.0))
    if "orientation" in mix:
        tasks.append(rd.OrientationTask(path, [5.0, 10.0, 20.0], 4.0, form="angle"))
    if "joints" in mix:
        tasks.append(rd.JointLimitTask(robot.home - 0.1, robot.home + 0.1, 0.3, 50.0, 3.0))
    if "obstacles" in mix:
        W = robot.bodies_world(robot.home)
        obs = []
        for shape in (Sphere, Capsule, Cylinder):
            j = rng.integers(2, W.shape[0])
            c = 0.5 * (W[j, 1:4] + W[j, 4:7]) + rng.normal(size=3) * 0.05
            ax = rng.normal(size=3) * 0.05
            s = Sphere(c, 0.04) if shape is Sphere else shape(c - ax, c + ax, 0.03)
            obs.append(
                rd.MovingObstacle(s, soi_margin=0.1, motion=rd.Linear(rng.normal(size=3) * 0.1))
            )
        tasks.append(rd.ObstacleTask(obs, 300.0, 2.0, schedule))
    if "self" in mix:
        tasks.append(rd.SelfCollisionTask(0.4, 200.0, 1.5, schedule))
    return tasks


@pytest.mark.parametrize("robot_name", ["rediestro", "panda"])
@pytest.mark.parametrize("mix", MIXES, ids=["+".join(m) for m in MIXES])
def test_step_equals_numpy_reference(robot_name, mix):
    robot = rd.robots.load(robot_name)
    # a seed of the case's name (str hash() changes from one process to the next)
    rng = np.random.default_rng(zlib.crc32("+".join((robot_name, *mix)).encode()))
    for damping_name, schedule in itertools.product(DAMPINGS, ("fixed", "smooth")):
        tasks = make_tasks(robot, mix, rng, schedule)
        damping = DAMPINGS[damping_name]()
        ctrl = rd.Controller(robot, tasks, damping)
        active = 0
        for _ in range(6):
            q = robot.home + rng.normal(size=robot.n) * 0.15
            t = rng.uniform(0, 2.5)
            ctrl.update_obstacles(t)
            qd = ctrl.step(q, t).copy()
            ref = rd.solve(rd.Configuration(robot, q), tasks, damping, t)
            scale = max(1.0, np.abs(ref).max())
            assert np.allclose(qd, ref, rtol=0, atol=1e-12 * scale), (damping_name, schedule)
            active += int(ctrl.value("n_active"))
        if any(m in mix for m in ("joints", "obstacles", "self")):
            assert active > 0, "the additional tasks were never active: the test checks nothing"


def test_diagnostics_match_reference():
    robot = rd.robots.rediestro()
    rng = np.random.default_rng(7)
    tasks = make_tasks(robot, ("position", "orientation", "obstacles", "self"), rng, "fixed")
    ctrl = rd.Controller(robot, tasks, rd.FixedDamping(1.0))
    q = robot.home + 0.05
    ctrl.update_obstacles(0.7)
    ctrl.step(q, 0.7)
    cfg = rd.Configuration(robot, q)
    assert np.allclose(ctrl.position_error, tasks[0].error(cfg, 0.7), atol=1e-14)
    assert np.allclose(ctrl.orientation_error, tasks[1].error(cfg, 0.7), atol=1e-14)
    assert np.isclose(ctrl.value("dmin_obstacle"), tasks[2].min_distance(cfg, 0.7), atol=1e-12)
    from redundancy.tasks.self_collision import min_self_distance

    assert np.isclose(ctrl.value("dmin_self"), min_self_distance(cfg), atol=1e-12)
    s = np.linalg.svd(robot.jacobian(q), compute_uv=False)
    assert np.isclose(ctrl.value("cond"), s[0] / s[-1], rtol=1e-10)
    ref_active = sum(len(t.terms(cfg, 0.7).info) for t in tasks[2:])
    assert ctrl.value("n_active") == ref_active == len(ctrl.active())


def test_step_reuses_buffers_and_does_not_allocate():
    robot = rd.robots.rediestro()
    rng = np.random.default_rng(8)
    tasks = make_tasks(
        robot, ("position", "orientation", "joints", "obstacles", "self"), rng, "smooth"
    )
    ctrl = rd.Controller(robot, tasks, rd.VariableDamping(0.3, 0.0, 20.0))
    q = robot.home.copy()
    first = ctrl.step(q, 0.1)
    assert ctrl.step(q, 0.2) is first  # the same output buffer every step
    assert first.base is ctrl.out or first.base is ctrl.out.base
    for _ in range(200):
        ctrl.step(q, 0.3)
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for _ in range(5000):
        ctrl.step(q, 0.3)
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    grown = sum(s.size_diff for s in after.compare_to(before, "filename") if s.size_diff > 0)
    assert grown < 4096, f"{grown} bytes allocated over 5000 steps"


def test_bad_inputs_to_controller():
    robot = rd.robots.panda()
    with pytest.raises(rd.InputError, match="q: must have shape"):
        rd.Controller(robot, []).step(np.zeros(3))
    with pytest.raises(rd.DivergenceError, match="NaN"):
        rd.Controller(robot, []).step(np.full(7, np.nan))
    T = robot.fk(robot.home)
    p = rd.Path.hold(T[:3, 3], T[:3, :3])
    two = rd.Controller(robot, [rd.PositionTask(p), rd.PositionTask(p, link=4)])  # a stack
    assert len(two._table_tasks) == 1  # the second runs from the task table
    jl = rd.JointLimitTask(robot.lower, robot.upper)
    with pytest.raises(rd.InputError, match="at most one JointLimitTask"):
        rd.Controller(robot, [jl, jl])
    with pytest.raises(rd.InputError, match="position weight: must be >= 0"):
        rd.PositionTask(p, -1.0)
    # an orientation on a path of its own is no longer refused: it runs from the task table
    other = rd.OrientationTask(rd.Path.hold(T[:3, 3], T[:3, :3]))
    assert rd.Controller(robot, [rd.PositionTask(p), other])._table_tasks == [other]


def test_set_obstacle_from_a_sensor_moves_it():
    robot = rd.robots.rediestro()
    W = robot.bodies_world(robot.home)
    c = 0.5 * (W[8, 1:4] + W[8, 4:7])
    ob = rd.MovingObstacle(Sphere(c + [0, 1.0, 0], 0.05), soi_margin=0.05)
    ctrl = rd.Controller(robot, [rd.ObstacleTask([ob], 1e4)])
    ctrl.step(robot.home, 0.0)
    assert ctrl.value("n_obstacle") == 0
    ctrl.set_obstacle(0, shape=Sphere(c + [0, 0.12, 0], 0.05), velocity=[0, -0.1, 0])
    ctrl.step(robot.home, 0.0)
    assert ctrl.value("n_obstacle") >= 1
    assert ctrl.value("dmin_obstacle") < 0.2


def test_move_obstacle_matches_set_obstacle_and_checks_input():
    robot = rd.robots.rediestro()
    ob = rd.MovingObstacle(Capsule([0.3, 0.3, 0.5], [0.3, 0.4, 0.5], 0.05), soi_margin=0.05)
    a = rd.Controller(robot, [rd.ObstacleTask([ob], 1e4)])
    b = rd.Controller(robot, [rd.ObstacleTask([ob], 1e4)])
    p, v = np.array([0.1, 0.5, 0.6]), np.array([0.0, -0.2, 0.1])
    a.move_obstacle(0, p, v)
    b.set_obstacle(0, shape=Capsule(p, p + [0, 0.1, 0], 0.05), velocity=v)
    assert np.allclose(a.obst, b.obst, atol=1e-15)
    assert np.allclose(a.step(robot.home), b.step(robot.home), atol=1e-15)
    with pytest.raises(rd.InputError, match="obstacle index"):
        a.move_obstacle(3, p, v)
    with pytest.raises(rd.InputError, match="position: must be finite"):
        a.move_obstacle(0, np.array([np.nan, 0, 0]), v)
    with pytest.raises(rd.InputError, match=r"velocity: must have shape \(3,\)"):
        a.move_obstacle(0, p, [1.0, 2.0])


def test_capsule_bound_is_exact_for_capsules_and_a_bound_for_cylinders():
    from redundancy.compiled.distance import prim_distance
    from redundancy.compiled.step import capsule_bound

    rng = np.random.default_rng(9)
    out = np.zeros(10)
    for _ in range(5000):
        rows = []
        for kind in rng.integers(0, 3, 2):
            p0, p1 = rng.normal(size=3) * 0.2, rng.normal(size=3) * 0.2
            rows.append(np.r_[kind, p0, p0 if kind == 0 else p1, rng.uniform(0, 0.1)])
        a, b = rows
        if rng.random() < 0.2:  # parallel axes
            b[4:7] = b[1:4] + (a[4:7] - a[1:4]) * rng.uniform(-1, 1)
        lb, d = capsule_bound(a, b), prim_distance(a, b, out)
        if a[0] != 2 and b[0] != 2:
            assert abs(lb - d) < 1e-12
        else:
            assert lb <= d + 1e-9


def test_speed_limits_scale_qdot_like_the_reference():
    robot = rd.robots.panda()
    rng = np.random.default_rng(10)
    tasks = make_tasks(robot, ("position", "orientation", "joints"), rng, "smooth")
    tasks[0].gain = 500.0  # a large error rate, so the limits bind
    ctrl = rd.Controller(robot, tasks, rd.FixedDamping(1.0), speed_limits=True)
    free = rd.Controller(robot, tasks, rd.FixedDamping(1.0))
    q = robot.home + 0.3
    qd = ctrl.step(q, 0.5).copy()
    raw = free.step(q, 0.5).copy()
    ref = rd.solve(rd.Configuration(robot, q), tasks, rd.FixedDamping(1.0), 0.5, speed_limits=True)
    ratio = np.max(np.abs(raw) / robot.velocity)
    assert ratio > 1.0  # the case binds
    assert np.isclose(ctrl.value("speed_ratio"), ratio, rtol=1e-12)
    assert np.allclose(qd, raw / ratio, atol=1e-12) and np.allclose(qd, ref, atol=1e-12)
    assert np.max(np.abs(qd) / robot.velocity) <= 1.0 + 1e-12


def test_controller_frames_are_the_steps_kinematics():
    robot = rd.robots.rediestro()
    ctrl = rd.Controller(robot, [])
    q = robot.home + 0.2
    ctrl.step(q, 0.0)
    assert np.allclose(ctrl.frames, robot.frames(q), atol=1e-14)


def test_array_like_q_costs_no_extra_compile():
    """A read-only, non-contiguous or list q runs the same compiled version of the step."""
    from redundancy.compiled.step import step as kernel

    robot = rd.robots.panda()
    T0 = robot.fk(robot.home)
    ctrl = rd.Controller(robot, [rd.PositionTask(rd.Path.hold(T0[:3, 3], T0[:3, :3]))])
    ref = ctrl.step(robot.home.copy(), 0.0).copy()
    before = len(kernel.signatures)
    ro = robot.home.copy()
    ro.setflags(write=False)
    strided = np.repeat(robot.home, 2)[::2]
    for q in (ro, strided, list(robot.home), tuple(robot.home)):
        np.testing.assert_array_equal(ctrl.step(q, 0.0), ref)
    assert len(kernel.signatures) == before
