"""Slow spheres crossing links 3-5 in QP mode: where and why the QP relaxes (issue 24).

    python benchmarks/crossing_scenes.py [--arms panda rediestro] [--scenes 50] [--seed 0]
                                         [--speed 0.05 0.15] [--acceleration]
                                         [--obstacle-rate R] [--out-name crossing_scenes]

Scenes (:func:`make_scene`, scene ``i`` depends only on ``(seed, arm, i)``): a start
configuration drawn in the inner joint box of benchmarks/_random_scenes.py (every self pair
at least 10 mm apart), its end-effector pose held; one sphere (radius 3-8 cm, SOI margin
3 cm as in the README) on a straight line across a body of link 3, 4 or 5: through a point
of the body's axis (plus an offset of up to half the body's radius), on a direction
perpendicular to the axis, at a speed drawn in ``--speed`` (m/s), starting where it clears
every body by its SOI and 5 cm more (at least 0.3 m from the point), and running until it is
as far past the point.

Controller: the README's Python example (PositionTask, OrientationTask, JointLimitTask
buffer 0.15, ObstacleTask smooth, SelfCollisionTask margin 0.04, VariableDamping(0.5, 20),
``solver="qp"`` with the default limits; ``--acceleration`` adds a JointAccelerationLimit,
``--obstacle-rate`` sets the obstacle damper's rate xi / (d_i - d_s)).
Every step: coal distances (arm-sphere, self), the limit rows, and at every relaxed step
the step's QP rebuilt in numpy (:func:`redundancy.solver.limited_problem`, checked against
the controller's own bounds) and examined with scipy's HiGHS (:func:`attribute`).

Writes benchmarks/out/<out-name>.json and .md; numbers in docs/qp.md, "When the QP relaxes
on a slow obstacle".
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _random_scenes as G  # noqa: E402

import redundancy as rd  # noqa: E402
from redundancy.solver import limited_problem  # noqa: E402

OUT = Path(__file__).resolve().parent / "out"
DT = 0.01  # s
SOI_MARGIN = 0.03  # m, the README's ball
RADIUS = (0.03, 0.08)  # m
LINKS = (3, 4, 5)
START_CLEAR = SOI_MARGIN + 0.05  # m from every body at the start
MIN_APPROACH = 0.3  # m
FEAS_TOL = 1e-9  # m/s: a uniform slack below this is feasible
ARMS = {"panda": rd.robots.panda, "rediestro": rd.robots.rediestro}


# ---------------------------------------------------------------- scenes
@dataclass
class Scene:
    arm: str
    index: int
    q0: np.ndarray
    body: int  # index into robot.bodies
    link: int
    start: np.ndarray  # sphere centre at t = 0 (m)
    velocity: np.ndarray  # m/s
    radius: float  # m
    steps: int

    @property
    def speed(self) -> float:
        return float(np.linalg.norm(self.velocity))

    def centre(self, t: float) -> np.ndarray:
        return self.start + t * self.velocity

    def to_dict(self) -> dict:
        return {
            "arm": self.arm,
            "index": self.index,
            "q0": self.q0.tolist(),
            "body": self.body,
            "link": self.link,
            "start": self.start.tolist(),
            "velocity": self.velocity.tolist(),
            "speed": self.speed,
            "radius": self.radius,
            "steps": self.steps,
        }


def make_scene(arm: str, index: int, seed: int, speed=(0.05, 0.15)) -> Scene:
    """Scene ``index`` of ``arm`` for ``seed`` (deterministic; see the module docstring)."""
    r = G.robot(arm)
    rng = np.random.default_rng([seed, zlib.crc32(arm.encode()), index, 24])
    q0 = G._draw_start(r, rng)
    W = r.bodies_world(q0)
    bodies = [j for j in range(r.bodies.shape[0]) if int(r.bodies[j, 0]) in LINKS]
    v = float(rng.uniform(*speed))
    rad = float(rng.uniform(*RADIUS))
    for _ in range(1000):
        j = int(rng.choice(bodies))
        w = W[j]
        axis = w[4:7] - w[1:4]
        length = float(np.linalg.norm(axis))
        axis = axis / length if length > 1e-9 else G._unit(rng)
        point = w[1:4] + rng.uniform() * (w[4:7] - w[1:4])
        d = G._unit(rng)
        d -= (d @ axis) * axis  # across the link
        if np.linalg.norm(d) < 0.1:
            continue
        d /= np.linalg.norm(d)
        side = np.cross(axis, d)
        point = point + rng.uniform(-0.5, 0.5) * w[7] * side
        approach = MIN_APPROACH
        while approach < 1.5:
            row = G.sphere_row(point - approach * d, rad)
            if G.obstacle_clearance(W, row) > START_CLEAR:
                break
            approach += 0.05
        else:
            continue
        steps = int(round(2.0 * approach / v / DT))
        return Scene(arm, index, q0, j, int(r.bodies[j, 0]), point - approach * d, v * d, rad,
                     steps)  # fmt: skip
    raise RuntimeError(f"{arm} scene {index}: no crossing line in 1000 draws")


def controller(scene: Scene, acceleration: bool = False,
               obstacle_rate: float | None = None) -> tuple[rd.Controller, list]:  # fmt: skip
    """The README example's controller (QP, default limits) on ``scene``; (ctrl, tasks).
    ``acceleration`` adds a JointAccelerationLimit; ``obstacle_rate`` (1/s) gives the
    ObstacleLimit the speed rate (d_i - d_s) instead of its default (20 1/s)."""
    robot = G.robot(scene.arm)
    T0 = robot.fk(scene.q0)
    path = rd.Path.hold(T0[:3, 3], T0[:3, :3])
    ball = rd.MovingObstacle(rd.geometry.Sphere(scene.start, scene.radius),
                             soi_margin=SOI_MARGIN, motion=rd.Linear(scene.velocity))  # fmt: skip
    tasks = [
        rd.PositionTask(path),
        rd.OrientationTask(path),
        rd.JointLimitTask(robot.lower, robot.upper, buffer=0.15),
        rd.ObstacleTask([ball], schedule="smooth"),
        rd.SelfCollisionTask(margin=0.04),
    ]
    limits = None
    if acceleration or obstacle_rate is not None:
        limits = rd.limits.default_limits(robot, True)
        if acceleration:
            limits.append(rd.JointAccelerationLimit())
        if obstacle_rate is not None:
            ob = rd.ObstacleLimit()
            ob = rd.ObstacleLimit(speed=obstacle_rate * (ob.influence - ob.safety))
            limits = [ob if isinstance(lim, rd.ObstacleLimit) else lim for lim in limits]
    ctrl = rd.Controller(robot, tasks, rd.VariableDamping(gain=0.5, maximum=20.0),
                         solver="qp", limits=limits, dt=DT)  # fmt: skip
    return ctrl, tasks


# ---------------------------------------------------------------- measurement (coal)
class Coal:
    """coal distances of the arm's bodies to the sphere and of the self pairs."""

    def __init__(self, robot: rd.Robot, radius: float):
        import coal

        from redundancy.reference.kinematics import z_to

        self.coal, self.z_to, self.robot = coal, z_to, robot
        self.ball = coal.Sphere(radius)
        self.req = coal.DistanceRequest()

    def _geom(self, row):
        coal = self.coal
        kind, r, p0, p1 = int(row[0]), row[7], row[1:4], row[4:7]
        if kind == 0:
            return coal.Sphere(r), coal.Transform3s(np.eye(3), p0)
        u = p1 - p0
        length = float(np.linalg.norm(u))
        g = coal.Capsule(r, length) if kind == 1 else coal.Cylinder(r, length)
        return g, coal.Transform3s(self.z_to(u / length), 0.5 * (p0 + p1))

    def _d(self, ga, ta, gb, tb) -> float:
        res = self.coal.DistanceResult()
        self.coal.distance(ga, ta, gb, tb, self.req, res)
        return float(res.min_distance)

    def at(self, q: np.ndarray, centre: np.ndarray) -> tuple[float, int, float]:
        """(arm-sphere distance, the nearest body, smallest self distance) (m)."""
        W = self.robot.bodies_world(q)
        geoms = [self._geom(w) for w in W]
        tb = self.coal.Transform3s(np.eye(3), centre)
        do = [self._d(g, t, self.ball, tb) for g, t in geoms]
        ds = [self._d(*geoms[a], *geoms[b]) for a, b in self.robot.self_pairs]
        j = int(np.argmin(do))
        return do[j], j, min(ds, default=np.inf)


