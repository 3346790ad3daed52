"""Seeded random tracking scenes: this library (QP and WDLS, its defaults), mink and pink on
three 7-DOF arms, measured alike with pinocchio and coal.

    python benchmarks/random_scenes.py [--arms panda rediestro xarm7] [--scenes 100]
                                       [--seed 0] [--runners ours-qp ours-wdls mink]
                                       [--steps 300] [--ours-orientation-weight W]
                                       [--out-name random_scenes]

The scenes (benchmarks/_random_scenes.py, ``make_scenes(arm, count, seed)``), all drawn
before any run: a random start well inside the joint limits and free of self contact, a
``rd.Path.linear`` over 2 s (then held 1 s) to the pose of another random configuration
(rotation up to 1.5 rad), a quarter of them folding the arm onto itself, and 0-4 spheres
(standing, moving at 0.05-0.3 m/s, or fast at 0.8-2 m/s) aimed through a body point of
the arm's unavoided sweep; ``free`` says whether the target configuration is clear of the
floors (10 mm obstacle, 5 mm self) over the hold. dt = 0.01 s.

Runners (``RUNNERS``): "ours-qp" and "ours-wdls" are ``rd.Controller`` with the library's
defaults (:func:`ours_controller`: no weight given, so a change of the defaults is picked
up), ``--ours-orientation-weight`` gives the OrientationTask a weight; "mink" uses its
examples' frame-task costs (position 1, orientation 1, posture 1e-2, ``damping=1e-3``) with
its ConfigurationLimit, VelocityLimit and CollisionAvoidanceLimit at the same floors and
our dampers' influence distances; "pink" (not run by default: its barrier over every pair
is slow, 229 s for 300 scenes against mink's 33 s) the same with its SelfCollisionBarrier.
A step whose solver raises holds still and is counted ("failed").

Measured the same way for all, independently of this library: pinocchio forward kinematics
of a model built from the robot's chain and coal distances between its bodies and the
spheres, at every step: final and peak position (m) and orientation (rad) error, smallest
obstacle and self clearance (m), steps in penetration, max |q_dot_i| / v_max_i, max joint
limit violation (rad); "reached" = final error <= 1 mm and <= 0.01 rad. Writes
benchmarks/out/<out-name>.json (every scene and result) and .md (the tables, also
printed). Numbers: docs/peers.md, "Random scenes".
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _peer_scene as PS  # noqa: E402
import _random_scenes as G  # noqa: E402

import redundancy as rd  # noqa: E402

OUT = Path(__file__).resolve().parent / "out"
REACH_POS = 1e-3  # m
REACH_ORI = 0.01  # rad
# mink / pink: floors as our QP defaults, active from our dampers' default influence
INFLUENCE_OBS = rd.ObstacleLimit().influence  # 0.10 m
INFLUENCE_SELF = rd.SelfCollisionLimit().influence  # 0.05 m
PEER_POS_COST, PEER_ORI_COST, PEER_POSTURE_COST, PEER_DAMPING = 1.0, 1.0, 1e-2, 1e-3
PINK_BARRIER_GAIN = 20.0  # as benchmarks/peers.py (its default turns infeasible)


# ---------------------------------------------------------------- models of the arm
def _placement(T: np.ndarray):
    import pinocchio as pin

    return pin.SE3(T[:3, :3].copy(), T[:3, 3].copy())


def body_in_link(r: rd.Robot, j: int) -> tuple[int, np.ndarray, np.ndarray]:
    """Body j's link and its end points in that link's joint frame (m): our link frame k is
    the joint frame (it turns with joint k) times ``P[k]``; link 0 is the base."""
    row = r.bodies[j]
    link = int(row[0])
    T = r.P[link]
    return link, T[:3, :3] @ row[2:5] + T[:3, 3], T[:3, :3] @ row[5:8] + T[:3, 3]


def _z_to(d: np.ndarray) -> np.ndarray:
    """A rotation whose z axis is the unit vector d."""
    a = np.array([1.0, 0.0, 0.0]) if abs(d[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(a, d)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(d, x), d])


def _segment(p0: np.ndarray, p1: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(R, centre, length) of a segment p0 -> p1 along a local z axis."""
    d = p1 - p0
    length = float(np.linalg.norm(d))
    if length < 1e-12:
        return np.eye(3), 0.5 * (p0 + p1), 0.0
    return _z_to(d / length), 0.5 * (p0 + p1), length


