"""This library, pink and mink on the same Panda scenes, side by side.

    python benchmarks/peers.py [--scenes two-balls 16-balls self] [--steps N] [--repeats R]
                               [--skip-pink] [--skip-mink] [--skip-scaling]

The scenes (benchmarks/_peer_scene.py, ``SCENES``): the Panda from its modified DH table with
its nine capsule/sphere bodies, a pose task from the home pose over 2 s then hold, joint
limits, the robot's self pairs, and moving balls (r = 0.07 m); dt = 0.01 s. "two-balls": two
balls cross the path at 0.2 m/s; "16-balls": 16 balls drift near the arm; "self": no balls,
a path that folds the arm onto itself. Each library steps along the path in this one
process. Timed per step: the step alone (ours ``Controller.step``; pink and mink their
``Configuration.update`` + ``set_target`` + ``solve_ik`` with daqp), the obstacle update
before it, and the loop as a user writes it (update + step). Quality is measured the same
way for all on the configurations each produced. Then the scaling of our step with the
number of obstacles and of self pairs (two-balls scene), with a linear fit and a plot in
benchmarks/out/scaling.png. Numbers: docs/peers.md.

Adding a solver is one entry in ``RUNNERS``: a name, the modules it needs, and a factory
``(scene, steps, args) -> runner`` whose runner has ``reset()``, ``move_obstacles(t)`` and
``step(q, k) -> q_dot``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _peer_scene as S  # noqa: E402

import redundancy as rd  # noqa: E402

OUT = Path(__file__).resolve().parent / "out"


# ---------------------------------------------------------------- runners
class Ours:
    name = "redundancy"

    def __init__(self, scene: S.Scene):
        self.scene = scene
        self.ctrl = S.ours_controller(scene)
        self.ctrl.update_obstacles(0.0)
        self.ctrl.step(scene.robot.home.copy(), 0.0)  # compile or load the numba kernel

    def reset(self) -> None:
        self.ctrl.update_obstacles(0.0)

    def move_obstacles(self, t: float) -> None:
        self.ctrl.update_obstacles(t)

    def step(self, q: np.ndarray, k: int) -> np.ndarray:
        return self.ctrl.step(q, k * S.DT)


class OursDiag(Ours):
    """Ours with the Controller's default diagnostics (condition number, self distances)."""

    name = "redundancy/diag"

    def __init__(self, scene: S.Scene):
        self.scene = scene
        self.ctrl = S.ours_controller(scene, diagnostics=True)
        self.ctrl.update_obstacles(0.0)
        self.ctrl.step(scene.robot.home.copy(), 0.0)


class OursQP(Ours):
    """Ours with the hard limits (``solver="qp"``): the same objective, limits kept."""

    name = "redundancy-qp"

    def __init__(self, scene: S.Scene):
        self.scene = scene
        self.ctrl = S.ours_qp_controller(scene)
        self.ctrl.update_obstacles(0.0)
        self.ctrl.step(scene.robot.home.copy(), 0.0)

    def reset(self) -> None:
        self.ctrl.reset()
        self.ctrl.update_obstacles(0.0)


class OursQPHard(OursQP):
    """The QP row with the soft collision tasks given no weight: the dampers alone."""

    name = "redundancy-qp/hard"

    def __init__(self, scene: S.Scene):
        self.scene = scene
        self.ctrl = S.ours_qp_hard_controller(scene)
        self.ctrl.update_obstacles(0.0)
        self.ctrl.step(scene.robot.home.copy(), 0.0)


class OursStack(OursQP):
    """The task stack on three priority levels (the task-stack issue's speed row): level 0
    the path's pose and the dampers, level 1 two more frame tasks (links 3 and 5 held at
    their start poses), level 2 a posture task toward home."""

    name = "redundancy-qp/stack"

    def __init__(self, scene: S.Scene):
        self.scene = scene
        hard = S.ours_qp_hard_controller(scene)
        r = scene.robot
        F = r.frames(r.home)
        extra = [
            rd.FrameTask(target=F[3], link=3, position_weight=1e4, priority=1),
            rd.FrameTask(target=F[5], link=5, position_weight=1e4, priority=1),
            rd.PostureTask(priority=2),
        ]
        self.ctrl = rd.Controller(r, hard.tasks + extra, hard.damping, diagnostics=False,
                                  solver="qp", limits=hard.limits)  # fmt: skip
        self.ctrl.update_obstacles(0.0)
        self.ctrl.step(r.home.copy(), 0.0)


