"""URDF arms: kinematics and collision shapes against pinocchio loading the same file, the
example-robot-data Panda against the DH Panda, shape fitting, and malformed files."""

from pathlib import Path

import numpy as np
import pytest

import redundancy as rd
from redundancy import robots
from redundancy.exceptions import ModelError, ScenarioError
from redundancy.model.urdf import fit_primitive, load_urdf_robot
from redundancy.reproduce import scenario_dir
from redundancy.scenario import build_scenario

pin = pytest.importorskip("pinocchio")

DATA = Path(__file__).parent / "data" / "urdf"
ARM = DATA / "arm.urdf"
TOL = 1e-12


def _erd():
    try:
        return robots.example_robot_data_dir()
    except ModelError:
        pytest.skip("example-robot-data is not installed")


def _rot(a, q):
    """4x4 rotation by q (rad) about unit axis a."""
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + np.sin(q) * K + (1 - np.cos(q)) * K @ K
    return T


class Pin:
    """Pinocchio model, data and collision geometry of a URDF, seen from ``base``."""

    def __init__(self, path, base, package_dirs=()):
        self.model = pin.buildModelFromUrdf(str(path))
        self.data = self.model.createData()
        self.geom = pin.buildGeomFromUrdf(self.model, str(path), pin.COLLISION,
                                          package_dirs=[str(d) for d in package_dirs])
        self.gdata = pin.GeometryData(self.geom)
        self.base = base

    def update(self, robot, q):
        """Set pinocchio's joints named like ours to q (others at neutral)."""
        qp = pin.neutral(self.model)
        self.cols = []
        for name, qi in zip(robot.joint_names, q, strict=True):
            j = self.model.joints[self.model.getJointId(name)]
            if j.nq == 1:
                qp[j.idx_q] = qi
            else:  # continuous joints are (cos, sin) in pinocchio
                qp[j.idx_q:j.idx_q + 2] = np.cos(qi), np.sin(qi)
            self.cols.append(j.idx_v)
        self.q = qp
        pin.forwardKinematics(self.model, self.data, qp)
        pin.updateFramePlacements(self.model, self.data)
        pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata)
        self.inv_base = np.linalg.inv(self.frame(self.base, world=True))

    def frame(self, link, world=False):
        T = self.data.oMf[self.model.getFrameId(link, pin.BODY)].homogeneous
        return T if world else self.inv_base @ T

    def joint(self, name):
        return self.inv_base @ self.data.oMi[self.model.getJointId(name)].homogeneous

    def jacobian(self, link):
        J = pin.computeFrameJacobian(self.model, self.data, self.q,
                                     self.model.getFrameId(link, pin.BODY),
                                     pin.LOCAL_WORLD_ALIGNED)[:, self.cols]
        R = self.inv_base[:3, :3]  # pinocchio's world -> our world (the base frame)
        return np.vstack([R @ J[:3], R @ J[3:]])

    def geometry(self, name):
        g = self.geom.getGeometryId(name)
        return self.geom.geometryObjects[g].geometry, self.inv_base @ self.gdata.oMg[g].homogeneous


def _random_q(robot, rng):
    lo = np.where(np.isfinite(robot.lower), robot.lower, -4.0)
    hi = np.where(np.isfinite(robot.upper), robot.upper, 4.0)
    return rng.uniform(lo, hi)


CHAINS = [
    (ARM, "world", "tool", [DATA]),  # root link as base; fixed joints at both ends
    (ARM, "base", "l5", [DATA]),  # tip is the child of a movable joint
    (ARM, "base", "slider", [DATA]),  # a prismatic joint at the end
    (ARM, "l1b", "sensor", [DATA]),  # base mid-chain; tip fixed to a link off the path
    (DATA / "capsule.urdf", "base", "l2"),
]


def _load(spec):
    path, base, tip, *dirs = spec
    return load_urdf_robot(path, base, tip, package_dirs=dirs[0] if dirs else ()), path, base, tip


def _chains():
    out = [pytest.param(c, id=f"{c[0].stem}:{c[1]}-{c[2]}") for c in CHAINS]
    out.append(pytest.param("panda", id="erd-panda:link0-hand"))
    return out


