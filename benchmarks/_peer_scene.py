"""The Panda scene of ``benchmarks/peers.py``, built three times: for this library, for pink
(a pinocchio model + coal collision model) and for mink (an MJCF string for MuJoCo).

Everything is derived from one source, :func:`redundancy.robots.panda`: the chain placements
``P``, the joint axes, the limits, the capsule/sphere ``bodies`` and the ``self_pairs``. The
obstacles, the end-effector path and every task parameter are module constants here, so
the three controllers see the same numbers. Quality metrics are computed by
:func:`metrics` with this library's kinematics and its reference distance function on the
configurations each controller produced, so they are measured the same way for all three.

Lengths m, angles rad, times s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import redundancy as rd
from redundancy.model.dh import rot_z
from redundancy.reference.distance import prim_distance
from redundancy.reference.kinematics import z_to

# ---------------------------------------------------------------- the scene
DT = 0.01  # control period (s)
T_PATH = 2.0  # duration of the end-effector motion (s); then hold
OFFSET = np.array([0.15, 0.2, -0.1])  # end-effector displacement from the home pose (m)
YAW = np.pi / 2  # rotation of the end effector about the world z axis (rad)

OBST_RADIUS = 0.07  # m
# Straight lines at 0.2 m/s: start centre (m) and velocity (m/s). "A" sweeps over the
# elbow towards -y (closest at t ~ 1.5 s), "B" under the forearm towards +y (t ~ 2.1 s).
# Placed so that the arm tracking the path with no avoidance at all would pass ~0.01 m
# from each: inside every library's keep-out distance, so all have to act, but never
# through the arm (see peers.py's "without any avoidance" line).
OBSTACLES = (
    (np.array([-0.03, 0.32, 0.81]), np.array([0.0, -0.2, 0.0])),
    (np.array([0.22, -0.30, 0.515]), np.array([0.0, 0.2, 0.0])),
)

# Distances. Ours has soft tasks that switch on at an influence distance (the obstacle SOI
# margin, the self-collision margin) and push back towards it; pink's barrier and mink's
# limit are hard floors (pink: d_min, one for all pairs, so the obstacle spheres in its
# collision model are inflated by CLEAR_OBS - CLEAR_SELF; mink: minimum_distance_from_
# collisions of two limits) with mink's own influence distance (collision_detection_distance).
INFLUENCE_OBS = 0.05  # ours: SOI margin; mink: detection distance (m)
INFLUENCE_SELF = 0.04  # ours: self-collision margin; mink: detection distance (m)
CLEAR_OBS = 0.03  # pink/mink: minimum distance to an obstacle (m)
CLEAR_SELF = 0.01  # pink/mink: minimum self distance (m); the home pose has a
#                                pair at 0.016 m, so a floor of 0.04 would start violated

# Weights: ours per m^2 / rad^2 against W_v = I; pink/mink costs are their square roots
# against a Tikhonov damping of 1 (the same quadratic program without constraints).
W_POS, W_ORI, W_V = 1e7, 10.0, 1.0
K_POS, K_ORI = 10.0, 10.0  # ours: feedback gains (1/s); pink/mink track dead-beat
W_OBS, K_OBS = 1e4, 1.0
W_SELF, K_SELF = 1e4, 2.0
JL_BUFFER, W_JL, K_JL = np.radians(10.0), 1000.0, 2.0
POSTURE_COST = 1e-3  # pink/mink PostureTask towards home (cost / rad)
PINK_BARRIER_GAIN = 20.0  # 1/s; with pink's default 1 (or 5) its QP turns infeasible
#                                once a 0.2 m/s ball reaches the arm
MINK_COLLISION_GAIN = 0.85  # mink's default (fraction of the gap per step)


@dataclass
class Scene:
    """The robot, the desired path and the obstacle lines."""

    robot: rd.Robot
    path: rd.Path
    starts: np.ndarray  # (o, 3) obstacle centres at t = 0 (m)
    velocities: np.ndarray  # (o, 3) m/s

    @property
    def n_obstacles(self) -> int:
        return self.starts.shape[0]

    def centres(self, t: float) -> np.ndarray:
        """(o, 3) obstacle centres at time t (m)."""
        return self.starts + t * self.velocities

    def obstacle_rows(self, t: float) -> np.ndarray:
        """(o, 8) packed sphere rows at time t (m)."""
        c = self.centres(t)
        out = np.zeros((c.shape[0], 8))
        out[:, 1:4] = c
        out[:, 4:7] = c
        out[:, 7] = OBST_RADIUS
        return out

    def target(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired end-effector position (m) and rotation at time t."""
        p, R, _, _ = self.path(t)
        return np.asarray(p), np.asarray(R)


