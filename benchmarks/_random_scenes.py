"""Seeded random tracking scenes for ``benchmarks/random_scenes.py`` (pure: no solver runs).

:func:`make_scenes` ``(arm, count, seed)`` draws ``count`` scenes for one arm; scene ``i``
depends only on ``(seed, arm, i)``, so a longer list starts with the same scenes. Each:

* a start configuration ``q0`` drawn uniformly in the *inner box* (the joint range, cut to
  [-pi, pi], less ``MARGIN`` of it at each end) with every self pair at least
  ``START_SELF_CLEAR`` apart;
* a target configuration ``q1`` near it (``q0`` + U(-STEP, STEP), in the inner box), whose
  end-effector rotation differs from the start's by at most ``MAX_ROTATION`` rad; its pose
  is the target, so the target is reachable. A quarter of the scenes ("fold") draw ``q1``
  further away until a self pair is within ``FOLD_BAND`` (the wrist or forearm folds onto
  the arm; some of these targets are closer than the self floor, so not "free");
* the path ``rd.Path.linear`` from the start pose to the target over ``T_PATH`` s, then
  held until ``T_END``;
* 0-4 spheres, each aimed at a point of the arm's *unavoided sweep*: the generator tracks
  the path with its own plain damped-least-squares loop (no obstacles, no self avoidance,
  independent of the library's controller and its defaults), picks a body on link 2 or
  beyond, a time and a point on that body, and places the sphere so that its centre is at
  that point at that time: "standing" (there all along), "moving" (0.05-0.3 m/s) or "fast"
  (0.8-2 m/s, faster than the arm's links can flee). A sphere that would start within
  ``START_OBST_CLEAR`` of the start configuration is drawn again (at most 200 times, else
  left out).

``shoulder_clear`` is the spheres' smallest distance over the run to the bodies of links 0
and 1 at ``q0`` (which can hardly get out of the way: a negative one may be a hit no
controller avoids). ``free`` records whether the final pose can be held cleanly: the
target configuration has no self pair within ``FLOOR_SELF`` and no sphere comes within
``FLOOR_OBS`` of it from ``T_PATH`` to ``T_END`` (standing ones there, moving ones moving
into it). Distances are this library's distance kernel (tests/test_random_scenes.py checks
them against coal and against its plain-numpy reference).

Lengths m, angles rad, times s.
"""

from __future__ import annotations

import functools
import zlib
from dataclasses import dataclass, field

import numpy as np

import redundancy as rd

DT = 0.01  # control period (s)
T_PATH = 2.0  # path duration (s)
T_END = 3.0  # run end (s): the target is held for T_END - T_PATH
STEPS = int(round(T_END / DT))

MARGIN = 0.15  # fraction of each joint's (cut) range kept clear at both ends
STEP = 1.0  # rad: q1 - q0 drawn in U(-STEP, STEP) per joint
FOLD_STEP = 1.8  # rad: the same for fold scenes
MAX_ROTATION = 1.5  # rad: largest rotation between start and target
MIN_MOVE = 0.05  # m: smallest end-effector displacement
START_SELF_CLEAR = 0.01  # m: smallest self distance of q0 (and of q1 in plain scenes); the
#                           Panda's capsules of links 5 and 7 are never more than 0.017 apart
FOLD_SHARE = 0.25  # fraction of scenes whose target folds the arm
FOLD_BAND = (0.002, 0.025)  # m: smallest self distance of a fold target, the upper end at
#                             most half the home pose's (the Panda's: 0.008)
MAX_OBSTACLES = 4
KINDS = ("standing", "moving", "fast")
KIND_P = (0.3, 0.4, 0.3)
SPEED = {"standing": (0.0, 0.0), "moving": (0.05, 0.3), "fast": (0.8, 2.0)}  # m/s
RADIUS = (0.03, 0.08)  # m
HIT_TIME = (0.2, 2.8)  # s: when the sphere's centre is at the aimed body point (moving)
HIT_TIME_STANDING = (0.2, 1.8)  # s: the same for standing spheres (during the path)
SOI_MARGIN = 0.05  # m: our obstacles' SOI margin (and mink's detection distance)
START_OBST_CLEAR = SOI_MARGIN + 0.02  # m: a sphere starts at least this far from q0
FLOOR_OBS = 0.010  # m: obstacle floor (our QP default ObstacleLimit safety)
FLOOR_SELF = 0.005  # m: self floor (our QP default SelfCollisionLimit safety)