class OursMove(Ours):
    """Ours, obstacles fed as a sensor would: ``move_obstacle(k, position, velocity)``."""

    name = "redundancy/move"

    def move_obstacles(self, t: float) -> None:
        for k, (c, v) in enumerate(zip(self.scene.centres(t), self.scene.velocities,
                                       strict=True)):
            self.ctrl.move_obstacle(k, c, v)


class Pink:
    """pink with its SelfCollisionBarrier over ``n_pairs`` closest pairs (default: all)."""

    def __init__(self, scene: S.Scene, steps: int, n_pairs: int | None = None):
        import pink
        import pinocchio as pin
        from pink.barriers import SelfCollisionBarrier
        from pink.limits import ConfigurationLimit, VelocityLimit

        self.pin, self.pink = pin, pink
        self.scene = scene
        # one d_min for every pair: inflate the obstacle spheres so that the barrier's
        # obstacle clearance is CLEAR_OBS while its self clearance is CLEAR_SELF
        model, geom, self.obstacle_ids = S.pinocchio_models(
            scene, S.CLEAR_OBS - S.CLEAR_SELF)
        self.model, self.geom = model, geom
        q0 = scene.robot.home.copy()
        self.conf = pink.Configuration(model, model.createData(), q0, collision_model=geom)
        self.frame = pink.FrameTask("tip", position_cost=float(np.sqrt(S.W_POS)),
                                    orientation_cost=float(np.sqrt(S.W_ORI)))
        self.posture = pink.PostureTask(cost=S.POSTURE_COST)
        self.posture.set_target(q0)
        self.tasks = [self.frame, self.posture]
        self.limits = [ConfigurationLimit(model), VelocityLimit(model)]
        total = len(geom.collisionPairs)
        n_pairs = total if n_pairs is None else min(n_pairs, total)
        self.name = "pink" if n_pairs == total else f"pink-{n_pairs}"
        self.barriers = [SelfCollisionBarrier(n_pairs, gain=S.PINK_BARRIER_GAIN,
                                              safe_displacement_gain=0.0, d_min=S.CLEAR_SELF)]
        # desired poses one period ahead (pink tracks dead-beat: gain 1 reaches the target
        # in one step), built before the run so that the timed step only sets them
        self.targets = []
        for k in range(steps):
            p, R = scene.target((k + 1) * S.DT)
            self.targets.append(pin.SE3(R.copy(), p.copy()))

    def reset(self) -> None:
        self.move_obstacles(0.0)

    def move_obstacles(self, t: float) -> None:
        for gid, c in zip(self.obstacle_ids, self.scene.centres(t), strict=True):
            self.geom.geometryObjects[gid].placement = self.pin.SE3(np.eye(3), c)

    def step(self, q: np.ndarray, k: int) -> np.ndarray:
        self.conf.update(q)
        self.frame.set_target(self.targets[k])
        return self.pink.solve_ik(self.conf, self.tasks, S.DT, solver="daqp", damping=S.W_V,
                                  limits=self.limits, barriers=self.barriers,
                                  safety_break=False)