def make_scene(obstacles=OBSTACLES, robot: rd.Robot | None = None, offset=OFFSET,
               yaw: float = YAW) -> Scene:
    """The Panda (or ``robot``), a path from home to home + ``offset`` (m) turning ``yaw``
    (rad) about world z over T_PATH, and ``obstacles``: (centre at t = 0, velocity) pairs."""
    robot = rd.robots.panda() if robot is None else robot
    T0 = robot.fk(robot.home)
    p1 = T0[:3, 3] + np.asarray(offset, float)
    R1 = rot_z(yaw)[:3, :3] @ T0[:3, :3]
    path = rd.Path.linear(T0[:3, 3], T0[:3, :3], p1, R1, T_PATH)
    starts = np.array([o[0] for o in obstacles], dtype=float).reshape(-1, 3)
    vels = np.array([o[1] for o in obstacles], dtype=float).reshape(-1, 3)
    return Scene(robot, path, starts, vels)


def _nominal_qs(scene: Scene, steps: int, every: int) -> list[tuple[float, np.ndarray]]:
    """(t, q) every ``every`` steps of our controller tracking the scene's path with no
    obstacle task."""
    bare = Scene(scene.robot, scene.path, np.zeros((0, 3)), np.zeros((0, 3)))
    ctrl = ours_controller(bare)
    q = scene.robot.home.copy()
    out = []
    for k in range(steps):
        if k % every == 0:
            out.append((k * DT, q.copy()))
        q = q + DT * ctrl.step(q, k * DT)
    return out


def near_obstacles(count: int = 16, seed: int = 3, band=(0.02, 0.06), speed: float = 0.05,
                   steps: int = 300) -> tuple:
    """``count`` balls (radius OBST_RADIUS) drifting at ``speed`` m/s in random directions,
    each of which the arm, tracking the default path with no avoidance, passes within
    ``band`` (m) of: all of them near the arm, none through it. Deterministic (``seed``)."""
    scene = make_scene(())
    nominal = [(t, scene.robot.bodies_world(q)) for t, q in _nominal_qs(scene, steps, 5)]
    rng = np.random.default_rng(seed)
    picked = []
    while len(picked) < count:
        c = rng.uniform([-0.5, -0.5, 0.05], [0.7, 0.7, 1.1])
        v = rng.normal(size=3)
        v *= speed / np.linalg.norm(v)
        d = np.inf
        for t, W in nominal:
            ball = np.array([0.0, *(c + t * v), *(c + t * v), OBST_RADIUS])
            d = min(d, min(prim_distance(W[j], ball)[0] for j in range(W.shape[0])))
            if d < band[0]:
                break
        if band[0] <= d <= band[1]:
            picked.append((c, v))
    return tuple(picked)


SELF_OFFSET = np.array([-0.25, -0.2, -0.4])  # m: folds the arm onto itself (see SCENES)

SCENES = {
    # name: (what it is, builder)
    "two-balls": ("the default: two balls at 0.2 m/s cross the path (docs/peers.md)",
                  lambda: make_scene()),
    "16-balls": ("16 balls drifting at 0.05 m/s, each passing 0.02-0.06 m from the arm "
                 "(near_obstacles)", lambda: make_scene(near_obstacles())),
    "self": ("no obstacles; the hand moves 0.25 m back, 0.2 m aside and 0.4 m down, which "
             "folds the arm: up to 7 self pairs inside the 0.04 m margin",
             lambda: make_scene((), offset=SELF_OFFSET, yaw=0.0)),
}