# ---------------------------------------------------------------- feasibility (HiGHS)
def uniform_slack(lo, hi, C, c_lo, rows=None) -> float:
    """The smallest t (m/s) with C x + t >= c_lo, lo <= x <= hi (over ``rows``, default all):
    <= 0 where the limits can all hold. scipy's HiGHS, independent of our QP."""
    from scipy.optimize import linprog

    rows = np.arange(C.shape[0]) if rows is None else np.asarray(rows, int)
    n = lo.shape[0]
    if rows.size == 0:
        return -np.inf if np.all(lo <= hi) else np.inf
    Cr, cr = C[rows], c_lo[rows]
    # variables (x, t): minimise t s.t. -C x - t <= -c_lo
    A_ub = np.hstack([-Cr, -np.ones((rows.size, 1))])
    res = linprog(
        np.r_[np.zeros(n), 1.0], A_ub=A_ub, b_ub=-cr,
        bounds=[(a, b) for a, b in zip(lo, hi, strict=True)] + [(-10.0, None)],
        method="highs",
    )  # fmt: skip
    if res.status != 0:
        raise RuntimeError(f"linprog: {res.message}")
    return float(res.x[-1])


def least_slack(lo, hi, C, c_lo) -> float:
    """The largest of the least slacks s >= 0 (m/s, least squares) with C x + s >= c_lo,
    lo <= x <= hi; daqp, with 1e-10 |x|^2 to make the QP strictly convex."""
    import qpsolvers

    n, r = lo.shape[0], C.shape[0]
    y = qpsolvers.solve_qp(
        np.diag(np.r_[np.full(n, 1e-10), np.ones(r)]), np.zeros(n + r),
        -np.hstack([C, np.eye(r)]), -c_lo, lb=np.r_[lo, np.zeros(r)],
        ub=np.r_[hi, np.full(r, np.inf)], solver="daqp", primal_tol=1e-12, dual_tol=1e-12,
    )  # fmt: skip
    return float(np.max(y[n:]))