def _check_revolute(r: rd.Robot) -> None:
    if any(t != "revolute" for t in r.joint_types):
        raise ValueError(f"{r.name}: only revolute chains are modelled here")


def pinocchio_models(scene: G.Scene, inflation: float = 0.0):
    """(model, geometry model, obstacle geometry ids) of the scene: the chain as revolute
    joints about ``robot.axes`` placed by ``robot.P`` (any axis, not only DH's z), a
    ``tip`` frame, the bodies as coal spheres/capsules/cylinders, the self pairs, then
    every (body, sphere) pair; the spheres (radius + ``inflation``) hang on the universe
    and the caller places them."""
    import coal
    import pinocchio as pin

    r = scene.robot
    _check_revolute(r)
    model = pin.Model()
    parent = 0
    for i in range(r.n):
        joint = pin.JointModelRevoluteUnaligned(*[float(v) for v in r.axes[i]])
        parent = model.addJoint(
            parent,
            joint,
            _placement(r.P[i]),
            f"j{i + 1}",
            np.array([100.0]),
            np.array([r.velocity[i]]),
            np.array([r.lower[i]]),
            np.array([r.upper[i]]),
        )
        model.appendBodyToJoint(
            parent, pin.Inertia(1.0, np.zeros(3), 0.01 * np.eye(3)), pin.SE3.Identity()
        )
    model.addFrame(pin.Frame("tip", parent, _placement(r.P[r.n]), pin.FrameType.OP_FRAME))
    geom = pin.GeometryModel()
    for j in range(r.bodies.shape[0]):
        link, p0, p1 = body_in_link(r, j)
        rad = float(r.bodies[j, 8])
        R, c, length = _segment(p0, p1)
        kind = int(r.bodies[j, 1])
        if kind == 1 and length > 0:
            shape = coal.Capsule(rad, length)
        elif kind == 2:
            if length == 0:
                raise ValueError(f"{r.name}: body {j} is a flat disc, not modelled here")
            shape = coal.Cylinder(rad, length)
        else:
            shape = coal.Sphere(rad)
        geom.addGeometryObject(pin.GeometryObject(f"b{j}", link, pin.SE3(R, c), shape))
    for a, b in r.self_pairs:
        geom.addCollisionPair(pin.CollisionPair(int(a), int(b)))
    ids = []
    for k, s in enumerate(scene.spheres):
        gid = geom.addGeometryObject(
            pin.GeometryObject(
                f"obstacle{k}",
                0,
                pin.SE3(np.eye(3), s.start.copy()),
                coal.Sphere(s.radius + inflation),
            )
        )
        ids.append(gid)
        for j in range(r.bodies.shape[0]):
            geom.addCollisionPair(pin.CollisionPair(j, gid))
    return model, geom, ids


def _f(x) -> str:
    return " ".join(f"{float(v):.17g}" for v in np.ravel(x))


def mjcf(scene: G.Scene) -> str:
    """An MJCF string of the scene's arm (as benchmarks/_peer_scene.mjcf, for any joint axis
    and for flat cylinders): nested bodies placed by ``P``, hinge joints about ``axes``
    with the limits, the bodies as geoms, a ``tip`` site, one mocap body per sphere."""
    r = scene.robot
    _check_revolute(r)
    lines = PS.arm_mjcf(r, "random_scene", G.DT, body_in_link)
    for k, s in enumerate(scene.spheres):
        lines += [
            f'    <body name="obstacle{k}" mocap="true" pos="{_f(s.start)}">',
            f'      <geom name="o{k}" type="sphere" size="{s.radius!r}" '
            'contype="0" conaffinity="0"/>',
            "    </body>",
        ]
    lines += ["  </worldbody>", "</mujoco>"]
    return "\n".join(lines)