# ---------------------------------------------------------------- this library
def ours_controller(scene: Scene, *, diagnostics: bool = False) -> rd.Controller:
    r = scene.robot
    obstacles = [
        rd.MovingObstacle(
            scene.obstacle_rows(0.0)[k],
            soi_margin=INFLUENCE_OBS,
            motion=rd.Linear(scene.velocities[k]),
        )
        for k in range(scene.n_obstacles)
    ]
    tasks = [
        rd.PositionTask(scene.path, W_POS, K_POS),
        rd.OrientationTask(scene.path, W_ORI, K_ORI),
        rd.JointLimitTask(r.lower, r.upper, JL_BUFFER, W_JL, K_JL),
        rd.SelfCollisionTask(INFLUENCE_SELF, W_SELF, K_SELF, "smooth"),
    ]
    if obstacles:
        tasks.append(rd.ObstacleTask(obstacles, W_OBS, K_OBS, "smooth"))
    return rd.Controller(r, tasks, rd.FixedDamping(W_V), diagnostics=diagnostics)


def ours_qp_controller(scene: Scene) -> rd.Controller:
    """The same tasks under hard limits (``solver="qp"``), with the library's default pose
    weights and gains (W_P = 1e7, W_O = 1e3, K = min(100, 1/dt) = 100 1/s): joint position
    and speed limits, and velocity dampers keeping the clearances that pink and mink keep as
    floors (CLEAR_OBS, CLEAR_SELF), active from the same influence distances, at the
    library's default damper rates (20 and 25 1/s of the gap; before 2026-12-18: K = 50 and
    xi = 0.5 m/s)."""
    soft = ours_controller(scene)
    tasks = [  # the library's defaults for the pose (docs/design.md, "Choosing weights")
        rd.PositionTask(scene.path) if isinstance(t, rd.PositionTask)
        else rd.OrientationTask(scene.path) if isinstance(t, rd.OrientationTask)
        else t
        for t in soft.tasks
    ]
    limits = [
        rd.JointPositionLimit(),
        rd.JointVelocityLimit(),
        rd.ObstacleLimit(safety=CLEAR_OBS, influence=CLEAR_OBS + INFLUENCE_OBS),
        rd.SelfCollisionLimit(safety=CLEAR_SELF, influence=INFLUENCE_SELF),
    ]
    return rd.Controller(
        scene.robot, tasks, soft.damping, diagnostics=False, solver="qp", limits=limits
    )


def ours_qp_hard_controller(scene: Scene) -> rd.Controller:
    """As :func:`ours_qp_controller`, but the soft obstacle and self-collision tasks are
    given no weight: under their hard dampers the QP mode then weighs them 0
    (``redundancy.solver.qp_tasks``), so collisions are left to the dampers alone."""
    qp = ours_qp_controller(scene)
    tasks = [
        rd.ObstacleTask(t.obstacles, gain=t.gain, schedule=t.schedule)
        if isinstance(t, rd.ObstacleTask)
        else rd.SelfCollisionTask(t.margin, gain=t.gain, schedule=t.schedule)
        if isinstance(t, rd.SelfCollisionTask)
        else t
        for t in qp.tasks
    ]
    return rd.Controller(
        scene.robot, tasks, qp.damping, diagnostics=False, solver="qp", limits=qp.limits
    )