@pytest.mark.parametrize("spec", _chains())
def test_fk_frames_and_jacobian_match_pinocchio(spec):
    pin_dirs = spec[3] if len(spec) > 3 else ()
    if spec == "panda":
        d = _erd()  # ours takes the package directory itself, pinocchio its parent
        spec = (d / "robots/panda_description/urdf/panda.urdf", "panda_link0", "panda_hand", [d])
        pin_dirs = [d.parent]
    robot, path, base, tip = _load(spec)
    ref = Pin(path, base, pin_dirs)
    rng = np.random.default_rng(6)
    fixed_on_link = None
    for _ in range(8):
        q = _random_q(robot, rng)
        ref.update(robot, q)
        F = robot.frames(q)
        np.testing.assert_allclose(robot.fk(q), ref.frame(tip), rtol=0, atol=TOL)
        np.testing.assert_allclose(robot.jacobian(q), ref.jacobian(tip), rtol=0, atol=TOL)
        for i, name in enumerate(robot.joint_names):
            # pinocchio's joint frame is after the joint's own motion, ours before it.
            if robot.joint_types[i] == "prismatic":
                undo = np.eye(4)
                undo[:3, 3] = -robot.axes[i] * q[i]
            else:
                undo = _rot(robot.axes[i], -q[i])
            ours = ref.joint(name) @ undo
            np.testing.assert_allclose(F[i], ours, rtol=0, atol=TOL)
        # frames(q)[k] (k >= 1) is fixed to the child link of movable joint k.
        rel = [np.linalg.inv(ref.frame(_child(ref, n))) @ F[k + 1]
               for k, n in enumerate(robot.joint_names)]
        if fixed_on_link is None:
            fixed_on_link = rel
        np.testing.assert_allclose(rel, fixed_on_link, rtol=0, atol=TOL)


def _child(ref, joint_name):
    """Name of the child link (BODY frame) of a pinocchio joint."""
    jid = ref.model.getJointId(joint_name)
    for f in ref.model.frames:
        if f.type == pin.BODY and f.parentJoint == jid and f.placement.isIdentity():
            return f.name
    raise AssertionError(joint_name)


def test_arm_limits_velocities_home_and_names():
    r = load_urdf_robot(ARM, "world", "tool", package_dirs=[DATA])
    assert r.joint_names == ("j1", "j2", "j3", "j4", "j5")
    np.testing.assert_array_equal(r.lower, [-2.9, -1.5, -np.inf, -0.5, 0.5])
    np.testing.assert_array_equal(r.upper, [2.9, 1.5, np.inf, 2.5, 2.0])
    np.testing.assert_array_equal(r.velocity, [2.0, 1.5, 3.0, np.inf, 1.0])  # velocity="0"
    # mid-range (0 for the continuous j3) is regular and clear of contact, so it is home
    np.testing.assert_array_equal(r.home, [0, 0, 0, 1.0, 1.25])
    assert "nearest mid-range" in r.description
    np.testing.assert_allclose(np.linalg.norm(r.axes, axis=1), 1.0)
    np.testing.assert_allclose(r.axes[1], [0.6, 0, 0.8])
    assert r.name == "testarm"
    same = rd.Robot.from_urdf(ARM, "world", "tool", package_dirs=[DATA])
    np.testing.assert_array_equal(same.P, r.P)
    np.testing.assert_array_equal(same.bodies, r.bodies)


# Our bodies for arm.urdf world -> tool, in order: by chain link, chain links before the
# links fixed to them, URDF order inside a link. (pinocchio geometry name, link index)
ARM_BODIES = [("base_0", 0), ("l1_0", 1), ("l1b_0", 1), ("l2_0", 2), ("l3_0", 3),
              ("l3c_0", 3), ("l4_0", 4), ("sensor_0", 4), ("l5_0", 5), ("l5_1", 5),
              ("tool_0", 5)]


def _inside(row, X, tol=TOL):
    """Vertices X (k,3) inside a packed world row [kind, p0, p1, r]; also their largest
    distance to the surface from inside, relative to r (1 = touching)."""
    kind, p0, p1, r = int(row[0]), row[1:4], row[4:7], row[7]
    if kind == 0:
        d = np.linalg.norm(X - p0, axis=1)
        return bool(np.all(d <= r + tol)), d.max() / r
    u = p1 - p0
    L = np.linalg.norm(u)
    u = u / L
    t = (X - p0) @ u
    radial = np.linalg.norm(X - p0 - np.outer(t, u), axis=1)
    if kind == 2:
        ok = np.all(radial <= r + tol) & np.all(t >= -tol) & np.all(t <= L + tol)
        return bool(ok), max(radial.max() / r, 1.0)
    tc = np.clip(t, 0, L)
    d = np.linalg.norm(X - p0 - np.outer(tc, u), axis=1)
    return bool(np.all(d <= r + tol)), d.max() / r