def best_rate(lo, hi, c) -> float:
    """The largest c^T x over the box lo <= x <= hi (m/s): a row's best escape rate."""
    return float(np.sum(np.where(c > 0, c * hi, c * lo)))


def _limits_of(ctrl):
    return {type(lim).__name__: lim for lim in ctrl.limits}


def rebuild(ctrl, tasks, q, t, qd_prev, obst, pred, drop=(), no_correction=False):
    """The step's QP in numpy (A, b, lo, hi, C, c_lo, joint relaxations, row info), with the
    limits named in ``drop`` left out; ``no_correction``: the damper rows uncorrected."""
    lims = [lim for lim in ctrl.limits if type(lim).__name__ not in drop]
    config = rd.Configuration(ctrl.robot, q)
    A, b, lo, hi, C, c_lo, jrel = limited_problem(
        config, tasks, ctrl.damping, t, lims, dt=ctrl.dt, qd_prev=qd_prev, obst=obst,
        predicted=None if no_correction else pred,
    )  # fmt: skip
    return A, b, lo, hi, C, c_lo, jrel


def attribute(ctrl, tasks, q, t, qd_prev, obst, pred, rows) -> dict:
    """Why this relaxed step's QP was infeasible. The step's QP rebuilt in numpy (checked
    against the controller's bounds: ``check``), then with scipy's HiGHS: the uniform slack
    of the full problem (``full``, > 0: infeasible; daqp asked too), each row alone against
    the joint box (its best rate c^T x over the box against its need c_lo), and
    counterfactuals (``cf``: the uniform slack with a limit left out, the correction off,
    no push-out below d_s, the self rows left out, each obstacle row alone)."""
    lim = _limits_of(ctrl)
    robot = ctrl.robot
    n = robot.n
    A, b, lo, hi, C, c_lo, jrel = rebuild(ctrl, tasks, q, t, qd_prev, obst, pred)
    lo_c = np.array([r.lower for r in rows[:n]])
    hi_c = np.array([r.upper for r in rows[:n]])
    rlo_c = np.array([r.lower for r in rows[n:]])
    check = np.inf
    if c_lo.size == rlo_c.size:
        check = max(float(np.max(np.abs(lo - lo_c))), float(np.max(np.abs(hi - hi_c))),
                    float(np.max(np.abs(c_lo - rlo_c), initial=0.0)))  # fmt: skip
    out = {"check": check, "full": uniform_slack(lo, hi, C, c_lo)}
    import qpsolvers

    x = None
    if C.shape[0]:
        x = qpsolvers.solve_qp(A, -b, -C, -c_lo, lb=lo, ub=hi, solver="daqp",
                               primal_tol=1e-12, dual_tol=1e-12)  # fmt: skip
    out["daqp_feasible"] = x is not None
    kinds = [r.kind for r in rows[n:]]
    obst_rows = [k for k, kind in enumerate(kinds) if kind == "obstacle"]
    self_rows = [k for k, kind in enumerate(kinds) if kind == "self"]
    # boxes with one limit left out
    boxes = {}
    for name, drop in (("position", ("JointPositionLimit",)), ("speed", ("JointVelocityLimit",)),
                       ("acceleration", ("JointAccelerationLimit",))):  # fmt: skip
        if drop[0] in lim:
            _, _, lo2, hi2, _, _, _ = rebuild(ctrl, tasks, q, t, qd_prev, obst, pred, drop)
            boxes[name] = (lo2, hi2)
    cf = {name: uniform_slack(*box, C, c_lo) for name, box in boxes.items()}
    c3 = c_lo
    if pred is not None:
        _, _, _, _, _, c3, _ = rebuild(ctrl, tasks, q, t, qd_prev, obst, pred, no_correction=True)
        cf["correction"] = uniform_slack(lo, hi, C, c3)
    cf["self_rows"] = uniform_slack(lo, hi, C, c_lo, obst_rows) if self_rows else None
    cf["obstacle_rows"] = uniform_slack(lo, hi, C, c_lo, obst_rows) if obst_rows else None
    # no push-out: a row below d_s asks only what it asks at d_s (its correction kept)
    obs, sel = lim.get("ObstacleLimit"), lim.get("SelfCollisionLimit")
    c4 = c_lo.copy()
    for k, r in enumerate(rows[n:]):
        dmp = (obs if r.kind == "obstacle" else sel).at_period(ctrl.dt)
        if r.value < dmp.safety:
            c4[k] -= float(dmp.lower_bound(r.value) - dmp.lower_bound(dmp.safety))
    cf["pushout"] = uniform_slack(lo, hi, C, c4) if np.any(c4 != c_lo) else None
    out["cf"] = cf
    # the least slacks (least squares, within the joint box) against the controller's
    out["least_slack"] = least_slack(lo, hi, C, c_lo) if x is None and C.shape[0] else 0.0
    # each row alone against the box, and what restores it
    pos = lim.get("JointPositionLimit")
    lower, upper, margin = pos.resolve(robot) if pos is not None else (None, None, None)
    alone = []
    for k, r in enumerate(rows[n:]):
        c = C[k]
        e = {
            "row": k,
            "kind": r.kind,
            "i": r.i,
            "j": r.j,
            "link": int(robot.bodies[r.i, 0]),
            "d": float(r.value),
            "need": float(c_lo[k]),
            "need_uncorrected": float(c3[k]),
            "need_no_pushout": float(c4[k]),
            "best": best_rate(lo, hi, c),
            "norm": float(np.linalg.norm(c)),
            "relaxation": float(r.relaxation),
        }
        for name, box in boxes.items():
            e[f"best_no_{name}"] = best_rate(*box, c)
        if "position" in boxes and e["best"] < e["need"] and pos is not None:
            # the joints whose position limit alone holds the row back
            lone = []
            for i in range(n):
                lo3, hi3 = lo.copy(), hi.copy()
                lo3[i], hi3[i] = boxes["position"][0][i], boxes["position"][1][i]
                if best_rate(lo3, hi3, c) > best_rate(lo, hi, c) + 1e-12:
                    room = min(upper[i] - margin[i] - q[i], q[i] - lower[i] - margin[i])
                    lone.append((i, float(room), float(qd_prev[i])))
            e["position_joints"] = lone
        alone.append(e)
    out["rows"] = [e for e in alone if e["relaxation"] > 0 or e["best"] < e["need"]]
    out["joint_relaxed"] = [int(i) for i in range(n) if jrel[i] > 0]
    # a joint interval gave way: the acceleration limit to the position limit's braking bound
    # (the interval without the acceleration limit needs no relaxation), else speed/position
    out["joint_relaxed_acceleration"] = False
    if out["joint_relaxed"] and "acceleration" in boxes:
        _, _, _, _, _, _, jrel2 = rebuild(ctrl, tasks, q, t, qd_prev, obst, pred,
                                          ("JointAccelerationLimit",))  # fmt: skip
        out["joint_relaxed_acceleration"] = bool(np.all(jrel2 <= 0))
    return out


