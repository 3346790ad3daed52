"""Every arm of example-robot-data with a serial chain of 6 or more joints loads without
package_dirs, starts away from singularity and outside self contact (checked with coal on
the same primitives), and tracks a short path without touching itself.

Not in the loop: so100/so101 (5 arm joints and a jaw), the Talos legs (not arms), arms on
legged robots (anymal-kinova, b1-z1: the same arms as kinova and z1). Chains through a
prismatic joint (a torso lift) are in PRISMATIC; their kinematics is also checked against
pinocchio on the same URDF."""

import numpy as np
import pytest

import redundancy as rd
from redundancy import robots
from redundancy.exceptions import ModelError
from redundancy.model.home import SIGMA_MIN, sigma_min

coal = pytest.importorskip("coal")


def _erd():
    try:
        return robots.example_robot_data_dir()
    except ModelError:
        pytest.skip("example-robot-data is not installed")


# (name, urdf, base_link, tip_link): whole chains with a prismatic torso lift
PRISMATIC = [
    (
        "tiago_with_torso",
        "robots/tiago_description/robots/tiago.urdf",
        "base_footprint",
        "arm_tool_link",
    ),
    (
        "pr2_with_torso",
        "robots/pr2_description/urdf/pr2.urdf",
        "base_footprint",
        "r_gripper_tool_frame",
    ),
]


def _coal_shape(row):
    """coal geometry and pose of a packed world row [kind, p0, p1, r] (m)."""
    kind, p0, p1, r = int(row[0]), row[1:4], row[4:7], row[7]
    c, axis = 0.5 * (p0 + p1), p1 - p0
    L = float(np.linalg.norm(axis))
    z = axis / L if L > 1e-12 else np.array([0.0, 0.0, 1.0])
    x = np.cross(z, [1.0, 0, 0] if abs(z[0]) < 0.9 else [0, 1.0, 0])
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    if kind == 0:
        g = coal.Sphere(r)
    elif kind == 1:
        g = coal.Capsule(r, 0.5 * L)
    else:
        g = coal.Cylinder(r, 0.5 * L)
    return g, coal.Transform3s(R, c)


def _coal_min_distance(robot, q):
    W = robot.bodies_world(q)
    shapes = [_coal_shape(w) for w in W]
    best = np.inf
    for i, j in robot.self_pairs:
        req, res = coal.DistanceRequest(), coal.DistanceResult()
        (ga, Ta), (gb, Tb) = shapes[i], shapes[j]
        best = min(best, coal.distance(ga, Ta, gb, Tb, req, res))
    return best


def _track(robot):
    """0.5 s along a 3 cm line (orientation held) with limits and self collision on."""
    T0 = robot.fk(robot.home)
    path = rd.Path.linear(T0[:3, 3], T0[:3, :3], T0[:3, 3] + [0.0, 0.02, -0.02], T0[:3, :3], 0.5)
    ctrl = rd.Controller(
        robot,
        [
            rd.PositionTask(path, weight=1e6, gain=10.0),
            rd.OrientationTask(path, weight=10.0, gain=10.0),
            rd.JointLimitTask(robot.lower, robot.upper, buffer=0.1, weight=1e3),
            rd.SelfCollisionTask(margin=0.01, weight=1e4),
        ],
        rd.VariableDamping(gain=0.5, maximum=20.0),
    )
    return rd.simulate(ctrl, robot.home, 0.6, 0.01)


def _check(robot):
    assert robot.n >= 6
    assert robot.within_limits(robot.home)
    assert sigma_min(robot, robot.home) >= SIGMA_MIN
    assert len(robot.self_pairs) > 0
    assert _coal_min_distance(robot, robot.home) > 0.0
    res = _track(robot)
    c = res.columns
    assert res.completed
    assert c["ep_norm"][-1] < 1e-3  # m
    assert np.min(c["dmin_self"]) > 0.0


@pytest.mark.parametrize("name", sorted(robots.ARMS))
def test_arm_loads_starts_well_and_tracks(name):
    _erd()
    robot = robots.arm(name)
    assert robot.name == name and all(robot.body_links)
    _check(robot)


@pytest.mark.parametrize("name,urdf,base,tip", PRISMATIC, ids=[p[0] for p in PRISMATIC])
def test_prismatic_chains(name, urdf, base, tip):
    d = _erd()
    robot = rd.Robot.from_urdf(d / urdf, base, tip, name=name)
    assert "prismatic" in robot.joint_types
    _check(robot)
    _check_against_pinocchio(robot, d / urdf, base, tip)


def _check_against_pinocchio(robot, path, base, tip):
    """FK and Jacobian of the chain equal pinocchio's on the whole URDF (other joints at 0)."""
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    fb, ft = model.getFrameId(base), model.getFrameId(tip)
    jts = [model.joints[model.getJointId(nm)] for nm in robot.joint_names]
    rng = np.random.default_rng(0)
    for _ in range(10):
        q = rng.uniform(np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi))
        qp = pin.neutral(model)
        for jt, qi in zip(jts, q, strict=True):
            if jt.nq == 2:  # a continuous joint: (cos, sin)
                qp[jt.idx_q : jt.idx_q + 2] = np.cos(qi), np.sin(qi)
            else:
                qp[jt.idx_q] = qi
        pin.framesForwardKinematics(model, data, qp)
        pin.computeJointJacobians(model, data, qp)
        oMb = data.oMf[fb]
        T = (oMb.inverse() * data.oMf[ft]).homogeneous
        np.testing.assert_allclose(robot.fk(q), T, atol=1e-9)
        J = pin.getFrameJacobian(model, data, ft, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[
            :, [model.joints[model.getJointId(nm)].idx_v for nm in robot.joint_names]
        ]
        R = oMb.rotation.T
        np.testing.assert_allclose(robot.jacobian(q)[:3], R @ J[:3], atol=1e-9)
        np.testing.assert_allclose(robot.jacobian(q)[3:], R @ J[3:], atol=1e-9)