class Mink:
    name = "mink"

    def __init__(self, scene: S.Scene, steps: int):
        import mink
        import mujoco

        self.mink = mink
        self.scene = scene
        model = mujoco.MjModel.from_xml_string(S.mjcf(scene))
        self.model = model
        r = scene.robot
        q0 = r.home.copy()
        self.conf = mink.Configuration(model, q0)
        self.frame = mink.FrameTask("tip", "site", position_cost=float(np.sqrt(S.W_POS)),
                                    orientation_cost=float(np.sqrt(S.W_ORI)))
        self.posture = mink.PostureTask(model, cost=S.POSTURE_COST)
        self.posture.set_target(q0)
        self.tasks = [self.frame, self.posture]

        class PairLimit(mink.CollisionAvoidanceLimit):
            """mink's limit over exactly the geom pairs given: its own pair filter drops
            pairs with a body welded to the world (the base capsule, the mocap obstacles)
            or a parent-child pair (link 1 vs an obstacle)."""

            def _construct_geom_id_pairs(self, geom_pairs):
                return [(min(a, b), max(a, b)) for a, b in geom_pairs]

        m = r.bodies.shape[0]
        gid = {model.geom(i).name: i for i in range(model.ngeom)}
        self_pairs = [(gid[f"b{a}"], gid[f"b{b}"]) for a, b in r.self_pairs]
        obst_pairs = [(gid[f"b{j}"], gid[f"o{k}"])
                      for k in range(scene.n_obstacles) for j in range(m)]
        vel = {f"j{i + 1}": float(r.velocity[i]) for i in range(r.n)}
        self.limits = [
            mink.ConfigurationLimit(model),
            mink.VelocityLimit(model, vel),
            PairLimit(model, self_pairs, gain=S.MINK_COLLISION_GAIN,
                      minimum_distance_from_collisions=S.CLEAR_SELF,
                      collision_detection_distance=S.INFLUENCE_SELF),
        ]
        if obst_pairs:
            self.limits.append(PairLimit(model, obst_pairs, gain=S.MINK_COLLISION_GAIN,
                                         minimum_distance_from_collisions=S.CLEAR_OBS,
                                         collision_detection_distance=S.INFLUENCE_OBS))
        self.targets = []
        for k in range(steps):
            p, R = scene.target((k + 1) * S.DT)
            self.targets.append(mink.SE3.from_rotation_and_translation(
                mink.SO3.from_matrix(R.copy()), p.copy()))

    def reset(self) -> None:
        self.move_obstacles(0.0)

    def move_obstacles(self, t: float) -> None:
        self.conf.data.mocap_pos[:] = self.scene.centres(t)

    def step(self, q: np.ndarray, k: int) -> np.ndarray:
        self.conf.update(q)
        self.frame.set_target(self.targets[k])
        return self.mink.solve_ik(self.conf, self.tasks, S.DT, "daqp", damping=S.W_V,
                                  limits=self.limits)


@dataclasses.dataclass
class RunnerSpec:
    """One row of the tables: ``make(scene, steps, args)`` builds the runner; ``needs`` are
    the modules it imports (a missing one skips the row, with a message)."""

    name: str
    needs: tuple[str, ...]
    make: object
    family: str = ""  # "pink" / "mink": --skip-pink / --skip-mink drop the row


RUNNERS = [
    RunnerSpec("redundancy", (), lambda scene, steps, args: Ours(scene)),
    RunnerSpec("redundancy/diag", (), lambda scene, steps, args: OursDiag(scene)),
    RunnerSpec("redundancy/move", (), lambda scene, steps, args: OursMove(scene)),
    RunnerSpec("redundancy-qp", (), lambda scene, steps, args: OursQP(scene)),
    RunnerSpec("redundancy-qp/hard", (), lambda scene, steps, args: OursQPHard(scene)),
    RunnerSpec("redundancy-qp/stack", (), lambda scene, steps, args: OursStack(scene)),
    RunnerSpec("pink", ("pink", "qpsolvers", "daqp"),
               lambda scene, steps, args: Pink(scene, steps), "pink"),
    RunnerSpec("pink-8", ("pink", "qpsolvers", "daqp"),
               lambda scene, steps, args: Pink(scene, steps, n_pairs=args.pink_pairs), "pink"),
    RunnerSpec("mink", ("mink", "mujoco", "daqp"),
               lambda scene, steps, args: Mink(scene, steps), "mink"),
]


_REPORTED: set = set()