# ---------------------------------------------------------------- measurement
class Oracle:
    """Pinocchio forward kinematics and coal distances of one scene."""

    def __init__(self, scene: G.Scene, steps: int):
        import pinocchio as pin

        self.pin = pin
        self.scene = scene
        self.model, self.geom, self.ids = pinocchio_models(scene)
        self.data = self.model.createData()
        self.gdata = pin.GeometryData(self.geom)
        self.fid = self.model.getFrameId("tip")
        self.n_self = len(scene.robot.self_pairs)
        self.targets = [scene.target(k * G.DT) for k in range(steps + 1)]

    def at(self, q: np.ndarray, t: float):
        """(tip pose 4x4, self distances, obstacle distances) at q, spheres at time t."""
        pin = self.pin
        for gid, s in zip(self.ids, self.scene.spheres, strict=True):
            self.geom.geometryObjects[gid].placement = pin.SE3(np.eye(3), s.centre(t))
        pin.framesForwardKinematics(self.model, self.data, q)
        pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata)
        pin.computeDistances(self.geom, self.gdata)
        d = np.array([res.min_distance for res in self.gdata.distanceResults])
        return self.data.oMf[self.fid].homogeneous, d[: self.n_self], d[self.n_self :]

    def measure(self, qs: np.ndarray, qds: np.ndarray) -> dict:
        """Metrics of a run: ``qs[k]`` (k = 0..N) reached at t = k dt, ``qds`` the commanded
        rates; errors and distances at every k >= 1 against the pose desired at k dt."""
        r = self.scene.robot
        ep, eo, dob, dse = [], [], [], []
        pen = 0
        for k in range(1, qs.shape[0]):
            T, ds, do = self.at(qs[k], k * G.DT)
            pd, Rd = self.targets[k]
            ep.append(float(np.linalg.norm(pd - T[:3, 3])))
            eo.append(float(np.linalg.norm(self.pin.log3(Rd @ T[:3, :3].T))))
            mo = float(do.min()) if do.size else np.inf
            ms = float(ds.min()) if ds.size else np.inf
            dob.append(mo)
            dse.append(ms)
            pen += int(mo < 0.0 or ms < 0.0)
        viol = float(max(0.0, np.max(np.maximum(r.lower - qs, qs - r.upper))))
        out = {
            "final_pos_err": ep[-1],
            "final_ori_err": eo[-1],
            "peak_pos_err": max(ep),
            "peak_ori_err": max(eo),
            "min_obst_clear": min(dob),
            "min_self_clear": min(dse),
            "penetration_steps": pen,
            "max_speed_ratio": float(np.max(np.abs(qds) / r.velocity)) if qds.size else 0.0,
            "max_limit_violation": viol,
        }
        out["reached"] = bool(ep[-1] <= REACH_POS and eo[-1] <= REACH_ORI)
        out["reached_clean"] = out["reached"] and pen == 0
        return out


# ---------------------------------------------------------------- runners
def our_obstacles(scene: G.Scene) -> list:
    """The scene's spheres as ours: moving ones on ``rd.Linear``, standing ones static."""
    out = []
    for s in scene.spheres:
        shape = rd.geometry.Sphere(s.start, s.radius)
        if s.kind == "standing":
            out.append(rd.MovingObstacle(shape, soi_margin=G.SOI_MARGIN))
        else:
            out.append(
                rd.MovingObstacle(shape, soi_margin=G.SOI_MARGIN, motion=rd.Linear(s.velocity))
            )
    return out


def ours_controller(
    scene: G.Scene, solver: str, orientation_weight: float | None = None, posture: bool = False
) -> rd.Controller:
    """Our controller on ``scene`` with the library's defaults: no weight, gain, damping or
    limit given (only ``orientation_weight`` when asked for; with ``posture``, a
    PostureTask toward the start configuration on a second priority level)."""
    path = scene.path()
    ori = (
        rd.OrientationTask(path)
        if orientation_weight is None
        else rd.OrientationTask(path, weight=orientation_weight)
    )
    tasks = [
        rd.PositionTask(path),
        ori,
        rd.ObstacleTask(our_obstacles(scene)),
        rd.SelfCollisionTask(),
    ]
    if posture:
        tasks.append(rd.PostureTask(reference=np.asarray(scene.q0, float), priority=1))
    return rd.Controller(scene.robot, tasks, solver=solver)