def test_bodies_move_with_links_as_pinocchio_geometry():
    coal = pytest.importorskip("coal")
    robot = load_urdf_robot(ARM, "world", "tool", package_dirs=[DATA])
    ref = Pin(ARM, "world", [DATA])
    assert robot.bodies.shape[0] == len(ARM_BODIES)  # side_link (off a joint) is left out
    np.testing.assert_array_equal(robot.bodies[:, 0], [k for _, k in ARM_BODIES])
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = _random_q(robot, rng)
        ref.update(robot, q)
        W = robot.bodies_world(q)
        for row, (name, _) in zip(W, ARM_BODIES, strict=True):
            g, T = ref.geometry(name)
            if isinstance(g, coal.Sphere):
                assert row[0] == 0 and row[7] == pytest.approx(g.radius, abs=TOL)
                np.testing.assert_allclose(row[1:4], T[:3, 3], rtol=0, atol=TOL)
            elif isinstance(g, coal.Cylinder):  # URDF cylinders: along local z, centred
                assert row[0] == 2 and row[7] == pytest.approx(g.radius, abs=TOL)
                h = g.halfLength
                np.testing.assert_allclose(row[1:4], T[:3, :3] @ [0, 0, -h] + T[:3, 3],
                                           rtol=0, atol=TOL)
                np.testing.assert_allclose(row[4:7], T[:3, :3] @ [0, 0, h] + T[:3, 3],
                                           rtol=0, atol=TOL)
            else:  # box or mesh: the fitted primitive encloses every vertex, and touches
                if isinstance(g, coal.Box):
                    s = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
                    V, tol = s * g.halfSide, TOL
                else:
                    # pinocchio applies the mesh scale; assimp reads float32 (1e-8 m here)
                    V, tol = np.asarray(g.vertices()), 1e-8
                X = V @ T[:3, :3].T + T[:3, 3]
                ok, reach = _inside(row, X, tol)
                assert ok, name
                assert reach > 1 - 1e-6, name


def test_capsules_are_kept():
    path = DATA / "capsule.urdf"
    robot = load_urdf_robot(path, "base", "l2")
    ref = Pin(path, "base")
    assert robot.bodies[:, 1].tolist() == [1, 1, 1]
    spec = [("base", (0, 0, 0.05), 0.1, 0.06), ("l1", (0.15, 0, 0), 0.3, 0.04),
            ("l2", (0.1, 0, 0), 0.2, 0.03)]
    q = np.array([0.7, -2.0])
    ref.update(robot, q)
    W = robot.bodies_world(q)
    for row, (link, c, length, r) in zip(W, spec, strict=True):
        T = ref.frame(link)
        O = np.eye(4)
        O[:3, 3] = c
        if link != "base":  # these capsules lie along the link x axis (rpy 0 pi/2 0)
            O[:3, :3] = _rot(np.array([0, 1.0, 0]), np.pi / 2)[:3, :3]
        G = T @ O
        np.testing.assert_allclose(row[1:4], G[:3, :3] @ [0, 0, -length / 2] + G[:3, 3],
                                   atol=TOL)
        np.testing.assert_allclose(row[4:7], G[:3, :3] @ [0, 0, length / 2] + G[:3, 3],
                                   atol=TOL)
        assert row[7] == r


@pytest.mark.parametrize("seed", range(8))
def test_fit_encloses_every_vertex_and_is_tight(seed):
    rng = np.random.default_rng(seed)
    # Points of a capsule (segment point + r * unit vector), randomly placed: the fit is
    # no bigger than that capsule.
    r, L = rng.uniform(0.02, 0.1), rng.uniform(0.0, 0.4)
    n = 400
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    t = np.where(rng.random(n) < 0.5, rng.uniform(-0.5, 0.5, n), np.sign(u[:, 2]) * 0.5) * L
    X = r * u + np.outer(t, [0, 0, 1])
    R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    X = X @ R.T + rng.normal(size=3)
    kind, p0, p1, rad = fit_primitive(X)
    row = np.array([kind, *p0, *p1, rad])
    assert _inside(row, X)[0]
    vol = np.pi * rad**2 * np.linalg.norm(p1 - p0) + (4 / 3 * np.pi * rad**3 if kind < 2 else 0)
    assert vol <= 1.02 * (np.pi * r * r * L + 4 / 3 * np.pi * r**3)
    # Any cloud (here a random box-like one) is enclosed.
    Y = rng.uniform(-1, 1, (50, 3)) * rng.uniform(0.01, 0.3, 3)
    k2, a, b, r2 = fit_primitive(Y)
    assert _inside(np.array([k2, *a, *b, r2]), Y)[0]