def run_path(runner, scene: S.Scene, steps: int):
    """One pass along the path: (per-step times in us, configurations, rates, number of
    failed steps, per-step times of the obstacle update in us). A step whose solver fails
    (pink/mink raise NoSolutionFound when the QP is infeasible) commands zero rates and is
    counted."""
    n = scene.robot.n
    qs = np.empty((steps + 1, n))
    qds = np.empty((steps, n))
    times = np.empty(steps)
    moves = np.empty(steps)
    q = scene.robot.home.copy()
    qs[0] = q
    runner.reset()
    clock = time.perf_counter_ns
    failed = 0
    for k in range(steps):
        t0 = clock()
        runner.move_obstacles(k * S.DT)  # between steps, timed apart
        moves[k] = (clock() - t0) * 1e-3
        t0 = clock()
        try:
            qd = runner.step(q, k)
        except Exception as exc:  # a peer's "no solution": hold still, count it
            if not failed and (runner.name, id(scene)) not in _REPORTED:
                _REPORTED.add((runner.name, id(scene)))
                print(f"{runner.name}: step {k} failed ({type(exc).__name__}: {exc}); "
                      "holding still for failed steps")
            qd = np.zeros(n)
            failed += 1
        times[k] = (clock() - t0) * 1e-3
        qds[k] = qd
        q = q + S.DT * qds[k]
        qs[k + 1] = q
    return times, qs, qds, failed, moves


# ---------------------------------------------------------------- scaling of our step
def _ring_obstacles(count: int, rng: np.random.Generator, r_lo: float, r_hi: float) -> list:
    """``count`` standing spheres ``r_lo``-``r_hi`` m from the base axis, 0.2-0.9 m high."""
    out = []
    for _ in range(count):
        phi = rng.uniform(0, 2 * np.pi)
        rad = rng.uniform(r_lo, r_hi)
        c = np.array([rad * np.cos(phi), rad * np.sin(phi), rng.uniform(0.2, 0.9)])
        out.append((c, np.zeros(3)))
    return out