class Ours:
    def __init__(self, scene: G.Scene, solver: str, orientation_weight: float | None,
                 posture: bool = False):  # fmt: skip
        self.ctrl = ours_controller(scene, solver, orientation_weight, posture)

    def step(self, q: np.ndarray, k: int) -> np.ndarray:
        t = k * G.DT
        self.ctrl.update_obstacles(t)
        return self.ctrl.step(q, t).copy()


class Mink:
    def __init__(self, scene: G.Scene, steps: int):
        import mink
        import mujoco

        self.mink, self.scene = mink, scene
        r = scene.robot
        model = mujoco.MjModel.from_xml_string(mjcf(scene))
        self.conf = mink.Configuration(model, scene.q0.copy())
        self.frame = mink.FrameTask(
            "tip",
            "site",
            position_cost=PEER_POS_COST,
            orientation_cost=PEER_ORI_COST,
            lm_damping=1.0,
        )
        posture = mink.PostureTask(model, cost=PEER_POSTURE_COST)
        posture.set_target(scene.q0.copy())
        self.tasks = [self.frame, posture]

        class PairLimit(mink.CollisionAvoidanceLimit):
            """Exactly the pairs given (mink's own filter drops pairs with a body welded to
            the world and parent-child pairs)."""

            def _construct_geom_id_pairs(self, geom_pairs):
                return [(min(a, b), max(a, b)) for a, b in geom_pairs]

        gid = {model.geom(i).name: i for i in range(model.ngeom)}
        m = r.bodies.shape[0]
        self_pairs = [(gid[f"b{a}"], gid[f"b{b}"]) for a, b in r.self_pairs]
        obst_pairs = [
            (gid[f"b{j}"], gid[f"o{k}"]) for k in range(scene.n_obstacles) for j in range(m)
        ]
        vel = {f"j{i + 1}": float(r.velocity[i]) for i in range(r.n)}
        self.limits = [mink.ConfigurationLimit(model), mink.VelocityLimit(model, vel)]
        if self_pairs:
            self.limits.append(
                PairLimit(
                    model,
                    self_pairs,
                    minimum_distance_from_collisions=G.FLOOR_SELF,
                    collision_detection_distance=INFLUENCE_SELF,
                )
            )
        if obst_pairs:
            self.limits.append(
                PairLimit(
                    model,
                    obst_pairs,
                    minimum_distance_from_collisions=G.FLOOR_OBS,
                    collision_detection_distance=INFLUENCE_OBS,
                )
            )
        self.targets = []  # one period ahead: mink tracks dead-beat
        for k in range(steps):
            p, R = scene.target((k + 1) * G.DT)
            self.targets.append(
                mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(R.copy()), p.copy())
            )

    def step(self, q: np.ndarray, k: int) -> np.ndarray:
        if self.scene.n_obstacles:
            self.conf.data.mocap_pos[:] = self.scene.centres(k * G.DT)
        self.conf.update(q)
        self.frame.set_target(self.targets[k])
        return self.mink.solve_ik(
            self.conf, self.tasks, G.DT, "daqp", damping=PEER_DAMPING, limits=self.limits
        )


class Pink:
    def __init__(self, scene: G.Scene, steps: int):
        import pink
        import pinocchio as pin
        from pink.barriers import SelfCollisionBarrier
        from pink.limits import ConfigurationLimit, VelocityLimit

        self.pin, self.pink, self.scene = pin, pink, scene
        # one d_min for all pairs: the spheres are inflated by FLOOR_OBS - FLOOR_SELF
        model, geom, self.ids = pinocchio_models(scene, G.FLOOR_OBS - G.FLOOR_SELF)
        self.geom = geom
        self.conf = pink.Configuration(
            model, model.createData(), scene.q0.copy(), collision_model=geom
        )
        self.frame = pink.FrameTask(
            "tip", position_cost=PEER_POS_COST, orientation_cost=PEER_ORI_COST, lm_damping=1.0
        )
        posture = pink.PostureTask(cost=PEER_POSTURE_COST)
        posture.set_target(scene.q0.copy())
        self.tasks = [self.frame, posture]
        self.limits = [ConfigurationLimit(model), VelocityLimit(model)]
        self.barriers = [
            SelfCollisionBarrier(
                len(geom.collisionPairs),
                gain=PINK_BARRIER_GAIN,
                safe_displacement_gain=0.0,
                d_min=G.FLOOR_SELF,
            )
        ]
        self.targets = []
        for k in range(steps):
            p, R = scene.target((k + 1) * G.DT)
            self.targets.append(pin.SE3(R.copy(), p.copy()))

    def step(self, q: np.ndarray, k: int) -> np.ndarray:
        for gid, s in zip(self.ids, self.scene.spheres, strict=True):
            self.geom.geometryObjects[gid].placement = self.pin.SE3(np.eye(3), s.centre(k * G.DT))
        self.conf.update(q)
        self.frame.set_target(self.targets[k])
        return self.pink.solve_ik(
            self.conf,
            self.tasks,
            G.DT,
            solver="daqp",
            damping=PEER_DAMPING,
            limits=self.limits,
            barriers=self.barriers,
            safety_break=False,
        )


