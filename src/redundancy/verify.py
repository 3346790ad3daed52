"""``redundancy verify DIR``: re-check a logged run with independent engines.

From the run directory alone (``log.csv``, ``scene.json``, ``trace.npz``, written by
``redundancy run``) it rebuilds the arm as a pinocchio model and the bodies and obstacles as
coal shapes, and at every logged step compares (docs/verify.md):

* kinematics: pinocchio's end-effector position of the logged q against the logged
  ``px, py, pz``, and its frames against the kept frames of ``trace.npz``;
* distances: coal's smallest arm-obstacle and self-pair distances against the logged
  ``dmin_obstacle`` and ``dmin_self`` (exact below the controller's ``exact_below``; above
  it the log holds a lower bound, checked as one);
* integration: q_{k+1} - q_k = dt q_dot_k (explicit Euler);
* and reports penetrations, joint-limit passes and joint speeds above ``robot.velocity``.

Where coal is known to be wrong it is not used as a reference: the depth of an overlap with
a flat cylinder (coal's EPA; its sphere-cylinder depth is wrong, tests/test_distance.py) is
checked for its sign only; overlaps of spheres and capsules are compared in depth too.
pinocchio and coal are an optional extra: ``pip install "redundancy[verify]"``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .exceptions import InputError
from .outputs.log import atomic_write, joint_limit_passes, read_log

#: Largest disagreements accepted: kinematics (m, and frame entries), separated distances
#: (m; coal's tight GJK on a cylinder is good to about 2e-6 m, tests/test_distance.py), Euler.
TOL_KINEMATICS = 1e-9
TOL_DISTANCE = 1e-6
TOL_DISTANCE_CYLINDER = 2e-6
TOL_EULER = 1e-12


def _engines():
    try:
        import coal
        import pinocchio
    except ImportError as exc:
        raise InputError(
            f"verify: needs pinocchio and coal ({exc.name} is not installed): "
            'pip install "redundancy[verify]"'
        ) from None
    return pinocchio, coal


def _load(run_dir: Path):
    if not run_dir.is_dir():
        raise InputError(f"{run_dir}: not a run directory")
    for name in ("log.csv", "scene.json"):
        if not (run_dir / name).is_file():
            raise InputError(f"{run_dir / name}: missing (write it with 'redundancy run')")
    log = read_log(run_dir / "log.csv", allow_incomplete=True)
    try:
        scene = json.loads((run_dir / "scene.json").read_text())
    except (ValueError, UnicodeDecodeError) as exc:
        raise InputError(f"{run_dir / 'scene.json'}: not JSON ({exc})") from None
    trace = None
    if (run_dir / "trace.npz").is_file():
        with np.load(run_dir / "trace.npz") as z:
            trace = {k: z[k] for k in z.files}
    return log, scene, trace


def _limits(values) -> np.ndarray:
    return np.array([np.inf if v is None else v for v in values], float)


class _Arm:
    """The arm as a pinocchio model: joint i placed by P[i] on its parent, turning about
    axes[i]; our frame {i} (before joint i turns) is an operational frame of joint i-1."""

    def __init__(self, pin, robot: dict) -> None:
        self.pin = pin
        P = np.array(robot["P"], float)
        axes = np.array(robot["axes"], float)
        self.n = int(robot["n"])
        model = pin.Model()
        parent = 0
        self.fids = []
        for i in range(self.n + 1):
            M = pin.SE3(P[i][:3, :3].copy(), P[i][:3, 3].copy())
            self.fids.append(model.addFrame(pin.Frame(f"f{i}", parent, M, pin.FrameType.OP_FRAME)))
            if i < self.n:
                joint = pin.JointModelRevoluteUnaligned(axes[i].copy())
                parent = model.addJoint(parent, joint, M, f"j{i + 1}")
        self.model = model
        self.data = model.createData()

    def frames(self, q: np.ndarray) -> np.ndarray:
        """(n+1, 4, 4) world frames at q (rad)."""
        pin = self.pin
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return np.array([self.data.oMf[f].homogeneous for f in self.fids])


def _z_to(u: np.ndarray) -> np.ndarray:
    """A rotation taking the z axis to unit u."""
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, u)
    s, c = np.linalg.norm(v), float(z @ u)
    if s < 1e-15:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]]) / s
    return np.eye(3) + s * K + (1 - c) * (K @ K)


class _Shapes:
    """coal geometry of packed rows [kind, p0, p1, radius] (m)."""

    def __init__(self, coal) -> None:
        self.coal = coal
        self.req = coal.DistanceRequest()
        self.req.gjk_tolerance = 1e-12
        self.req.gjk_max_iterations = 1000
        self.res = coal.DistanceResult()
        self.loose = coal.DistanceRequest()  # EPA's defaults for overlaps (as test_distance)
        self.cache: dict = {}

    def geom(self, row):
        kind, r = int(row[0]), float(row[7])
        p0, p1 = np.asarray(row[1:4], float), np.asarray(row[4:7], float)
        axis = p1 - p0
        length = float(np.linalg.norm(axis))
        key = (kind, r, round(length, 12))
        if kind == 0 or length < 1e-12:
            g = self.cache.setdefault(("s", r), None) or self.coal.Sphere(r)
            self.cache[("s", r)] = g
            c = p0 if kind == 0 else 0.5 * (p0 + p1)
            return g, self.coal.Transform3s(np.eye(3), c), False
        if key not in self.cache:
            g = self.coal.Capsule(r, length) if kind == 1 else self.coal.Cylinder(r, length)
            self.cache[key] = g
        T = self.coal.Transform3s(_z_to(axis / length), 0.5 * (p0 + p1))
        return self.cache[key], T, kind == 2

    def distance(self, a, b) -> tuple[float, bool]:
        ga, ta, ca = a
        gb, tb, cb = b
        self.res.clear()
        self.coal.distance(ga, ta, gb, tb, self.req, self.res)
        d = float(self.res.min_distance)
        if d <= TOL_DISTANCE:
            self.res.clear()
            self.coal.distance(ga, ta, gb, tb, self.loose, self.res)
            d = float(self.res.min_distance)
        return d, ca or cb


def _world_bodies(bodies: np.ndarray, F: np.ndarray) -> np.ndarray:
    out = np.empty((len(bodies), 8))
    for j, row in enumerate(bodies):
        T = F[int(row[0])]
        out[j, 0] = row[1]
        out[j, 1:4] = T[:3, :3] @ row[2:5] + T[:3, 3]
        out[j, 4:7] = T[:3, :3] @ row[5:8] + T[:3, 3]
        out[j, 7] = row[8]
    return out


def _offset(motion: dict, t: float):
    """Obstacle offset (m) at t (s) from its motion spec; None when unknown."""
    kind = motion.get("type")
    if kind == "static":
        return np.zeros(3)
    if kind == "linear":
        t0 = motion["t_start"]
        t1 = np.inf if motion["t_stop"] is None else motion["t_stop"]
        return np.array(motion["velocity"]) * (min(max(t, t0), t1) - t0)
    if kind == "waypoints":
        pts = np.array(motion["points"])
        return np.array([np.interp(t, motion["times"], pts[:, i]) for i in range(3)])
    if kind == "periodic":
        w = 2 * np.pi / motion["period"]
        return np.array(motion["amplitude"]) * np.sin(w * t + motion["phase"])
    return None


def _obstacle_rows(obstacles: list, t: float):
    rows = []
    for ob in obstacles:
        off = _offset(ob["motion"], t)
        if off is None:
            return None
        r = np.array(ob["row"], float)
        r[1:4] += off
        r[4:7] += off
        rows.append(r)
    return np.array(rows).reshape(-1, 8)


class _DistanceCheck:
    """Running comparison of one logged minimum distance with coal's."""

    def __init__(self) -> None:
        self.exact = self.bounded = self.penetrating = 0
        self.max_diff = 0.0
        self.max_depth_diff = 0.0
        self.worst_t = None
        self.bound_violations = 0
        self.sign_disagreements = 0
        self.coal_unreliable = 0
        self.first_penetration_t = None
        self.min_coal = np.inf

    def add(self, t: float, logged: float, ref: float, cyl: bool, exact_below: float) -> None:
        if not np.isfinite(ref):
            return
        self.min_coal = min(self.min_coal, ref)
        tol = TOL_DISTANCE_CYLINDER if cyl else TOL_DISTANCE
        if ref <= tol or logged <= 0:
            self.penetrating += 1
            if self.first_penetration_t is None and (ref < -tol or logged < 0):
                self.first_penetration_t = t
            if (ref < -tol) != (logged < 0) and abs(ref - logged) > tol:
                self.sign_disagreements += 1
            if cyl:
                self.coal_unreliable += 1  # EPA depth: compared by sign only
            elif ref < exact_below:
                self.max_depth_diff = max(self.max_depth_diff, abs(logged - ref))
            return
        if ref < exact_below:
            self.exact += 1
            diff = abs(logged - ref)
            if diff > self.max_diff:
                self.max_diff, self.worst_t = diff, t
        else:  # the log holds a lower bound
            self.bounded += 1
            if logged > ref + tol:
                self.bound_violations += 1

    def report(self) -> dict:
        return {
            "exact_steps": self.exact,
            "bounded_steps": self.bounded,
            "penetrating_steps": self.penetrating,
            "max_abs_diff_m": self.max_diff,
            "max_depth_diff_m": self.max_depth_diff,
            "worst_t": self.worst_t,
            "bound_violations": self.bound_violations,
            "sign_disagreements": self.sign_disagreements,
            "coal_depth_not_compared": self.coal_unreliable,
            "first_penetration_t": self.first_penetration_t,
            "min_coal_m": None if not np.isfinite(self.min_coal) else self.min_coal,
        }

    @property
    def ok(self) -> bool:
        return (
            self.max_diff <= TOL_DISTANCE_CYLINDER
            and self.max_depth_diff <= TOL_DISTANCE
            and self.bound_violations == 0
            and self.sign_disagreements == 0
        )


