"""Additional tasks (Sec. 3.3.3): the critical-point task Jacobian against finite
differences of the distance, and the avoidance runs (SOCA, MOCA, SCA, JLA)."""

import numpy as np
import pytest

import redundancy as rd
from redundancy.reference.distance import prim_distance


def fd_gradient(f, q, h=1e-6):
    g = np.zeros(q.size)
    for i in range(q.size):
        dq = np.zeros(q.size)
        dq[i] = h
        g[i] = (f(q + dq) - f(q - dq)) / (2 * h)
    return g


@pytest.mark.parametrize("robot_name", ["rediestro", "panda"])
def test_obstacle_row_is_the_gradient_of_the_distance(robot_name):
    """J_c = -u^T J(p_c) (eq. 3.3.15) equals dh/dq, h the distance to the SOI."""
    robot = rd.robots.load(robot_name)
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(20):
        q = robot.home + rng.normal(size=robot.n) * 0.2
        W = robot.bodies_world(q)
        j = int(rng.integers(1, W.shape[0]))
        c = 0.5 * (W[j, 1:4] + W[j, 4:7]) + rng.normal(size=3) * 0.03
        shape = rd.geometry.Sphere(c + rng.normal(size=3) * 0.02, 0.03)
        ob = rd.MovingObstacle(shape, soi_margin=0.25)
        task = rd.ObstacleTask([ob], 1.0)
        terms = task.terms(rd.Configuration(robot, q), 0.0)
        for row, info in zip(terms.J, terms.info, strict=True):
            body = info[1]

            def h(qq, body=body, soi=ob.soi_row):
                return prim_distance(robot.bodies_world(qq)[body], soi)[0]

            g = fd_gradient(h, q)
            if np.linalg.norm(g) > 1e-6:
                assert np.allclose(row, g, atol=1e-6), (body, row, g)
                checked += 1
    assert checked > 20


def test_self_row_is_the_gradient_of_the_distance():
    """J_c = -u^T (J(p_a) - J(p_b)) equals dh/dq for a pair of the arm's own bodies."""
    robot = rd.robots.panda()
    rng = np.random.default_rng(12)
    task = rd.SelfCollisionTask(margin=1.0, weight=1.0)  # wide margin: many active rows
    checked = 0
    for _ in range(5):
        q = robot.home + rng.normal(size=robot.n) * 0.3
        terms = task.terms(rd.Configuration(robot, q), 0.0)
        for row, info in list(zip(terms.J, terms.info, strict=True))[:10]:
            a, b = info[1], info[2]

            def h(qq, a=a, b=b):
                W = robot.bodies_world(qq)
                return prim_distance(W[a], W[b])[0]

            assert np.allclose(row, fd_gradient(h, q), atol=1e-6)
            checked += 1
    assert checked >= 20


def test_moca_adequate_weight_avoids_and_tiny_weight_collides(runs):
    assert runs("fig3_17_w1e-2")["dmin_obstacle"].min() > 0
    assert runs("fig3_17_w1e-4")["dmin_obstacle"].min() > 0
    assert runs("fig3_17_w1e-5")["dmin_obstacle"].min() < 0
    # the largest constant weight costs the largest velocity pulse (the book's remark)
    assert runs("fig3_17_w1e-2")["qd_norm"].max() > runs("fig3_17_w1e-4")["qd_norm"].max()
    # the end effector held its position meanwhile
    assert runs("fig3_17_w1e-2")["ep_norm"].max() < 1e-3


def test_moca_smooth_schedule_avoids_with_a_smaller_pulse(runs):
    smooth, fixed = runs("moca_smooth"), runs("fig3_17_w1e-2")
    assert smooth["dmin_obstacle"].min() > 0
    assert smooth["qd_norm"].max() < fixed["qd_norm"].max()


def test_soca_standing_obstacle(runs):
    assert runs("soca_off")["dmin_obstacle"].min() < 0
    assert runs("soca_on")["dmin_obstacle"].min() > 0


def test_sca_keeps_the_arm_off_itself(runs):
    assert runs("sca_off")["dmin_self"].min() < 0
    assert runs("sca_on")["dmin_self"].min() > 0


def test_jla_stays_within_the_limit(runs):
    assert np.degrees(runs("fig3_15_jla")["q4"].min()) >= 80.0
    assert np.degrees(runs("fig3_15_nojla")["q4"].min()) < 80.0


@pytest.mark.parametrize(
    "pair",
    [
        ("panda_moca_w10", "panda_moca_w1e4", "dmin_obstacle"),
        ("panda_sca_off", "panda_sca_on", "dmin_self"),
    ],
)
def test_panda_runs(runs, pair):
    off, on, col = pair
    assert runs(off)[col].min() < 0 < runs(on)[col].min()


def test_jla_weight_switches_on_without_a_jump():
    """The smooth schedule: what JLA adds to q_dot grows from zero at the buffer edge."""
    robot = rd.robots.rediestro()
    T = robot.fk(robot.home)
    path = rd.Path.hold(T[:3, 3], T[:3, :3])
    lo = robot.home - 0.3
    jl = rd.JointLimitTask(lo, robot.home + 1.0, buffer=0.1, weight=1e4, gain=5.0)
    pos = rd.PositionTask(path, 1e6, 5.0)
    with_jl = rd.Controller(robot, [pos, jl], rd.FixedDamping(1.0))
    without = rd.Controller(robot, [pos], rd.FixedDamping(1.0))

    def added(depth):  # joint 1 ``depth`` rad inside its buffer zone
        q = robot.home.copy()
        q[0] = lo[0] + 0.1 - depth
        return np.abs(with_jl.step(q, 0.0) - without.step(q, 0.0)).max()

    assert added(-1e-3) == 0.0  # outside the zone: inactive
    small = [added(d) for d in (1e-6, 1e-4, 1e-2)]
    # no jump at the edge: the effect grows quadratically from zero (smoothstep onset)
    assert small[0] < 1e-6 and small[0] < 1e-3 * small[1] < small[2]
