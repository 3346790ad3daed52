"""Kinematics against pinocchio (an independent oracle) and finite differences."""

import numpy as np
import pinocchio as pin
import pytest

import redundancy as rd
from redundancy.reference import kinematics as rk

PANDA_A = [0, 0, 0, 0.0825, -0.0825, 0, 0.088]
PANDA_D = [0.333, 0, 0.316, 0, 0.384, 0, 0]
PANDA_ALPHA = [0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2]


def _se3(R=None, p=None):
    R = np.eye(3) if R is None else np.asarray(R, float)
    return pin.SE3(R, np.zeros(3) if p is None else np.asarray(p, float))


def _rx(a):
    return _se3(pin.utils.rotate("x", a))


def _tx(x):
    return _se3(p=[x, 0, 0])


def _tz(z):
    return _se3(p=[0, 0, z])


def pin_chain(placements, tip):
    """A pinocchio model of revolute-z joints with the given parent placements."""
    model = pin.Model()
    parent = 0
    for i, M in enumerate(placements):
        parent = model.addJoint(parent, pin.JointModelRZ(), M, f"j{i + 1}")
    fid = model.addFrame(pin.Frame("tip", parent, 0, tip, pin.FrameType.OP_FRAME))
    return model, fid


def pin_panda():
    # Craig: joint i placed by Rx(alpha_i) Tx(a_i) Tz(d_i) in the previous joint's frame
    return pin_chain(
        [_rx(al) * _tx(a) * _tz(d) for a, d, al in zip(PANDA_A, PANDA_D, PANDA_ALPHA, strict=True)],
        _tz(0.107),
    )


def pin_standard(a, alpha, d):
    # standard DH: frame i+1 = frame i Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)
    n = len(a)
    links = [_tz(d[i]) * _tx(a[i]) * _rx(alpha[i]) for i in range(n)]
    return pin_chain([pin.SE3.Identity()] + links[:-1], links[-1])


def compare(robot, model, fid, rng, count=50):
    data = model.createData()
    for _ in range(count):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        T = data.oMf[fid].homogeneous
        assert np.allclose(robot.fk(q), T, atol=1e-12)
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        assert np.allclose(robot.jacobian(q), J, atol=1e-12)
        # joint frames {i}: pinocchio's joint i before its own rotation
        F = robot.frames(q)
        for i in range(robot.n):
            Ri = data.oMi[i + 1].homogeneous.copy()
            Ri[:3, :3] = Ri[:3, :3] @ pin.utils.rotate("z", -q[i])
            assert np.allclose(F[i], Ri, atol=1e-12)


def test_panda_against_pinocchio():
    model, fid = pin_panda()
    compare(rd.robots.panda(), model, fid, np.random.default_rng(0))


def test_rediestro_against_pinocchio():
    robot = rd.robots.rediestro()
    L = robot.characteristic_length
    alpha = np.radians([90, -90, 90, -90, 90, -90, 90])
    model, fid = pin_standard([L] * 7, alpha, [L] * 7)
    compare(robot, model, fid, np.random.default_rng(1))


def test_panda_home_flange_height():
    # q = 0: the flange sits 0.333 + 0.316 + 0.384 - 0.107 m up, 0.088 m forward
    T = rd.robots.panda().fk(np.zeros(7))
    assert np.allclose(T[:3, 3], [0.088, 0, 0.926], atol=1e-12)


@pytest.mark.parametrize("name", ["panda", "rediestro"])
def test_jacobian_finite_differences(name):
    robot = rd.robots.load(name)
    rng = np.random.default_rng(2)
    h = 1e-6
    for _ in range(10):
        q = rng.uniform(-2, 2, robot.n)
        J = robot.jacobian(q)
        T = robot.fk(q)
        for i in range(robot.n):
            dq = np.zeros(robot.n)
            dq[i] = h
            Tp, Tm = robot.fk(q + dq), robot.fk(q - dq)
            assert np.allclose(J[:3, i], (Tp[:3, 3] - Tm[:3, 3]) / (2 * h), atol=1e-8)
            W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T[:3, :3].T
            assert np.allclose(J[3:, i], [W[2, 1], W[0, 2], W[1, 0]], atol=1e-8)


def test_point_jacobian_finite_differences_and_zero_columns():
    robot = rd.robots.rediestro()
    rng = np.random.default_rng(3)
    q = rng.uniform(-2, 2, 7)
    h = 1e-6
    for link in range(0, 8):
        local = rng.normal(size=3) * 0.1
        F = robot.frames(q)
        p = F[link, :3, :3] @ local + F[link, :3, 3]
        J = robot.point_jacobian(q, link, p)
        for i in range(7):
            dq = np.zeros(7)
            dq[i] = h
            Fp, Fm = robot.frames(q + dq), robot.frames(q - dq)
            pp = Fp[link, :3, :3] @ local + Fp[link, :3, 3]
            pm = Fm[link, :3, :3] @ local + Fm[link, :3, 3]
            assert np.allclose(J[:, i], (pp - pm) / (2 * h), atol=1e-8)
        assert np.all(J[:, link:] == 0.0)


def test_compiled_matches_reference():
    robot = rd.robots.panda()
    q = np.random.default_rng(4).uniform(-2, 2, 7)
    assert np.allclose(robot.frames(q), rk.frames(robot.P, robot.axes, q), atol=1e-14)
    assert np.allclose(robot.jacobian(q), rk.jacobian(robot.P, robot.axes, q), atol=1e-14)


def test_from_dh_modified_equals_data_file():
    tip = np.eye(4)
    tip[2, 3] = 0.107
    r = rd.Robot.from_dh(PANDA_A, PANDA_ALPHA, PANDA_D, convention="modified", tip=tip)
    q = np.random.default_rng(5).uniform(-2, 2, 7)
    assert np.allclose(r.fk(q), rd.robots.panda().fk(q), atol=1e-14)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(a=[0, 1], alpha=[0], d=[0, 0]), "alpha"),
        (dict(a=[0, np.nan], alpha=[0, 0], d=[0, 0]), "non-finite"),
        (dict(a=[0], alpha=[0], d=[0], convention="craig"), "convention"),
        (dict(a=[], alpha=[], d=[]), "no joints"),
    ],
)
def test_from_dh_errors(kwargs, match):
    with pytest.raises(rd.ModelError, match=match):
        rd.Robot.from_dh(**kwargs)


def test_bad_q_is_one_line_error():
    robot = rd.robots.panda()
    with pytest.raises(rd.InputError, match=r"q: must have shape \(7,\)"):
        robot.fk(np.zeros(6))
    with pytest.raises(rd.InputError, match="finite"):
        robot.jacobian([0, 0, 0, np.nan, 0, 0, 0])