ARMS = ("panda", "rediestro", "xarm7")


@functools.cache
def robot(arm: str) -> rd.Robot:
    """The arm by name: ``rd.robots.panda()``, ``rd.robots.rediestro()`` or an arm of
    example-robot-data (``rd.robots.arm(name)``)."""
    if arm == "panda":
        return rd.robots.panda()
    if arm == "rediestro":
        return rd.robots.rediestro()
    return rd.robots.arm(arm)


@functools.cache
def _distance():
    from redundancy.compiled import warmup

    warmup.distance_ready()
    fn = warmup.kernel("distance", "prim_distance")[0]
    out = np.empty(10)
    return lambda a, b: float(fn(a, b, out))


def sphere_row(c, r: float) -> np.ndarray:
    """Packed sphere row (kind 0) at centre c (m), radius r (m)."""
    return np.array([0.0, *c, *c, r])


def self_clearance(r: rd.Robot, q: np.ndarray) -> float:
    """Smallest distance (m) over the robot's self pairs at q."""
    W = r.bodies_world(q)
    dist = _distance()
    return min((dist(W[a], W[b]) for a, b in r.self_pairs), default=np.inf)


def obstacle_clearance(W: np.ndarray, row: np.ndarray) -> float:
    """Smallest distance (m) from the packed bodies W to one obstacle row."""
    dist = _distance()
    return min(dist(w, row) for w in W)


def rotation_angle(R: np.ndarray) -> float:
    """Angle (rad) of a rotation matrix."""
    return float(np.arccos(np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0)))


def inner_box(r: rd.Robot) -> tuple[np.ndarray, np.ndarray]:
    """Joint box (rad) well inside the limits: the range cut to [-pi, pi], less MARGIN of it
    at each end."""
    lo, hi = np.maximum(r.lower, -np.pi), np.minimum(r.upper, np.pi)
    span = hi - lo
    return lo + MARGIN * span, hi - MARGIN * span


@dataclass
class Sphere:
    """A sphere on a line: centre ``start`` at t = 0 (m), ``velocity`` (m/s), ``radius``."""

    kind: str
    start: np.ndarray
    velocity: np.ndarray
    radius: float
    body: int  # the aimed body (index into robot.bodies)
    t_hit: float  # s: its centre at the aimed point at this time (unavoided sweep)

    def centre(self, t: float) -> np.ndarray:
        return self.start + t * self.velocity

    def row(self, t: float) -> np.ndarray:
        return sphere_row(self.centre(t), self.radius)

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "start": self.start.tolist(),
            "velocity": self.velocity.tolist(),
            "radius": self.radius,
            "body": self.body,
            "t_hit": self.t_hit,
        }