def _single_cause(e: dict) -> str:
    """Why one row cannot hold against the joint box on its own."""
    if e["kind"] == "obstacle" and (e["link"] <= 1 or e["norm"] < 1e-9):
        return "base or link 1 (no joint moves the point away)"
    if e["need_uncorrected"] <= e["best"]:
        return "prediction correction"
    if e.get("best_no_position", -np.inf) >= e["need"]:
        return "joint at its position limit"
    if e.get("best_no_acceleration", -np.inf) >= e["need"]:
        return "acceleration limit"
    if e.get("best_no_speed", -np.inf) >= e["need"]:
        return "speed limit"
    if e["need_no_pushout"] <= e["best"]:
        return "damper push-out below d_s"
    return "several joint limits together"


def cause(a: dict) -> str:
    """One cause per relaxed step: the solver (the full problem is feasible); else, where a
    row cannot hold even alone against the joint box, that row's cause (the worst such row;
    :func:`_single_cause`, tried in this order: the base or link 1, the prediction
    correction, a joint at its position limit, the acceleration limit, a speed limit, the
    push-out below d_s); else the rows conflict among themselves: by the first counterfactual
    that restores feasibility (correction, push-out, the self rows, a position limit, the
    acceleration limit, a speed limit), else "rows pinch the arm (geometry)"."""
    if not any(e["relaxation"] > 0 for e in a["rows"]):  # only a joint interval gave way
        return ("joint interval: acceleration given up for the position limit"
                if a["joint_relaxed_acceleration"] else "joint interval: position vs speed")
    if a["full"] <= FEAS_TOL or a["daqp_feasible"]:
        return "solver"
    single = [e for e in a["rows"] if e["best"] < e["need"] - FEAS_TOL]
    if single:
        return _single_cause(max(single, key=lambda e: e["need"] - e["best"]))
    cf = a["cf"]

    def ok(key):
        return cf.get(key) is not None and cf[key] <= FEAS_TOL

    for key, label in (("correction", "prediction correction"),
                       ("pushout", "damper push-out below d_s"),
                       ("self_rows", "obstacle rows against self rows"),
                       ("position", "joint at its position limit (rows together)"),
                       ("acceleration", "acceleration limit (rows together)"),
                       ("speed", "speed limit (rows together)")):  # fmt: skip
        if ok(key):
            return label
    return "rows pinch the arm (geometry)"