RUNNERS = {  # name: (modules needed, factory (scene, steps, args) -> runner with step(q, k))
    "ours-qp": ((), lambda sc, steps, a: Ours(sc, "qp", a.ours_orientation_weight)),
    "ours-wdls": ((), lambda sc, steps, a: Ours(sc, "wdls", a.ours_orientation_weight)),
    "ours-qp-posture": ((), lambda sc, steps, a: Ours(sc, "qp", a.ours_orientation_weight, True)),
    "mink": (("mink", "mujoco", "daqp"), lambda sc, steps, a: Mink(sc, steps)),
    "pink": (("pink", "qpsolvers", "daqp"), lambda sc, steps, a: Pink(sc, steps)),
}


def run(runner, scene: G.Scene, steps: int):
    """(configurations (steps+1, n), rates (steps, n), failed steps, step times us)."""
    n = scene.robot.n
    qs, qds, times = np.empty((steps + 1, n)), np.zeros((steps, n)), np.empty(steps)
    q = scene.q0.copy()
    qs[0] = q
    failed = 0
    clock = time.perf_counter_ns
    for k in range(steps):
        t0 = clock()
        try:
            qds[k] = runner.step(q, k)
        except Exception:  # a solver's "no solution" (or our error): hold still, count it
            qds[k] = 0.0
            failed += 1
        times[k] = (clock() - t0) * 1e-3
        q = q + G.DT * qds[k]
        qs[k + 1] = q
    return qs, qds, failed, times


# ---------------------------------------------------------------- report
# (key, label, "worse" direction: +1 larger is worse, -1 smaller is worse, format)
METRICS = (
    ("final_pos_err", "final pos err (m)", 1, "{:.1e}"),
    ("final_ori_err", "final ori err (rad)", 1, "{:.1e}"),
    ("peak_pos_err", "peak pos err (m)", 1, "{:.3f}"),
    ("peak_ori_err", "peak ori err (rad)", 1, "{:.3f}"),
    ("min_obst_clear", "min obstacle clearance (m)", -1, "{:.4f}"),
    ("min_self_clear", "min self clearance (m)", -1, "{:.4f}"),
    ("penetration_steps", "penetration steps", 1, "{:.0f}"),
    ("max_speed_ratio", "max abs(qd)/v_max", 1, "{:.2f}"),
    ("max_limit_violation", "max joint-limit violation (rad)", 1, "{:.1e}"),
    ("failed", "failed steps", 1, "{:.0f}"),
)


def _stats(values: list[float], worse: int) -> tuple[float, float, float]:
    v = np.array([x for x in values if np.isfinite(x)])
    if not v.size:
        return np.inf, np.inf, np.inf
    if worse > 0:
        return float(np.median(v)), float(np.percentile(v, 90)), float(v.max())
    return float(np.median(v)), float(np.percentile(v, 10)), float(v.min())


def _fmt(fmt: str, x: float) -> str:
    return "-" if not np.isfinite(x) else fmt.format(x)