def verify(run_dir, *, write: bool = True) -> dict:
    """Check the run in ``run_dir``; write ``verify.json`` there (``write``) and return the
    report (``report["ok"]``, ``report["line"]``: a one-line summary)."""
    pin, coal = _engines()
    run_dir = Path(run_dir)
    log, scene, trace = _load(run_dir)
    robot = scene["robot"]
    n = int(robot["n"])
    q = np.column_stack([log[f"q{i + 1}"] for i in range(n)])
    qd = np.column_stack([log[f"qd{i + 1}"] for i in range(n)])
    p_log = np.column_stack([log["px"], log["py"], log["pz"]])
    t = log["t"]
    steps = len(t)
    arm = _Arm(pin, robot)
    shapes = _Shapes(coal)
    bodies = np.array(robot["bodies"], float).reshape(-1, 9)
    pairs = np.array(robot["self_pairs"], int).reshape(-1, 2)
    obstacles = scene["obstacles"]
    exact_below = float(scene["exact_below_m"])
    kept = {}
    if trace is not None:
        idx = np.searchsorted(t, trace["t"])
        for i, k in enumerate(idx):
            if k < steps and t[k] == trace["t"][i]:
                kept[int(k)] = i
    dobs, dself = _DistanceCheck(), _DistanceCheck()
    max_p = max_f = max_obs_row = 0.0
    notes = []
    for k in range(steps):
        F = arm.frames(q[k])
        max_p = max(max_p, float(np.max(np.abs(F[-1, :3, 3] - p_log[k]))))
        i = kept.get(k)
        if i is not None:
            max_f = max(max_f, float(np.max(np.abs(F - trace["frames"][i]))))
        W = _world_bodies(bodies, F)
        geo = [shapes.geom(r) for r in W]
        rows = _obstacle_rows(obstacles, float(t[k]))
        if rows is None and i is not None:
            rows = trace["obstacles"][i]
        if rows is not None and i is not None and len(obstacles):
            max_obs_row = max(max_obs_row, float(np.max(np.abs(rows - trace["obstacles"][i]))))
        if rows is not None and len(rows) and len(W):
            best, cyl = np.inf, False
            for ob in rows:
                g = shapes.geom(ob)
                for b in geo:
                    dist, c = shapes.distance(b, g)
                    if dist < best:
                        best, cyl = dist, c
            if np.isfinite(log["dmin_obstacle"][k]):
                dobs.add(float(t[k]), float(log["dmin_obstacle"][k]), best, cyl, exact_below)
        if len(pairs) and np.isfinite(log["dmin_self"][k]):
            best, cyl = np.inf, False
            for a, b in pairs:
                dist, c = shapes.distance(geo[a], geo[b])
                if dist < best:
                    best, cyl = dist, c
            dself.add(float(t[k]), float(log["dmin_self"][k]), best, cyl, exact_below)
    if any(_offset(o["motion"], 0.0) is None for o in obstacles):
        notes.append("an obstacle's motion is not a file motion: distances at kept steps only")
    if dobs.coal_unreliable or dself.coal_unreliable:
        notes.append(
            "overlaps with a cylinder: coal's EPA depth is known to be wrong "
            "(tests/test_distance.py), so those are compared by sign only"
        )
    dt = float(scene["dt"])
    # Euler between rows that are consecutive steps: all of them, unless the log keeps
    # only every N-th step (redundancy run --log-every), which leaves none to compare
    tt = np.asarray(log["t"], float)
    consecutive = np.abs(np.diff(tt) - dt) <= 1e-9 * np.maximum(1.0, np.abs(tt[1:]))
    euler_pairs = int(consecutive.sum())
    res = np.abs(q[1:] - q[:-1] - dt * qd[:-1])[consecutive]
    euler = float(np.max(res)) if euler_pairs else 0.0
    if steps > 1 and euler_pairs < steps - 1:
        notes.append(
            f"Euler checked on {euler_pairs} of {steps - 1} row pairs: the others are not "
            "consecutive steps (a log that keeps every N-th step)"
        )
    lower, upper = _limits(robot["lower"]), _limits(robot["upper"])
    passes = (
        joint_limit_passes(q.min(0), q.max(0), lower, upper, robot.get("joint_names", ()))
        if steps
        else []
    )
    vmax = _limits(robot["velocity"])
    over = np.abs(qd) > vmax
    speed = {
        "steps": int(np.any(over, axis=1).sum()),
        "max_ratio": float(np.max(np.abs(qd) / vmax)) if steps else 0.0,
        "joints": [int(j) + 1 for j in np.flatnonzero(np.any(over, axis=0))],
    }
    kin_ok = max_p <= TOL_KINEMATICS and max_f <= TOL_KINEMATICS and max_obs_row <= 1e-12
    ok = kin_ok and dobs.ok and dself.ok and euler <= TOL_EULER
    penetration = dobs.first_penetration_t is not None or dself.first_penetration_t is not None
    report = {
        "ok": bool(ok),
        "agrees": bool(ok),
        "log_status": log.status,
        "log_reason": log.reason,
        "steps_checked": steps,
        "kinematics": {
            "engine": f"pinocchio {pin.__version__}",
            "max_position_diff_m": max_p,
            "max_frame_diff": max_f,
            "frames_checked": len(kept),
            "max_obstacle_row_diff_m": max_obs_row,
        },
        "distances": {
            "engine": "coal",
            "exact_below_m": exact_below,
            "obstacle": dobs.report(),
            "self": dself.report(),
        },
        "euler_max_residual_rad": euler,
        "euler_pairs_checked": euler_pairs,
        "penetration": bool(penetration),
        "joint_limit_passes": passes,
        "speed_above_limit": speed,
        "tolerances": {
            "kinematics_m": TOL_KINEMATICS,
            "distance_m": TOL_DISTANCE,
            "distance_cylinder_m": TOL_DISTANCE_CYLINDER,
            "euler_rad": TOL_EULER,
        },
        "notes": notes,
    }
    report["line"] = _line(run_dir, report)
    if write:
        atomic_write(run_dir / "verify.json", json.dumps(report, indent=2, default=_plain))
    return report