@dataclass
class Scene:
    arm: str
    index: int
    seed: int
    q0: np.ndarray
    q1: np.ndarray  # the target configuration (its pose is the target)
    p0: np.ndarray
    R0: np.ndarray
    p1: np.ndarray
    R1: np.ndarray
    rotation: float  # rad, between R0 and R1
    fold: bool
    spheres: list[Sphere] = field(default_factory=list)
    free: bool = True
    free_obstacles: bool = True
    free_self: bool = True
    target_self_clear: float = np.inf  # m, self clearance of q1
    target_obst_clear: float = np.inf  # m, sphere clearance of q1 over [T_PATH, T_END]
    nominal_obst_clear: float = np.inf  # m, sphere clearance of the unavoided sweep
    shoulder_clear: float = np.inf  # m, sphere clearance of links 0-1 at q0 over the run

    @property
    def robot(self) -> rd.Robot:
        return robot(self.arm)

    @property
    def n_obstacles(self) -> int:
        return len(self.spheres)

    def path(self) -> rd.Path:
        return rd.Path.linear(self.p0, self.R0, self.p1, self.R1, T_PATH)

    def target(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired position (m) and rotation at t (s)."""
        p, R, _, _ = self.path()(t)
        return np.asarray(p), np.asarray(R)

    def centres(self, t: float) -> np.ndarray:
        return np.array([s.centre(t) for s in self.spheres]).reshape(-1, 3)

    def radii(self) -> np.ndarray:
        return np.array([s.radius for s in self.spheres])

    def to_dict(self) -> dict:
        return {
            "arm": self.arm,
            "index": self.index,
            "seed": self.seed,
            "q0": self.q0.tolist(),
            "q1": self.q1.tolist(),
            "p0": self.p0.tolist(),
            "R0": self.R0.tolist(),
            "p1": self.p1.tolist(),
            "R1": self.R1.tolist(),
            "rotation": self.rotation,
            "fold": self.fold,
            "free": self.free,
            "free_obstacles": self.free_obstacles,
            "free_self": self.free_self,
            "target_self_clear": self.target_self_clear,
            "target_obst_clear": self.target_obst_clear,
            "nominal_obst_clear": self.nominal_obst_clear,
            "shoulder_clear": self.shoulder_clear,
            "spheres": [s.to_dict() for s in self.spheres],
        }


def nominal_sweep(r: rd.Robot, q0: np.ndarray, path: rd.Path) -> np.ndarray:
    """(STEPS + 1, n) configurations of a plain damped-least-squares tracker of ``path``
    (gain 10 1/s, damping 0.05, speeds clipped to the limits, q kept in the limits): the
    arm's sweep with no avoidance at all."""
    q = q0.copy()
    out = [q.copy()]
    lam2 = 0.05**2
    for k in range(STEPS):
        t = k * DT
        pd, Rd, vd, wd = path(t)
        T = r.fk(q)
        J = r.jacobian(q)
        R = T[:3, :3]
        eo = 0.5 * sum(np.cross(R[:, i], Rd[:, i]) for i in range(3))
        xd = np.concatenate([vd + 10.0 * (pd - T[:3, 3]), wd + 10.0 * eo])
        qd = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(6), xd)
        scale = np.max(np.abs(qd) / r.velocity)
        if scale > 1.0:
            qd = qd / scale
        q = np.clip(q + DT * qd, r.lower, r.upper)
        out.append(q.copy())
    return np.array(out)


def _draw_start(r: rd.Robot, rng: np.random.Generator) -> np.ndarray:
    lo, hi = inner_box(r)
    for _ in range(1000):
        q = rng.uniform(lo, hi)
        if self_clearance(r, q) >= START_SELF_CLEAR:
            return q
    raise RuntimeError(f"{r.name}: no contact-free start configuration in 1000 draws")