def test_fit_picks_cylinder_for_a_drum():
    th = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ring = np.column_stack([0.05 * np.cos(th), 0.05 * np.sin(th)])
    X = np.vstack([np.column_stack([ring, np.full(24, z)]) for z in (-0.1, 0.1)])
    kind, p0, p1, r = fit_primitive(X)
    assert kind == 2
    assert r == pytest.approx(0.05, abs=1e-8)
    assert np.linalg.norm(p1 - p0) == pytest.approx(0.2, abs=1e-8)


def test_package_dirs_may_be_the_package_itself():
    a = load_urdf_robot(ARM, "world", "tool", package_dirs=[DATA])
    b = load_urdf_robot(ARM, "world", "tool", package_dirs=[DATA / "nothing", DATA / "testpkg"])
    np.testing.assert_array_equal(a.bodies, b.bodies)


def test_bodies_override_replaces_the_named_links():
    base = load_urdf_robot(ARM, "world", "tool", package_dirs=[DATA])
    over = [{"link": "l2", "kind": "capsule", "p0": [0, 0, 0], "p1": [0.3, 0, 0], "radius": 0.04},
            {"link": 3, "kind": "sphere", "center": [0.1, 0, 0], "radius": 0.05},
            {"link": "sensor", "kind": "none"}]
    robot = load_urdf_robot(ARM, "world", "tool", package_dirs=[DATA], bodies=over)
    # l2 and l3 (link 3 = child of j3) replaced, sensor dropped; l3c (also on link 3) kept.
    assert robot.bodies.shape[0] == base.bodies.shape[0] - 1
    ref = Pin(ARM, "world", [DATA])
    q = _random_q(robot, np.random.default_rng(3))
    ref.update(robot, q)
    W = robot.bodies_world(q)
    T2, T3 = ref.frame("l2"), ref.frame("l3")
    got = {(int(r[0]), round(r[7], 6)): r for r in W}
    np.testing.assert_allclose(got[(1, 0.04)][4:7], T2[:3, :3] @ [0.3, 0, 0] + T2[:3, 3],
                               atol=TOL)
    np.testing.assert_allclose(got[(0, 0.05)][1:4], T3[:3, :3] @ [0.1, 0, 0] + T3[:3, 3],
                               atol=TOL)
    assert np.sum(robot.bodies[:, 0] == 3) == 2
    assert np.sum(robot.bodies[:, 0] == 4) == 1


MALFORMED = [
    ("missing file", (DATA / "nope.urdf", "a", "b"), r"URDF file not found: .*nope\.urdf"),
    ("not XML", (DATA / "notxml.urdf", "a", "a"), r"notxml\.urdf: not valid XML"),
    ("unknown base", (ARM, "basis", "tool"), r"base_link 'basis' is not a link"),
    ("unknown tip", (ARM, "base", "toool"), r"tip_link 'toool' is not a link"),
    ("branch", (ARM, "l3", "side_link"),
     r"tip_link 'side_link' is not downstream of base_link 'l3'"),
    ("reversed", (ARM, "tool", "base"), r"tip_link 'base' is not downstream of base_link 'tool'"),
    ("no movable joint", (ARM, "l3", "l3c"), r"no revolute, continuous or prismatic joint"),
    ("planar", (ARM, "l1", "planer"), r"joint 'plane' has unsupported type 'planar'"),
    ("floating", (ARM, "world", "floater"), r"joint 'float' has unsupported type 'floating'"),
    ("planar", (ARM, "base", "planer"), r"joint 'plane' has unsupported type 'planar'"),
    ("no limit", (DATA / "nolimit.urdf", "base", "l2"),
     r"nolimit\.urdf: revolute joint 'elbow' has no <limit>"),
    ("mimic", (DATA / "mimic.urdf", "base", "l2"), r"joint 'j2' is a mimic joint"),
    ("missing mesh", (DATA / "badmesh.urdf", "base", "missing"),
     r"link 'missing' collision 0: mesh file not found: .*nowhere\.stl"),
    ("broken mesh", (DATA / "badmesh.urdf", "base", "broken"),
     r"link 'broken' collision 0: cannot load mesh .*broken\.stl"),
    ("unknown package", (DATA / "badmesh.urdf", "base", "nopkg"),
     r"cannot resolve 'package://nopkg/meshes/x\.stl'"),
]