def time_chunks(fn, calls: int) -> list[float]:
    """Per-call times (us) of ``calls`` calls, timed in chunks of ten (keeps the clock's
    own cost small)."""
    out = []
    clock = time.perf_counter_ns
    for _ in range(max(1, calls // 10)):
        t0 = clock()
        for _ in range(10):
            fn()
        out.append((clock() - t0) / 10e3)
    return out


OBSTACLE_COUNTS = (1, 2, 4, 8, 16, 32, 64)


def scaling(scene: S.Scene, q_mid: np.ndarray, calls: int, rounds: int) -> dict:
    """Our step time (median us) at a fixed mid-path configuration against the number of
    obstacles -- "near": standing spheres scattered through the arm's workspace (0.1-0.5 m
    from the base axis, many inside their SOI, so rows are added), "far": beyond the arm's
    reach (1.0-1.4 m, distance tests only) -- and against the number of self pairs (the
    first k of the robot's list, with the scene's two obstacles). All controllers are
    timed round-robin, ``calls`` calls each per round, and the median over all is kept."""
    robot = scene.robot
    t_mid = 1.0
    pools = {"near": _ring_obstacles(64, np.random.default_rng(1), 0.1, 0.5),
             "far": _ring_obstacles(64, np.random.default_rng(2), 1.0, 1.4)}
    pairs = np.asarray(robot.self_pairs)
    pair_counts = (0, 3, 6, 9, 12, 15, 18, 21, 24, len(pairs))
    cases = []  # (series, count, controller)
    for key, pool in pools.items():
        for c in OBSTACLE_COUNTS:
            cases.append((f"obstacles_{key}", c, S.ours_controller(S.make_scene(pool[:c], robot))))
    for c in pair_counts:
        sub = dataclasses.replace(robot, self_pairs=pairs[:c].reshape(-1, 2).copy())
        cases.append(("pairs", c, S.ours_controller(S.make_scene(S.OBSTACLES, sub))))
    samples: list[list[float]] = [[] for _ in cases]
    for ctrl in (case[2] for case in cases):
        ctrl.update_obstacles(t_mid)
        ctrl.step(q_mid, t_mid)
    for _ in range(rounds):
        for i, (_, _, ctrl) in enumerate(cases):
            samples[i].extend(time_chunks(lambda c=ctrl: c.step(q_mid, t_mid), calls))
    res: dict = {}
    for i, (key, c, ctrl) in enumerate(cases):
        res.setdefault(key, []).append((c, float(np.median(samples[i])), _active(ctrl)))
    for key in list(res):
        rows = res[key]
        fit = np.polyfit([r[0] for r in rows], [r[1] for r in rows], 1)
        res["fit_" + key] = [float(fit[1]), float(fit[0])]
    return res


def _active(ctrl: rd.Controller) -> int:
    """Active constraint rows (obstacle + self) in the controller's last step."""
    return int(ctrl.value("n_obstacle") + ctrl.value("n_self"))


def plot_scaling(res: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    series = ((axes[0], "obstacles_near", "near (in the workspace)", "o"),
              (axes[0], "obstacles_far", "far (out of reach)", "s"),
              (axes[1], "pairs", "self pairs", "o"))
    for ax, key, label, marker in series:
        x = np.array([r[0] for r in res[key]], float)
        y = np.array([r[1] for r in res[key]])
        a, b = res["fit_" + key]
        line = ax.plot(x, y, marker, label=f"{label}: {a:.1f} + {b:.2f} n us")[0]
        xx = np.linspace(0, x.max(), 50)
        ax.plot(xx, a + b * xx, "-", color=line.get_color(), alpha=0.6)
    axes[0].set_xlabel("number of obstacles (27 self pairs)")
    axes[1].set_xlabel("number of self pairs (2 obstacles)")
    for ax in axes:
        ax.set_ylabel("step time, median (us)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("redundancy.Controller.step, Panda, pose + joint limits + obstacles + self")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# ---------------------------------------------------------------- consistency check
def check_models(scene: S.Scene, which: set) -> dict:
    """Largest disagreement of the peers' kinematics and distances with ours over random
    configurations (m): a check that the three scenes are the same arm."""
    from redundancy.reference.distance import prim_distance

    r = scene.robot
    rng = np.random.default_rng(0)
    qs = rng.uniform(r.lower, r.upper, size=(30, r.n))
    out = {}
    obs = scene.obstacle_rows(0.0)
    pairs = [tuple(p) for p in r.self_pairs] + [
        (j, r.bodies.shape[0] + k) for k in range(len(obs)) for j in range(r.bodies.shape[0])]
    if "pink" in which:
        import pinocchio as pin

        model, geom, _ = S.pinocchio_models(scene, 0.0)
        data, gdata = model.createData(), pin.GeometryData(geom)
        fid = model.getFrameId("tip")
        e_fk = e_d = 0.0
        for q in qs:
            pin.framesForwardKinematics(model, data, q)
            pin.updateGeometryPlacements(model, data, geom, gdata)
            pin.computeDistances(geom, gdata)
            e_fk = max(e_fk, float(np.abs(data.oMf[fid].homogeneous - r.fk(q)).max()))
            prims = np.vstack([r.bodies_world(q), obs])
            for i, (a, b) in enumerate(pairs):
                ref = prim_distance(prims[a], prims[b])[0]
                e_d = max(e_d, abs(gdata.distanceResults[i].min_distance - ref))
        out["pink"] = (e_fk, e_d)
    if "mink" in which:
        import mujoco

        model = mujoco.MjModel.from_xml_string(S.mjcf(scene))
        data = mujoco.MjData(model)
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tip")
        fromto = np.zeros(6)
        e_fk = e_d = 0.0
        for q in qs:
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            T = np.eye(4)
            T[:3, :3] = data.site_xmat[sid].reshape(3, 3)
            T[:3, 3] = data.site_xpos[sid]
            e_fk = max(e_fk, float(np.abs(T - r.fk(q)).max()))
            prims = np.vstack([r.bodies_world(q), obs])
            for a, b in pairs:
                ref = prim_distance(prims[a], prims[b])[0]
                dm = mujoco.mj_geomDistance(model, data, int(a), int(b), 10.0, fromto)
                e_d = max(e_d, abs(dm - ref))
        out["mink"] = (e_fk, e_d)
    return out


# ---------------------------------------------------------------- main
version, available = S.version, S.available


def run_scene(name: str, scene: S.Scene, specs: list, args) -> dict:
    """Time and measure every runner of ``specs`` on ``scene``; print the two tables."""
    runners = [spec.make(scene, args.steps, args) for spec in specs]
    for r in runners:  # one untimed pass each: imports, caches, first-call costs
        run_path(r, scene, min(args.steps, 20))
    times = {r.name: [] for r in runners}
    moves = {r.name: [] for r in runners}
    results = {}
    for rep in range(args.repeats):  # interleaved, so load drifts hit all alike
        for r in runners:
            ts, qs, qds, failed, mv = run_path(r, scene, args.steps)
            times[r.name].append(ts)
            moves[r.name].append(mv)
            if rep == 0:
                results[r.name] = S.metrics(scene, qs, qds) | {"failed": failed}
                np.save(OUT / f"peers_q_{name}_{r.name.replace('/', '_')}.npy", qs)
    base = float(np.median(np.concatenate(times["redundancy"])))
    base_loop = float(np.median(np.concatenate(times["redundancy"])
                                + np.concatenate(moves["redundancy"])))
    print(f"\nscene {name}: {S.SCENES[name][0]}; {scene.n_obstacles} obstacles, "
          f"{len(scene.robot.self_pairs)} self pairs")
    print(f"{args.steps} steps x {args.repeats} repeats. Times (us) over all steps: step = "
          "ours Controller.step, pink/mink Configuration.update + set_target + solve_ik "
          "(daqp); update = the obstacle update before it; loop = update + step.")
    print(f"{'library':16} {'step':>8} {'p99':>8} {'ratio':>7} {'update':>8} {'loop':>8} "
          f"{'loop p99':>8} {'ratio':>7}")
    summary = {}
    for lib, ts in times.items():
        st, mv = np.concatenate(ts), np.concatenate(moves[lib])
        loop = st + mv
        row = {"median_us": float(np.median(st)), "p99_us": float(np.percentile(st, 99)),
               "obstacle_update_us": float(np.median(mv)),
               "loop_median_us": float(np.median(loop)),
               "loop_p99_us": float(np.percentile(loop, 99))}
        row["ratio"] = row["median_us"] / base
        row["loop_ratio"] = row["loop_median_us"] / base_loop
        summary[lib] = row | {k: v for k, v in results[lib].items() if k != "series"}
        print(f"{lib:16} {row['median_us']:8.1f} {row['p99_us']:8.1f} {row['ratio']:7.1f} "
              f"{row['obstacle_update_us']:8.1f} {row['loop_median_us']:8.1f} "
              f"{row['loop_p99_us']:8.1f} {row['loop_ratio']:7.1f}")
    print("quality on the path, measured alike (our kinematics and distance function): "
          "errors against the desired pose, distances to the obstacles' surfaces")
    print(f"{'library':16} {'max ep m':>9} {'ep t>.5s':>9} {'max eo rad':>10} "
          f"{'min d_obs m':>11} {'min d_self m':>12} {'jl margin':>9} {'|qd|/vmax':>9} "
          f"{'failed':>6}")
    for lib in times:
        m = summary[lib]
        print(f"{lib:16} {m['max_pos_err']:9.2e} {m['max_pos_err_late']:9.2e} "
              f"{m['max_ori_err']:10.2e} {m['min_obst_dist']:11.4f} {m['min_self_dist']:12.4f} "
              f"{m['min_limit_margin']:9.3f} {m['max_speed_ratio']:9.2f} {m['failed']:6d}")
    nominal = _nominal(scene, args.steps)
    print(f"(without any avoidance: closest obstacle {nominal['min_obst_dist']:.4f} m, "
          f"smallest self distance {nominal['min_self_dist']:.4f} m)")
    return {"summary": summary, "nominal": nominal}


def main() -> None:
    rd.wait_compiled()  # time the compiled kernels, never a first run's interpreted ones
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", nargs="+", default=list(S.SCENES), choices=list(S.SCENES))
    ap.add_argument("--steps", type=int, default=300, help="steps per pass (dt = 0.01 s)")
    ap.add_argument("--repeats", type=int, default=10, help="passes along the path per library")
    ap.add_argument("--skip-pink", action="store_true")
    ap.add_argument("--skip-mink", action="store_true")
    ap.add_argument("--skip-scaling", action="store_true")
    ap.add_argument("--scaling-calls", type=int, default=500,
                    help="calls per controller and round in the scaling tables")
    ap.add_argument("--scaling-rounds", type=int, default=10)
    ap.add_argument("--pink-pairs", type=int, default=8,
                    help="pairs of the second pink run (its barrier's closest pairs)")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)

    skip = {"pink": args.skip_pink, "mink": args.skip_mink}
    specs = [sp for sp in RUNNERS if not skip.get(sp.family, False)
             and all(available(m) for m in sp.needs)]
    families = {sp.family for sp in specs}

    print(f"{time.strftime('%Y-%m-%d')}: python {platform.python_version()}, "
          f"numpy {version('numpy')}, numba {version('numba')}, redundancy {rd.__version__}, "
          f"pin {version('pin')}, pin-pink {version('pin-pink')}, mink {version('mink')}, "
          f"mujoco {version('mujoco')}, daqp {version('daqp')}, "
          f"qpsolvers {version('qpsolvers')}")
    default = S.make_scene()
    for lib, (e_fk, e_d) in check_models(default, families & {"pink", "mink"}).items():
        print(f"model check {lib}: max |tip pose - ours| {e_fk:.1e}, "
              f"max |distance - ours| {e_d:.1e} m over 30 random q")

    report = {"date": time.strftime("%Y-%m-%d"), "steps": args.steps,
              "repeats": args.repeats, "scenes": {}}
    for name in args.scenes:
        report["scenes"][name] = run_scene(name, S.SCENES[name][1](), specs, args)

    if not args.skip_scaling:
        q_mid = np.load(OUT / "peers_q_two-balls_redundancy.npy")[min(100, args.steps)] \
            if "two-balls" in args.scenes else default.robot.home
        res = scaling(default, q_mid, args.scaling_calls, args.scaling_rounds)
        report["scaling"] = res
        print("\nour step time (median us) vs number of obstacles (27 self pairs, standing "
              "spheres, q mid-path); active = obstacle + self rows in the step")
        print(f"{'obstacles':>9} {'near us':>9} {'active':>6} {'far us':>9} {'active':>6}")
        for (c, us_n, act_n), (_, us_f, act_f) in zip(res["obstacles_near"],
                                                     res["obstacles_far"], strict=True):
            print(f"{c:9d} {us_n:9.1f} {act_n:6d} {us_f:9.1f} {act_f:6d}")
        for key in ("near", "far"):
            a, b = res[f"fit_obstacles_{key}"]
            print(f"fit ({key}): {a:.1f} us + {b:.3f} us per obstacle")
        print("\nour step time (median us) vs number of self pairs (the scene's 2 obstacles)")
        print(f"{'pairs':>9} {'us':>9} {'active':>6}")
        for c, us, act in res["pairs"]:
            print(f"{c:9d} {us:9.1f} {act:6d}")
        a, b = res["fit_pairs"]
        print(f"fit: {a:.1f} us + {b:.3f} us per self pair")
        plot_scaling(res, OUT / "scaling.png")
        print(f"plot: {OUT / 'scaling.png'}")
    (OUT / "peers.json").write_text(json.dumps(report, indent=1))


def _nominal(scene: S.Scene, steps: int) -> dict:
    """Closest obstacle approach and smallest self distance (m) of the arm tracking the path
    with no obstacle or self-collision task."""
    r = scene.robot
    tasks = [rd.PositionTask(scene.path, S.W_POS, S.K_POS),
             rd.OrientationTask(scene.path, S.W_ORI, S.K_ORI),
             rd.JointLimitTask(r.lower, r.upper, S.JL_BUFFER, S.W_JL, S.K_JL)]
    ctrl = rd.Controller(r, tasks, rd.FixedDamping(S.W_V), diagnostics=False)
    q = r.home.copy()
    qs = [q]
    for k in range(steps):
        q = q + S.DT * ctrl.step(q, k * S.DT)
        qs.append(q)
    m = S.metrics(scene, np.array(qs), np.zeros((0, r.n)))
    return {"min_obst_dist": m["min_obst_dist"], "min_self_dist": m["min_self_dist"]}


if __name__ == "__main__":
    main()