def _draw_target(r: rd.Robot, q0: np.ndarray, fold: bool, rng: np.random.Generator):
    """(q1, fold achieved): a target configuration near q0 (see the module docstring)."""
    lo, hi = inner_box(r)
    T0 = r.fk(q0)
    step = FOLD_STEP if fold else STEP
    fold_hi = min(FOLD_BAND[1], 0.5 * self_clearance(r, r.home))
    plain = None
    for _ in range(3000):
        q1 = np.clip(q0 + rng.uniform(-step, step, r.n), lo, hi)
        T1 = r.fk(q1)
        if rotation_angle(T1[:3, :3] @ T0[:3, :3].T) > MAX_ROTATION:
            continue
        if np.linalg.norm(T1[:3, 3] - T0[:3, 3]) < MIN_MOVE:
            continue
        d = self_clearance(r, q1)
        if fold and FOLD_BAND[0] <= d <= fold_hi:
            return q1, True
        if d >= START_SELF_CLEAR:
            if not fold:
                return q1, False
            plain = q1 if plain is None else plain
    if plain is None:
        raise RuntimeError(f"{r.name}: no target configuration in 3000 draws")
    return plain, False  # a fold scene whose band was not met: a plain target


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _draw_sphere(r: rd.Robot, sweep_w: list, rng: np.random.Generator) -> Sphere | None:
    """A sphere aimed through a body point of the unavoided sweep (``sweep_w[k]``: the
    packed bodies at step k), or None if 200 draws all start too close to q0."""
    kind = str(rng.choice(KINDS, p=KIND_P))
    speed = float(rng.uniform(*SPEED[kind]))
    radius = float(rng.uniform(*RADIUS))
    movable = [j for j in range(r.bodies.shape[0]) if int(r.bodies[j, 0]) >= 2]
    for _ in range(200):
        j = int(rng.choice(movable))
        t_hit = float(rng.uniform(*(HIT_TIME_STANDING if kind == "standing" else HIT_TIME)))
        k = int(round(t_hit / DT))
        w = sweep_w[k][j]
        point = w[1:4] + rng.uniform() * (w[4:7] - w[1:4])
        v = speed * _unit(rng)
        start = point - t_hit * v
        s = Sphere(kind, start, v, radius, j, k * DT)
        if obstacle_clearance(sweep_w[0], s.row(0.0)) >= START_OBST_CLEAR:
            return s
    return None


def make_scene(arm: str, index: int, seed: int) -> Scene:
    """Scene ``index`` of ``arm`` for ``seed`` (deterministic)."""
    r = robot(arm)
    rng = np.random.default_rng([seed, zlib.crc32(arm.encode()), index])
    q0 = _draw_start(r, rng)
    fold = bool(rng.uniform() < FOLD_SHARE)
    q1, fold = _draw_target(r, q0, fold, rng)
    T0, T1 = r.fk(q0), r.fk(q1)
    sc = Scene(
        arm,
        index,
        seed,
        q0,
        q1,
        T0[:3, 3].copy(),
        T0[:3, :3].copy(),
        T1[:3, 3].copy(),
        T1[:3, :3].copy(),
        rotation_angle(T1[:3, :3] @ T0[:3, :3].T),
        fold,
    )
    n_obs = int(rng.integers(0, MAX_OBSTACLES + 1))
    if n_obs:
        sweep = nominal_sweep(r, q0, sc.path())
        sweep_w = [r.bodies_world(q) for q in sweep]
        for _ in range(n_obs):
            s = _draw_sphere(r, sweep_w, rng)
            if s is not None:
                sc.spheres.append(s)
        sc.nominal_obst_clear = min(
            (
                obstacle_clearance(sweep_w[k], s.row(k * DT))
                for k in range(0, STEPS + 1, 5)
                for s in sc.spheres
            ),
            default=np.inf,
        )
        # links 0 and 1 hardly get out of the way (link 1 only turns about the base axis):
        # a sphere whose line crosses them at q0 may hit whatever any controller does
        W0 = sweep_w[0][r.bodies[:, 0] <= 1]
        if W0.shape[0]:
            sc.shoulder_clear = min(
                (
                    obstacle_clearance(W0, s.row(k * DT))
                    for k in range(STEPS + 1)
                    for s in sc.spheres
                ),
                default=np.inf,
            )
    # is the final pose free?
    sc.target_self_clear = self_clearance(r, q1)
    W1 = r.bodies_world(q1)
    t0 = int(round(T_PATH / DT))
    sc.target_obst_clear = min(
        (obstacle_clearance(W1, s.row(k * DT)) for s in sc.spheres for k in range(t0, STEPS + 1)),
        default=np.inf,
    )
    sc.free_self = sc.target_self_clear > FLOOR_SELF
    sc.free_obstacles = sc.target_obst_clear > FLOOR_OBS
    sc.free = sc.free_self and sc.free_obstacles
    return sc


def make_scenes(arm: str, count: int, seed: int) -> list[Scene]:
    """``count`` scenes of ``arm`` (one of :data:`ARMS`) for ``seed``, all drawn before any
    controller runs."""
    return [make_scene(arm, i, seed) for i in range(count)]