# ---------------------------------------------------------------- run
def run_scene(scene: Scene, acceleration: bool = False, analyse: bool = True,
              obstacle_rate: float | None = None) -> dict:  # fmt: skip
    robot = G.robot(scene.arm)
    ctrl, tasks = controller(scene, acceleration, obstacle_rate)
    oracle = Coal(robot, scene.radius)
    q = scene.q0.copy()
    n = robot.n
    steps = []
    for k in range(scene.steps):
        t = k * DT
        ctrl.update_obstacles(t)
        qd_prev, obst = ctrl.qd.copy(), ctrl.obst.copy()
        pred = ctrl.predicted_distances(t)
        qd = ctrl.step(q, t).copy()
        rows = ctrl.limit_rows()
        relaxed = [r for r in rows if r.relaxation > 0]
        rec = {
            "k": k,
            "status": ctrl.value("qp_status"),
            "relaxed": ctrl.value("relaxed"),
            "n_rows": len(rows) - n,
            "active": [(r.kind, r.i, r.j) for r in rows if r.multiplier != 0.0],
            "relaxed_rows": [(r.kind, r.i, r.j, r.value, r.relaxation) for r in relaxed],
            "at_speed": [i for i in range(n) if abs(qd[i]) >= robot.velocity[i] * (1 - 1e-9)],
        }
        if relaxed and analyse:
            a = attribute(ctrl, tasks, q, t, qd_prev, obst, pred, rows)
            a["cause"] = cause(a)
            rec["why"] = a
        q = q + DT * qd
        d_obs, j_near, d_self = oracle.at(q, scene.centre(t + DT))
        past = float(max(0.0, np.max(np.maximum(robot.lower - q, q - robot.upper))))
        rec |= {"d_obs": d_obs, "body": j_near, "d_self": d_self, "limit_violation": past}
        steps.append(rec)
    return summarise(scene, steps)