@pytest.mark.parametrize("label, args, pattern", MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_urdf_is_one_line_model_error(label, args, pattern):
    with pytest.raises(ModelError, match=pattern) as info:
        load_urdf_robot(*args, package_dirs=[DATA])
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("bodies, pattern", [
    ([{"link": "side_link", "kind": "sphere", "p0": [0, 0, 0], "radius": 0.1}],
     r"bodies\[0\]\.link: 'side_link' is not a link of the chain"),
    ([{"link": 9, "kind": "sphere", "p0": [0, 0, 0], "radius": 0.1}], r"must be in 0\.\.5"),
    ([{"link": "l1", "kind": "cube", "p0": [0, 0, 0], "radius": 0.1}], r"bodies\[0\]\.kind"),
    ([{"link": "l1", "kind": "sphere", "p0": [0, 0, 0], "radius": 0.1, "colour": 1}],
     r"unknown key 'colour'"),
    ([{"link": "l1", "kind": "sphere", "p0": [0, 0, 0]}], r"missing 'radius'"),
])
def test_bad_bodies_override(bodies, pattern):
    with pytest.raises(ModelError, match=pattern):
        load_urdf_robot(ARM, "world", "tool", package_dirs=[DATA], bodies=bodies)


def _scenario(**robot):
    return {"robot": {"urdf": "arm.urdf", "base_link": "world", "tip_link": "tool",
                      "package_dirs": ["."], **robot},
            "duration": 0.05, "tasks": {"position": {"weight": 1.0, "gain": 1.0}}}


def test_scenario_with_a_urdf_robot_runs():
    sc = build_scenario(_scenario(), base_dir=DATA)
    assert sc.robot.n == 5 and sc.robot.bodies.shape[0] == len(ARM_BODIES)
    assert sc.run().completed


@pytest.mark.parametrize("robot, pattern", [
    ({"base_link": "l1", "tip_link": "planer"},
     r"^robot: arm\.urdf: joint 'plane' has unsupported type 'planar'$"),
    ({"urdf": "gone.urdf"}, r"^robot: URDF file not found: .*gone\.urdf$"),
    ({"base_link": "l3", "tip_link": "side_link"}, r"^robot: arm\.urdf: tip_link 'side_link'"),
    ({"bodies": [{"link": "nowhere", "kind": "sphere", "p0": [0, 0, 0], "radius": 1}]},
     r"^robot: bodies\[0\]\.link: 'nowhere'"),
])
def test_scenario_with_a_bad_urdf_robot(robot, pattern):
    with pytest.raises(ScenarioError, match=pattern):
        build_scenario(_scenario(**robot), base_dir=DATA)


# ------------------------------------------------------------------ the example-robot-data Panda
def test_urdf_panda_is_the_dh_panda():
    _erd()
    u, p = robots.load("panda_urdf"), robots.panda()
    assert "panda_urdf" in robots.BUILTIN
    np.testing.assert_array_equal(u.lower, p.lower)
    np.testing.assert_array_equal(u.upper, p.upper)
    np.testing.assert_array_equal(u.velocity, p.velocity)
    np.testing.assert_allclose(u.home, p.home, atol=1e-12)
    np.testing.assert_array_equal(u.self_pairs, p.self_pairs)
    rng = np.random.default_rng(8)
    for _ in range(10):
        q = rng.uniform(p.lower, p.upper)
        # panda_link8 is the DH flange (0.107 m past joint 7): the fixed transform is I, and
        # every joint frame coincides too.
        np.testing.assert_allclose(u.frames(q), p.frames(q), rtol=0, atol=TOL)
        np.testing.assert_allclose(u.jacobian(q), p.jacobian(q), rtol=0, atol=TOL)
        np.testing.assert_allclose(u.bodies_world(q), p.bodies_world(q), rtol=0, atol=TOL)


def test_urdf_panda_hand_is_the_flange_turned_by_minus_45_degrees():
    d = _erd()
    hand = load_urdf_robot(d / "robots/panda_description/urdf/panda.urdf", "panda_link0",
                           "panda_hand", package_dirs=[d])
    p = robots.panda()
    q = np.random.default_rng(9).uniform(p.lower, p.upper)
    np.testing.assert_allclose(hand.fk(q), p.fk(q) @ _rot(np.array([0, 0, 1.0]), -np.pi / 4),
                               rtol=0, atol=TOL)
    # Collision meshes: one fitted primitive per link mesh plus the hand's (fingers hang on
    # prismatic joints and are left out).
    assert hand.bodies.shape[0] == 9


@pytest.mark.parametrize("dh, urdf", [("panda_track", "urdf_panda_track"),
                                      ("panda_moca_w1e4", "urdf_panda_moca")])
def test_book_experiments_run_on_the_urdf_panda(dh, urdf):
    _erd()
    a = rd.load_scenario(scenario_dir() / f"{dh}.toml").run()
    b = rd.load_scenario(scenario_dir() / f"{urdf}.toml").run()
    assert a.completed and b.completed and len(a) == len(b)
    np.testing.assert_allclose(b.frames, a.frames, rtol=0, atol=1e-9)


# ----------------------------------------------------------------------------- sources
def _same(a, b):
    for nm in ("P", "axes", "lower", "upper", "velocity", "home", "bodies", "self_pairs"):
        np.testing.assert_array_equal(getattr(a, nm), getattr(b, nm), err_msg=nm)
    assert a.joint_names == b.joint_names and a.body_links == b.body_links
    assert a.pair_report == b.pair_report


def test_urdf_path_string_and_file_object_give_the_same_robot(monkeypatch):
    # the string and the file object have no folder of their own: meshes resolve from
    # package_dirs, and relative mesh paths from the working directory
    monkeypatch.chdir(DATA)
    by_path = rd.Robot.from_urdf(ARM, "world", "tool", package_dirs=[DATA])
    text = ARM.read_text()
    by_text = rd.Robot.from_urdf(text, "world", "tool", package_dirs=[DATA])
    with open(ARM, "rb") as fb:
        by_file = rd.Robot.from_urdf(fb, "world", "tool", package_dirs=[DATA])
    with open(ARM) as ft:
        by_text_file = rd.Robot.from_urdf(ft, "world", "tool", package_dirs=[DATA])
    for other in (by_text, by_file, by_text_file):
        _same(by_path, other)
    assert by_path.bodies.shape[0] == len(ARM_BODIES)


def test_package_uri_resolves_from_the_folders_above_the_urdf():
    # arm.urdf names package://testpkg/...: testpkg sits next to it
    a = rd.Robot.from_urdf(ARM, "world", "tool")
    b = rd.Robot.from_urdf(ARM, "world", "tool", package_dirs=[DATA])
    _same(a, b)


def test_package_uri_resolves_from_ros_package_path(monkeypatch, tmp_path):
    monkeypatch.chdir(DATA)
    text = ARM.read_text()
    with pytest.raises(ModelError):
        rd.Robot.from_urdf(text, "world", "tool")  # a string has no folders above it
    monkeypatch.setenv("ROS_PACKAGE_PATH", f"{tmp_path}:{DATA}")
    _same(rd.Robot.from_urdf(text, "world", "tool"), rd.Robot.from_urdf(ARM, "world", "tool"))


def test_unresolved_package_lists_where_it_looked(monkeypatch):
    monkeypatch.setenv("ROS_PACKAGE_PATH", "/nonexistent/ros")
    text = ARM.read_text().replace("package://testpkg/", "package://nopkg/")
    with pytest.raises(ModelError) as e:
        rd.Robot.from_urdf(text, "world", "tool", package_dirs=["/nonexistent/mine"])
    msg = str(e.value)
    assert "\n" not in msg and "'nopkg'" in msg
    for where in ("package_dirs [/nonexistent/mine]", "ROS_PACKAGE_PATH [/nonexistent/ros]",
                  "folders above the URDF [none]", "installed packages"):
        assert where in msg, where


UR5 = "robots/ur_description/urdf/ur5_robot.urdf"
UR5_SRDF = "robots/ur_description/srdf/ur5.srdf"


def test_urdf_and_srdf_given_as_package_uris_load():
    erd = _erd()
    a = rd.Robot.from_urdf(f"package://example-robot-data/{UR5}", "base_link", "tool0",
                           srdf=f"package://example-robot-data/{UR5_SRDF}")
    b = rd.Robot.from_urdf(erd / UR5, "base_link", "tool0", srdf=erd / UR5_SRDF)
    _same(a, b)


@pytest.mark.parametrize("which", ["urdf", "srdf"])
def test_a_bad_package_uri_is_printed_as_given(which):
    bad = "package://no_such_pkg/robots/x/arm.urdf"
    src, srdf = (bad, None) if which == "urdf" else (ARM, bad)
    with pytest.raises(ModelError) as e:
        rd.Robot.from_urdf(src, "world", "tool", srdf=srdf)
    msg = str(e.value)
    assert "\n" not in msg and f"'{bad}'" in msg and "'no_such_pkg'" in msg, msg


def test_urdf_string_errors_are_one_line():
    with pytest.raises(ModelError, match=r"^<urdf string>: not valid XML"):
        rd.Robot.from_urdf("<robot name='x'><link name='a'>", "a", "b")
    with pytest.raises(ModelError, match="URDF file not found"):
        rd.Robot.from_urdf("no/such/file.urdf", "a", "b")


# ----------------------------------------------------------------------------- SRDF, pairs
SRDF = DATA / "arm.srdf"


def _pairs_by_links(r):
    return {frozenset((r.body_links[i], r.body_links[j])) for i, j in r.self_pairs}


def test_srdf_pairs_are_honoured_and_its_group_state_is_home():
    plain = rd.Robot.from_urdf(ARM, "world", "tool")
    r = rd.Robot.from_urdf(ARM, "world", "tool", srdf=SRDF)
    before, after = _pairs_by_links(plain), _pairs_by_links(r)
    assert frozenset(("base", "l4")) in before and frozenset(("l1", "l3")) in before
    assert after == before - {frozenset(("base", "l4")), frozenset(("l1", "l3"))}
    reasons = {frozenset((r.body_links[i], r.body_links[j])): why for (i, j), why in r.pair_report}
    assert reasons[frozenset(("base", "l4"))] == "srdf: Never"
    assert reasons[frozenset(("l1", "l3"))] == "srdf: User"
    np.testing.assert_array_equal(r.home, [0.3, 0.2, 0.1, 1.0, 1.0])  # "ready", not "partial"
    assert "group_state 'ready'" in r.description
    # the same SRDF as text and as a file object
    with open(SRDF) as f:
        _same(r, rd.Robot.from_urdf(ARM, "world", "tool", srdf=f))
    _same(r, rd.Robot.from_urdf(ARM, "world", "tool", srdf=SRDF.read_text()))


def test_include_and_exclude_win_over_the_automatic_choice():
    r = rd.Robot.from_urdf(
        ARM, "world", "tool", srdf=SRDF,
        self_pairs={"include": [["base", "l4"]], "exclude": [["base", "l3"]]},
    )
    got = _pairs_by_links(r)
    assert frozenset(("base", "l4")) in got and frozenset(("base", "l3")) not in got
    reasons = {frozenset((r.body_links[i], r.body_links[j])): why for (i, j), why in r.pair_report}
    assert reasons[frozenset(("base", "l3"))] == "excluded"
    assert frozenset(("base", "l4")) not in reasons
    with pytest.raises(ModelError, match="self_pairs.include: link 'nolink'"):
        rd.Robot.from_urdf(ARM, "world", "tool", self_pairs={"include": [["base", "nolink"]]})


def test_sampled_reasons_hold_on_fresh_samples():
    """'never' pairs stay apart and enabled pairs are sometimes close, on samples drawn with
    another seed, measured by geometry.distance on bodies_world (another code path)."""
    from redundancy.geometry import distance, robot_bodies
    from redundancy.model.pairs import sample_configurations

    r = rd.Robot.from_urdf(ARM, "world", "tool")
    never = [p for p, why in r.pair_report if why == "never"]
    assert never
    dmin = {p: np.inf for p in never}
    for q in sample_configurations(r, 200, seed=123):
        shapes = robot_bodies(r, q)
        for i, j in never:
            dmin[(i, j)] = min(dmin[(i, j)], distance(shapes[i], shapes[j]).distance)
    assert min(dmin.values()) > 0.0
    adjacent = {p for p, why in r.pair_report if why == "adjacent"}
    links = r.bodies[:, 0]
    assert all(abs(links[i] - links[j]) <= 1 for i, j in adjacent)
    assert all(abs(links[i] - links[j]) > 1 for i, j in r.self_pairs)


def test_pair_report_prints_link_names(capsys):
    from redundancy.model.pairs import print_report

    r = rd.Robot.from_urdf(ARM, "world", "tool", srdf=SRDF)
    print_report(r)
    out = capsys.readouterr().out.splitlines()
    assert len(out) == len(r.pair_report) + 1
    assert "srdf: User" in "\n".join(out) and out[-1].startswith("testarm: ")


def test_scenario_names_urdf_and_srdf_relative_or_as_package(tmp_path):
    import shutil

    shutil.copytree(DATA, tmp_path / "d")
    raw = {"robot": {"urdf": "d/arm.urdf", "srdf": "d/arm.srdf", "base_link": "world",
                     "tip_link": "tool"}, "duration": 0.05}
    sc = build_scenario(raw, base_dir=tmp_path)
    np.testing.assert_array_equal(sc.robot.home, [0.3, 0.2, 0.1, 1.0, 1.0])
    # package:// from the scenario's folder upwards: tmp/mypkg is a package with the files
    shutil.copytree(DATA, tmp_path / "mypkg")
    raw["robot"].update(urdf="package://mypkg/arm.urdf", srdf="package://mypkg/arm.srdf")
    sc2 = build_scenario(raw, base_dir=tmp_path / "d")
    _same(sc.robot, sc2.robot)
    raw["robot"]["urdf"] = "package://nopkg/arm.urdf"
    with pytest.raises(ScenarioError, match=r"^robot: cannot resolve 'package://nopkg/arm.urdf'"):
        build_scenario(raw, base_dir=tmp_path)


# ----------------------------------------------------------------------------- start checks
def test_a_run_that_starts_singular_or_in_contact_warns():
    import warnings

    from redundancy.model.home import StartWarning, sigma_min, warn_start
    from redundancy.model.pairs import pair_distances, sample_configurations

    _erd()
    raw = {"robot": "ur5", "duration": 0.02, "initial": {"q": [0.0] * 6}}
    sc = build_scenario(raw)
    # UR5 stretched out at zero: the wrist axes line up; sigma_min from numpy's SVD
    J = sc.robot.jacobian(np.zeros(6))
    assert np.linalg.svd(J, compute_uv=False)[-1] < 1e-9
    with pytest.warns(StartWarning, match=r"^ur5: the run starts near a singularity"):
        sc.run()
    r = sc.robot
    contact = next(q for q in sample_configurations(r, 500, seed=5)
                   if pair_distances(r, q, r.self_pairs).min() < -1e-3
                   and sigma_min(r, q) > 0.1)
    with pytest.warns(StartWarning, match=r"in self contact \(.+ overlap by [0-9.]+ mm\)"):
        warn_start(r, contact)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert warn_start(r, r.home) == []


def test_home_given_by_name_or_angles_and_default_pairs():
    r = rd.Robot.from_urdf(ARM, "world", "tool", srdf=SRDF, home="ready")
    np.testing.assert_array_equal(r.home, [0.3, 0.2, 0.1, 1.0, 1.0])
    with pytest.raises(ModelError, match="home: group_state 'partial' does not set joint 'j2'"):
        rd.Robot.from_urdf(ARM, "world", "tool", srdf=SRDF, home="partial")
    with pytest.raises(ModelError, match=r"home: no group_state 'nope' in the SRDF"):
        rd.Robot.from_urdf(ARM, "world", "tool", srdf=SRDF, home="nope")
    # a given home where enabled pairs overlap: those pairs are left out as "default"
    from redundancy.model.pairs import pair_distances, sample_configurations

    free = rd.Robot.from_urdf(ARM, "world", "tool")
    q = next((q for q in sample_configurations(free, 2000, seed=9)
              if pair_distances(free, q, free.self_pairs).min() < 0), None)
    if q is None:
        pytest.skip("no sampled configuration of arm.urdf has an enabled pair in contact")
    hit = {tuple(p) for p, d in zip(free.self_pairs.tolist(),
                                    pair_distances(free, q, free.self_pairs), strict=True)
           if d < 0}
    r = rd.Robot.from_urdf(ARM, "world", "tool", home=q)
    np.testing.assert_array_equal(r.home, q)
    assert {p for p, why in r.pair_report if why == "default"} == hit
    assert not hit & {tuple(p) for p in r.self_pairs.tolist()}
