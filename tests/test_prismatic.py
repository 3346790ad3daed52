"""Prismatic joints: forward kinematics and Jacobians against pinocchio (PZ/RZ joints on the
same placements) and finite differences; the compiled step on a prismatic arm against the
numpy task solve, in both solver modes."""

from __future__ import annotations

import numpy as np
import pytest

import redundancy as rd

TYPES = ("prismatic", "revolute", "revolute", "prismatic", "revolute", "revolute", "revolute")


def rail_arm() -> rd.Robot:
    """A linear rail (prismatic), a shoulder, an elbow, a telescopic forearm, a wrist."""
    bodies = np.array(
        [
            [1, 1, 0.0, 0.0, -0.1, 0.0, 0.0, 0.1, 0.06],
            [2, 1, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.05],
            [4, 1, 0.0, 0.0, -0.2, 0.0, 0.0, 0.0, 0.04],
            [6, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.05],
            [7, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.04],
        ]
    )
    return rd.Robot.from_dh(
        a=[0.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0],
        alpha=[-np.pi / 2, 0.0, np.pi / 2, -np.pi / 2, np.pi / 2, -np.pi / 2, 0.0],
        d=[0.2, 0.0, 0.0, 0.25, 0.0, 0.0, 0.1],
        lower=[-0.5, -2.5, -2.5, 0.0, -2.5, -2.5, -2.5],
        upper=[0.5, 2.5, 2.5, 0.3, 2.5, 2.5, 2.5],
        velocity=[0.5, 2.0, 2.0, 0.3, 2.0, 2.0, 2.0],
        home=[0.1, 0.4, 0.6, 0.1, 0.3, 0.5, 0.2],
        joint_types=TYPES,
        bodies=bodies,
        self_pairs=np.array([[0, 3], [0, 4], [1, 4]]),
        name="rail-arm",
    )


def test_types_are_checked():
    with pytest.raises(rd.ModelError, match="joint_types"):
        rd.Robot.from_dh(a=[0.1], alpha=[0.0], d=[0.0], joint_types=("linear",))


def test_fk_and_jacobian_equal_pinocchio():
    pin = pytest.importorskip("pinocchio")
    robot = rail_arm()
    model = pin.Model()
    parent = 0
    for i, kind in enumerate(TYPES):
        M = pin.SE3(robot.P[i][:3, :3].copy(), robot.P[i][:3, 3].copy())
        jm = pin.JointModelPZ() if kind == "prismatic" else pin.JointModelRZ()
        parent = model.addJoint(parent, jm, M, f"j{i + 1}")
    tip = pin.SE3(robot.P[-1][:3, :3].copy(), robot.P[-1][:3, 3].copy())
    fid = model.addFrame(pin.Frame("tip", parent, 0, tip, pin.FrameType.OP_FRAME))
    data = model.createData()
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = rng.uniform(robot.lower, robot.upper)
        pin.framesForwardKinematics(model, data, q)
        pin.computeJointJacobians(model, data, q)
        T = data.oMf[fid].homogeneous
        J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(robot.fk(q), T, atol=1e-12)
        np.testing.assert_allclose(robot.jacobian(q), J, atol=1e-12)
        cfg = rd.Configuration(robot, q)
        np.testing.assert_allclose(cfg.jacobian, J, atol=1e-12)


def test_point_jacobian_by_finite_differences():
    robot = rail_arm()
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.uniform(robot.lower, robot.upper)
        link = int(rng.integers(1, robot.n + 1))
        F = robot.frames(q)
        local = rng.normal(size=3) * 0.1
        p = F[link][:3, :3] @ local + F[link][:3, 3]
        J = robot.point_jacobian(q, link, p)
        Jc = rd.Configuration(robot, q).point_jacobian(link, p)
        fd = np.zeros((3, robot.n))
        for i in range(robot.n):
            e = np.zeros(robot.n)
            e[i] = 1e-6
            Fp, Fm = robot.frames(q + e), robot.frames(q - e)
            pp = Fp[link][:3, :3] @ local + Fp[link][:3, 3]
            pm = Fm[link][:3, :3] @ local + Fm[link][:3, 3]
            fd[:, i] = (pp - pm) / 2e-6
        np.testing.assert_allclose(J, fd, atol=1e-8)
        np.testing.assert_allclose(Jc, fd, atol=1e-8)


@pytest.mark.parametrize("solver", ["wdls", "qp"])
def test_compiled_step_equals_numpy_on_a_rail_arm(solver):
    robot = rail_arm()
    T0 = robot.fk(robot.home)
    path = rd.Path.linear(T0[:3, 3], T0[:3, :3], T0[:3, 3] + [0.2, -0.1, 0.05], T0[:3, :3], 1.0)
    ball = rd.MovingObstacle(
        rd.geometry.Sphere(T0[:3, 3] + [0.05, 0.3, 0.0], 0.05), soi_margin=0.05,
        motion=rd.Linear([0.0, -0.25, 0.0]),
    )  # fmt: skip
    tasks = [
        rd.PositionTask(path, 1e6, 10.0),
        rd.OrientationTask(path, 1e2, 10.0),
        rd.JointLimitTask(robot.lower, robot.upper, 0.05, 1e3, 2.0),
        rd.ObstacleTask([ball], 1e4, 1.0, "smooth"),
        rd.SelfCollisionTask(0.05, 1e4, 1.0),
    ]
    damp = rd.FixedDamping(0.5)
    limits = None
    if solver == "qp":
        pytest.importorskip("qpsolvers")
        obstacle = rd.ObstacleLimit(influence=0.25)
        limits = [rd.JointPositionLimit(), rd.JointVelocityLimit(), obstacle]
    ctrl = rd.Controller(robot, tasks, damp, solver=solver, limits=limits)
    q = robot.home.copy()
    rows = 0
    for k in range(100):
        t = 0.01 * k
        ctrl.update_obstacles(t)
        obst, prev = ctrl.obst.copy(), ctrl.qd.copy()
        pred = ctrl.predicted_distances(t) if solver == "qp" else None
        qd = ctrl.step(q, t).copy()
        cfg = rd.Configuration(robot, q)
        if solver == "wdls":
            ref = rd.solve(cfg, tasks, damp, t)
        else:
            ref, _ = rd.solve_limited(
                cfg, tasks, damp, t, limits, qd_prev=prev, obst=obst, predicted=pred
            )
            rows += ctrl.value("n_limit_rows") > 0
        np.testing.assert_allclose(qd, ref, rtol=1e-7, atol=1e-9)
        q += 0.01 * qd
    assert solver == "wdls" or rows > 5
    assert np.all(q[[0, 3]] >= robot.lower[[0, 3]] - 1e-9)