def summarise(scene: Scene, steps: list) -> dict:
    relaxed = [s for s in steps if s["relaxed"] > 0]
    episodes = []
    for s in relaxed:
        if episodes and episodes[-1][-1]["k"] == s["k"] - 1:
            episodes[-1].append(s)
        else:
            episodes.append([s])
    causes: dict[str, int] = {}
    for s in relaxed:
        if "why" in s:
            causes[s["why"]["cause"]] = causes.get(s["why"]["cause"], 0) + 1
    onset = [ep[0]["why"]["cause"] for ep in episodes if "why" in ep[0]]
    detail = []
    for ep in episodes:
        a = ep[0].get("why")
        if a is None:
            continue
        worst = max(a["rows"], key=lambda e: e["need"] - e["best"], default=None)
        detail.append({
            "k": ep[0]["k"],
            "steps": len(ep),
            "cause": a["cause"],
            "row": None if worst is None else {
                key: worst[key] for key in ("kind", "i", "j", "link", "d", "need", "best", "norm")
            },
            "position_joints": [] if worst is None else worst.get("position_joints", []),
            "min_d": min(s["d_obs"] for s in ep),
        })  # fmt: skip
    return {
        "scene": scene.to_dict(),
        "min_obst_clear": min(s["d_obs"] for s in steps),
        "min_self_clear": min(s["d_self"] for s in steps),
        "max_limit_violation": max(s["limit_violation"] for s in steps),
        "relaxed_steps": len(relaxed),
        "episodes": [(ep[0]["k"], len(ep)) for ep in episodes],
        "causes": causes,
        "onset_causes": onset,
        "onsets": detail,
        # the row relaxation taken beyond the least one, summed over the steps (m)
        "excess": DT * sum(
            max(0.0, max((x[4] for x in s["relaxed_rows"] if x[0] != "joint"), default=0.0)
                - s["why"]["least_slack"]) for s in relaxed if "why" in s
        ),  # fmt: skip
        "max_check": max((s["why"]["check"] for s in relaxed if "why" in s), default=0.0),
        "relaxed_detail": relaxed,
    }