def report(results: dict, scenes: dict, runners: list[str], note: str) -> str:
    """Markdown: per arm a table metric x runner (median / p90 / worst; p90 is the 90th
    percentile on the bad side: the 10th for clearances), then the counts."""
    lines = [note, ""]
    for arm, per in results.items():
        n = len(scenes[arm])
        lines.append(
            f"### {arm}: {n} scenes, {sum(s.free for s in scenes[arm])} free, "
            f"{sum(s.n_obstacles > 0 for s in scenes[arm])} with spheres "
            f"({sum(s.n_obstacles for s in scenes[arm])} spheres), "
            f"{sum(s.fold for s in scenes[arm])} folds, "
            f"{sum(s.shoulder_clear < 0 for s in scenes[arm])} with a sphere through links 0-1 "
            "at the start configuration"
        )
        lines.append("")
        head = "| metric | " + " | ".join(f"{r} median | p90 | worst" for r in runners) + " |"
        lines += [head, "|---" * (1 + 3 * len(runners)) + "|"]
        for key, label, worse, fmt in METRICS:
            cells = []
            for r in runners:
                vals = [res[key] for res in per[r]]
                if key == "min_obst_clear":  # scenes with spheres only
                    vals = [v for v, s in zip(vals, scenes[arm], strict=True) if s.n_obstacles]
                cells += [_fmt(fmt, x) for x in _stats(vals, worse)]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        lines.append("")
    lines += [
        "| arm | runner | scenes | reached | reached, never in contact | free | "
        "reached where free | reached clean where free | step us (median) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for arm, per in results.items():
        free = [s.free for s in scenes[arm]]
        for r in runners:
            rs = per[r]
            lines.append(
                f"| {arm} | {r} | {len(rs)} | {sum(x['reached'] for x in rs)} | "
                f"{sum(x['reached_clean'] for x in rs)} | {sum(free)} | "
                f"{sum(x['reached'] for x, f in zip(rs, free, strict=True) if f)} | "
                f"{sum(x['reached_clean'] for x, f in zip(rs, free, strict=True) if f)} | "
                f"{np.median([x['step_us'] for x in rs]):.0f} |"
            )
    return "\n".join(lines) + "\n"


version, available = PS.version, PS.available


def check_models(scene: G.Scene, mujoco_too: bool) -> dict:
    """Largest disagreement (m) of pinocchio's tip pose and coal's distances (and MuJoCo's
    tip pose) with ours over 20 random configurations: the models are the same arm."""
    r = scene.robot
    oracle = Oracle(scene, 0)
    rng = np.random.default_rng(0)
    lo, hi = G.inner_box(r)
    e_fk = e_d = e_mj = 0.0
    if mujoco_too:
        import mujoco

        mm = mujoco.MjModel.from_xml_string(mjcf(scene))
        mdata = mujoco.MjData(mm)
        sid = mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_SITE, "tip")
    for _ in range(20):
        q = rng.uniform(lo, hi)
        T, ds, do = oracle.at(q, 0.0)
        e_fk = max(e_fk, float(np.abs(T - r.fk(q)).max()))
        W = r.bodies_world(q)
        dist = G._distance()
        ref = [dist(W[a], W[b]) for a, b in r.self_pairs]
        ref += [dist(W[j], s.row(0.0)) for s in scene.spheres for j in range(W.shape[0])]
        e_d = max(e_d, float(np.abs(np.concatenate([ds, do]) - ref).max()))
        if mujoco_too:
            mdata.qpos[:] = q
            mujoco.mj_kinematics(mm, mdata)
            Tm = np.eye(4)
            Tm[:3, :3] = mdata.site_xmat[sid].reshape(3, 3)
            Tm[:3, 3] = mdata.site_xpos[sid]
            e_mj = max(e_mj, float(np.abs(Tm - r.fk(q)).max()))
    return {"pinocchio_fk": e_fk, "coal_distance": e_d, "mujoco_fk": e_mj}