def _plain(v):
    if isinstance(v, np.generic):
        return v.item()
    return None


def _line(run_dir: Path, r: dict) -> str:
    d = r["distances"]
    bits = [
        f"verify {run_dir}: {'agrees' if r['ok'] else 'DISAGREES'}",
        f"{r['steps_checked']} steps ({r['log_status']})",
        f"kinematics {r['kinematics']['max_position_diff_m']:.1e} m",
        f"distances obstacle {d['obstacle']['max_abs_diff_m']:.1e} m "
        f"/ self {d['self']['max_abs_diff_m']:.1e} m",
        f"Euler {r['euler_max_residual_rad']:.1e} rad"
        if r["euler_pairs_checked"] or r["steps_checked"] < 2
        else "Euler not checked (no two logged rows are consecutive steps)",
        "penetration" if r["penetration"] else "no penetration",
    ]
    if r["joint_limit_passes"]:
        worst = max(r["joint_limit_passes"], key=lambda p: p["by_rad"])
        bits.append(
            f"{len(r['joint_limit_passes'])} joint-limit pass(es), worst joint {worst['joint']} "
            f"by {worst['by_deg']:.1f} deg"
        )
    if r["speed_above_limit"]["steps"]:
        bits.append(f"{r['speed_above_limit']['steps']} steps above the speed limits")
    return "; ".join(bits)