def report(results: dict, note: str) -> str:
    lines = [note, ""]
    lines += ["| arm | scenes | relaxing | relaxed steps | penetrating | min clearance (mm) |",
              "|---|---|---|---|---|---|"]  # fmt: skip
    total_causes: dict[str, list[int]] = {}
    for arm, res in results.items():
        lines.append(
            f"| {arm} | {len(res)} | {sum(r['relaxed_steps'] > 0 for r in res)} | "
            f"{sum(r['relaxed_steps'] for r in res)} | "
            f"{sum(r['min_obst_clear'] < 0 for r in res)} | "
            f"{1e3 * min(r['min_obst_clear'] for r in res):.2f} |"
        )
        for r in res:
            for c, v in r["causes"].items():
                e = total_causes.setdefault(c, [0, 0, 0])
                e[0] += v
            for c in r["onset_causes"]:
                total_causes.setdefault(c, [0, 0, 0])[1] += 1
            for c in set(r["causes"]):
                total_causes[c][2] += 1
    lines += ["", "| cause | relaxed steps | episodes (by their first step) | scenes |",
              "|---|---|---|---|"]  # fmt: skip
    for c, (s, e, sc) in sorted(total_causes.items(), key=lambda kv: -kv[1][0]):
        lines.append(f"| {c} | {s} | {e} | {sc} |")
    lines += ["", "| arm | scene | aimed at link | speed (m/s) | radius (m) | relaxed steps | "
              "min clearance (mm) | relaxed beyond the least (mm) | episode: first step, "
              "length, cause at its first step (row's link, joints whose position limit holds "
              "it: room rad) |", "|---" * 9 + "|"]  # fmt: skip
    for arm, res in results.items():
        for r in res:
            if not r["relaxed_steps"]:
                continue
            sc = r["scene"]
            eps = []
            for e in r["onsets"]:
                row = e["row"]
                where = "" if row is None else f"{row['kind']} row, link {row['link']}"
                joints = ", ".join(f"joint {i + 1}: {room:.4f}" for i, room, _ in
                                   e["position_joints"])  # fmt: skip
                eps.append(f"{e['k']}, {e['steps']}, {e['cause']} ({where}"
                           + (f"; {joints}" if joints else "") + ")")  # fmt: skip
            lines.append(
                f"| {arm} | {sc['index']} | {sc['link']} | {sc['speed']:.3f} | "
                f"{sc['radius']:.3f} | {r['relaxed_steps']} | "
                f"{1e3 * r['min_obst_clear']:.2f} | {1e3 * r['excess']:.2f} | "
                + "; ".join(eps) + " |"
            )
    return "\n".join(lines) + "\n"


def main() -> None:
    rd.wait_compiled()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arms", nargs="+", default=list(ARMS))
    ap.add_argument("--scenes", type=int, default=50, help="scenes per arm")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--speed", type=float, nargs=2, default=(0.05, 0.15), help="m/s")
    ap.add_argument("--acceleration", action="store_true", help="add a JointAccelerationLimit")
    ap.add_argument("--obstacle-rate", type=float, default=None,
                    help="ObstacleLimit speed / (d_i - d_s), 1/s (default: the library's, 20)")
    ap.add_argument("--only", type=int, nargs="*", help="run only these scene indices")
    ap.add_argument("--out-name", default="crossing_scenes")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    results = {}
    for arm in args.arms:
        results[arm] = []
        idx = args.only if args.only else range(args.scenes)
        for i in idx:
            sc = make_scene(arm, i, args.seed, tuple(args.speed))
            r = run_scene(sc, args.acceleration, obstacle_rate=args.obstacle_rate)
            results[arm].append(r)
            print(
                f"{arm} {i}: link {sc.link} {sc.speed:.3f} m/s r {sc.radius:.3f}: "
                f"min {1e3 * r['min_obst_clear']:.2f} mm, relaxed {r['relaxed_steps']} "
                f"{r['episodes']} {r['causes']} check {r['max_check']:.1e}",
                flush=True,
            )
    note = (
        f"{time.strftime('%Y-%m-%d')}, `{' '.join(['python', *sys.argv])}`: seed {args.seed}, "
        f"speeds {args.speed[0]}-{args.speed[1]} m/s, "
        f"{'default limits + JointAccelerationLimit' if args.acceleration else 'default limits'}"
        + (f", obstacle damper rate {args.obstacle_rate:g} 1/s" if args.obstacle_rate else "")
        + f"; python {platform.python_version()}, numpy {np.__version__}; "
        f"wall {time.perf_counter() - t0:.0f} s."
    )
    md = report(results, note)
    print("\n" + md)
    (OUT / f"{args.out_name}.md").write_text(md)
    (OUT / f"{args.out_name}.json").write_text(json.dumps(
        {"argv": sys.argv, "results": results}, indent=1, default=float))  # fmt: skip
    print(f"wrote {OUT / (args.out_name + '.json')} and .md")


if __name__ == "__main__":
    main()