# ---------------------------------------------------------------- helpers
def capsule_frame(p0: np.ndarray, p1: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(R, centre, length) of a capsule whose local z axis runs from p0 to p1."""
    d = p1 - p0
    length = float(np.linalg.norm(d))
    centre = 0.5 * (p0 + p1)
    if length < 1e-12:
        return np.eye(3), centre, 0.0
    return z_to(d / length), centre, length


def quat_wxyz(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (largest-pivot branch)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = [(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    return q / np.linalg.norm(q)


def _check_z_axes(robot: rd.Robot) -> None:
    if not np.allclose(robot.axes, [0.0, 0.0, 1.0]):
        raise ValueError("the peer scene expects DH joints (every axis along z)")


def body_in_link(robot: rd.Robot, j: int) -> tuple[int, np.ndarray, np.ndarray]:
    """Body j's link and its end points in that link's *joint* frame (m).

    Our link k frame is ``frames(q)[k] = oMi[k] P[k]`` with ``oMi[k]`` the frame that turns
    with joint k (the pinocchio joint frame, the MuJoCo body frame); link 0 is the base,
    ``frames[0] = P[0]`` in the world.
    """
    row = robot.bodies[j]
    link = int(row[0])
    T = robot.P[link]
    p0 = T[:3, :3] @ row[2:5] + T[:3, 3]
    p1 = T[:3, :3] @ row[5:8] + T[:3, 3]
    return link, p0, p1


# ---------------------------------------------------------------- pink (pinocchio + coal)
def pinocchio_models(scene: Scene, obstacle_inflation: float):
    """(model, collision_model, obstacle geometry ids): the same chain as revolute-z joints
    placed by ``P``, a ``tip`` frame, the bodies as coal capsules/spheres, and the obstacles
    as spheres on the universe joint whose placements the caller moves each step."""
    import coal
    import pinocchio as pin

    r = scene.robot
    _check_z_axes(r)
    model = pin.Model()
    parent = 0
    for i in range(r.n):
        M = pin.SE3(r.P[i][:3, :3].copy(), r.P[i][:3, 3].copy())
        parent = model.addJoint(
            parent,
            pin.JointModelRZ(),
            M,
            f"j{i + 1}",
            np.array([100.0]),
            np.array([r.velocity[i]]),
            np.array([r.lower[i]]),
            np.array([r.upper[i]]),
        )
        model.appendBodyToJoint(
            parent, pin.Inertia(1.0, np.zeros(3), 0.01 * np.eye(3)), pin.SE3.Identity()
        )
    tip = pin.SE3(r.P[r.n][:3, :3].copy(), r.P[r.n][:3, 3].copy())
    model.addFrame(pin.Frame("tip", parent, tip, pin.FrameType.OP_FRAME))

    geom = pin.GeometryModel()
    for j in range(r.bodies.shape[0]):
        link, p0, p1 = body_in_link(r, j)
        radius = float(r.bodies[j, 8])
        R, c, length = capsule_frame(p0, p1)
        shape = (
            coal.Capsule(radius, length)
            if int(r.bodies[j, 1]) == 1 and length > 0
            else coal.Sphere(radius)
        )
        geom.addGeometryObject(pin.GeometryObject(f"b{j}", link, pin.SE3(R, c), shape))
    for a, b in r.self_pairs:
        geom.addCollisionPair(pin.CollisionPair(int(a), int(b)))
    obstacle_ids = []
    for k, c in enumerate(scene.centres(0.0)):
        obj = pin.GeometryObject(
            f"obstacle{k}",
            0,
            pin.SE3(np.eye(3), c.copy()),
            coal.Sphere(OBST_RADIUS + obstacle_inflation),
        )
        gid = geom.addGeometryObject(obj)
        obstacle_ids.append(gid)
        for j in range(r.bodies.shape[0]):
            geom.addCollisionPair(pin.CollisionPair(j, gid))
    return model, geom, obstacle_ids


# ---------------------------------------------------------------- mink (MuJoCo)
def _f(x) -> str:
    return " ".join(f"{float(v):.17g}" for v in np.ravel(x))


def arm_mjcf(r: rd.Robot, model: str, dt: float, place) -> list[str]:
    """The opening MJCF lines of a scene with the arm: its bodies as geoms (capsule, flat
    cylinder or sphere; ``place(r, j)`` gives body j's (link, p0, p1) in its link's MuJoCo
    frame) and its chain (:func:`chain_mjcf`), up to the world body's contents."""
    by_link: dict[int, list[str]] = {k: [] for k in range(r.n + 1)}
    for j in range(r.bodies.shape[0]):
        link, p0, p1 = place(r, j)
        rad = float(r.bodies[j, 8])
        kind = int(r.bodies[j, 1])
        if kind in (1, 2) and np.linalg.norm(p1 - p0) > 1e-12:
            typ = "capsule" if kind == 1 else "cylinder"
            g = f'<geom name="b{j}" type="{typ}" fromto="{_f([*p0, *p1])}" size="{rad!r}"'
        else:
            g = f'<geom name="b{j}" type="sphere" pos="{_f(p0)}" size="{rad!r}"'
        by_link[link].append(g + ' contype="0" conaffinity="0"/>')
    lines = [
        f'<mujoco model="{model}">',
        '  <compiler angle="radian"/>',
        f'  <option timestep="{dt!r}" gravity="0 0 0"/>',
        "  <worldbody>",
    ]
    lines += ["    " + g for g in by_link[0]]
    return lines + chain_mjcf(r, by_link)


def chain_mjcf(r: rd.Robot, by_link: dict) -> list[str]:
    """The MJCF lines of the arm's chain: nested bodies placed by ``r.P``, hinge joints about
    ``r.axes`` with the limits, each link's geom lines ``by_link[k]``, a ``tip`` site."""
    lines: list[str] = []
    indent = "    "
    for i in range(r.n):
        T = r.P[i]
        lines.append(
            f'{indent}<body name="link{i + 1}" pos="{_f(T[:3, 3])}" '
            f'quat="{_f(quat_wxyz(T[:3, :3]))}">'
        )
        indent += "  "
        lines.append(f'{indent}<inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>')
        lines.append(
            f'{indent}<joint name="j{i + 1}" type="hinge" axis="{_f(r.axes[i])}" '
            f'limited="true" range="{_f([r.lower[i], r.upper[i]])}"/>'
        )
        lines += [indent + g for g in by_link[i + 1]]
    T = r.P[r.n]
    lines.append(
        f'{indent}<site name="tip" pos="{_f(T[:3, 3])}" quat="{_f(quat_wxyz(T[:3, :3]))}"/>'
    )
    for _ in range(r.n):
        indent = indent[:-2]
        lines.append(f"{indent}</body>")
    return lines


def version(dist: str) -> str:
    """The installed version of ``dist``, or "-"."""
    import importlib.metadata as md

    try:
        return md.version(dist)
    except md.PackageNotFoundError:
        return "-"


def available(module: str) -> bool:
    """Whether ``module`` imports here (said on stdout when it does not)."""
    try:
        __import__(module)
    except Exception as exc:  # any import failure means "not usable"
        print(f"{module} is not usable here ({type(exc).__name__}: {exc}); skipping it")
        return False
    return True


def mjcf(scene: Scene) -> str:
    """An MJCF string of the same arm: nested bodies placed by ``P`` (quaternions from the
    rotation matrices), hinge joints about z with the limits, the bodies as capsule/sphere
    geoms, a ``tip`` site, and one mocap body per obstacle with a sphere geom."""
    r = scene.robot
    _check_z_axes(r)
    lines = arm_mjcf(r, "panda_peer_scene", DT, body_in_link)
    for k, c in enumerate(scene.centres(0.0)):
        lines.append(f'    <body name="obstacle{k}" mocap="true" pos="{_f(c)}">')
        lines.append(
            f'      <geom name="o{k}" type="sphere" size="{OBST_RADIUS!r}" '
            'contype="0" conaffinity="0"/>'
        )
        lines.append("    </body>")
    lines += ["  </worldbody>", "</mujoco>"]
    return "\n".join(lines)


# ---------------------------------------------------------------- quality, measured alike
def rotation_angle(R: np.ndarray) -> float:
    """Angle (rad) of a rotation matrix."""
    return float(np.arccos(np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0)))