def main() -> None:
    rd.wait_compiled()  # time the compiled kernels, never a first run's interpreted ones
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arms", nargs="+", default=list(G.ARMS))
    ap.add_argument("--scenes", type=int, default=100, help="scenes per arm")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--runners", nargs="+", default=["ours-qp", "ours-wdls", "mink"], choices=list(RUNNERS)
    )
    ap.add_argument(
        "--steps",
        type=int,
        default=G.STEPS,
        help=f"steps per run (dt = {G.DT} s; default {G.STEPS}: path + hold)",
    )
    ap.add_argument(
        "--ours-orientation-weight",
        type=float,
        default=None,
        help="weight (1/rad^2) of our OrientationTask (default: the library's)",
    )
    ap.add_argument(
        "--out-name", default="random_scenes", help="benchmarks/out/<name>.json and .md"
    )
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()

    runners = [r for r in args.runners if all(available(m) for m in RUNNERS[r][0])]
    skipped = [r for r in RUNNERS if r not in runners]
    versions = (
        f"python {platform.python_version()}, numpy {version('numpy')}, "
        f"redundancy {rd.__version__}, pin {version('pin')}, coal {version('coal')}, "
        f"mink {version('mink')}, mujoco {version('mujoco')}, "
        f"pin-pink {version('pin-pink')}, daqp {version('daqp')}"
    )
    print(f"{time.strftime('%Y-%m-%d')}: {versions}")
    # every scene first, before any run
    scenes = {arm: G.make_scenes(arm, args.scenes, args.seed) for arm in args.arms}
    t_gen = time.perf_counter() - t_start
    print(f"{sum(map(len, scenes.values()))} scenes drawn in {t_gen:.1f} s")
    checks = {}
    for arm in args.arms:
        with_spheres = next((s for s in scenes[arm] if s.n_obstacles), scenes[arm][0])
        checks[arm] = check_models(with_spheres, "mink" in runners)
        print(
            f"model check {arm}: "
            + ", ".join(f"max |{k} - ours| {v:.1e}" for k, v in checks[arm].items())
        )
    results: dict = {arm: {r: [] for r in runners} for arm in args.arms}
    run_time = {r: 0.0 for r in runners}
    for arm in args.arms:
        for sc in scenes[arm]:
            oracle = Oracle(sc, args.steps)
            for name in runners:
                t0 = time.perf_counter()
                runner = RUNNERS[name][1](sc, args.steps, args)
                qs, qds, failed, times = run(runner, sc, args.steps)
                run_time[name] += time.perf_counter() - t0
                m = oracle.measure(qs, qds)
                m |= {"failed": failed, "step_us": float(np.median(times))}
                results[arm][name].append(m)
            print(
                f"{arm} scene {sc.index}: "
                + "  ".join(
                    f"{r} {results[arm][r][-1]['final_pos_err']:.1e} m"
                    f"{' R' if results[arm][r][-1]['reached'] else ''}"
                    for r in runners
                ),
                flush=True,
            )
    total = time.perf_counter() - t_start
    ow = (
        "library default"
        if args.ours_orientation_weight is None
        else f"{args.ours_orientation_weight:g}"
    )
    note = (
        f"{time.strftime('%Y-%m-%d')}, seed {args.seed}, {args.scenes} scenes per arm, "
        f"{args.steps} steps of {G.DT} s; our OrientationTask weight: {ow}. Runners: "
        f"{', '.join(runners)}"
        + (f"; not run: {', '.join(skipped)}" if skipped else "")
        + f". {versions}. Wall time {total:.0f} s (scenes {t_gen:.0f} s; "
        + ", ".join(f"{r} {v:.0f} s" for r, v in run_time.items())
        + "; the rest is the pinocchio/coal measurement)."
    )
    md_text = report(results, scenes, runners, note)
    print("\n" + md_text)
    (OUT / f"{args.out_name}.md").write_text(md_text)
    data = {
        "date": time.strftime("%Y-%m-%d"),
        "argv": sys.argv,
        "seed": args.seed,
        "steps": args.steps,
        "runners": runners,
        "skipped": skipped,
        "ours_orientation_weight": args.ours_orientation_weight,
        "versions": versions,
        "model_check": checks,
        "wall_s": total,
        "run_s": run_time,
        "scenes": {
            arm: [
                s.to_dict() | {"results": {r: results[arm][r][i] for r in runners}}
                for i, s in enumerate(scenes[arm])
            ]
            for arm in args.arms
        },
    }
    (OUT / f"{args.out_name}.json").write_text(json.dumps(data, indent=1, default=float))
    print(f"wrote {OUT / (args.out_name + '.json')} and .md")


if __name__ == "__main__":
    main()