def metrics(scene: Scene, qs: np.ndarray, qds: np.ndarray) -> dict:
    """Quality of a run, with our kinematics and distance function for every library.

    ``qs`` (N+1, n): the configurations, ``qs[k]`` reached at t = k dt; ``qds`` (N, n) the
    commanded rates. Errors and distances are taken at every ``qs[k]``, k >= 1, against the
    desired pose and the obstacles at t = k dt.
    """
    r = scene.robot
    ep, eo, dob, dse = [], [], [], []
    for k in range(1, qs.shape[0]):
        t = k * DT
        F = r.frames(qs[k])
        pd, Rd = scene.target(t)
        ep.append(float(np.linalg.norm(pd - F[-1, :3, 3])))
        eo.append(rotation_angle(Rd @ F[-1, :3, :3].T))
        W = r.bodies_world(qs[k])
        obs = scene.obstacle_rows(t)
        dob.append(
            min((prim_distance(W[j], o)[0] for o in obs for j in range(W.shape[0])), default=np.inf)
        )
        dse.append(min(prim_distance(W[a], W[b])[0] for a, b in r.self_pairs))
    limit_margin = np.minimum(qs - r.lower, r.upper - qs).min()
    speed = np.max(np.abs(qds) / r.velocity) if qds.size else 0.0
    return {
        "max_pos_err": float(np.max(ep)),
        "max_pos_err_late": float(np.max(ep[int(round(0.5 / DT)) - 1 :], initial=0.0)),
        "final_pos_err": float(ep[-1]),
        "max_ori_err": float(np.max(eo)),
        "min_obst_dist": float(np.min(dob)),
        "min_self_dist": float(np.min(dse)),
        "min_limit_margin": float(limit_margin),
        "max_speed_ratio": float(speed),
        "series": {"ep": ep, "eo": eo, "dobs": dob, "dself": dse},
    }
