"""The same Panda scene in this library, in pink and in mink, side by side.

    python benchmarks/peers.py [--steps N] [--repeats R] [--skip-pink] [--skip-mink]
                               [--skip-scaling]

The scene (benchmarks/_peer_scene.py): the Panda from its modified DH table with its nine
capsule/sphere bodies, a pose task from the home pose to home + [0.15, 0.2, -0.1] m with a
90 deg turn about z over 2 s then hold, joint limits, two spheres (r = 0.07 m) moving on
straight lines at 0.2 m/s past the arm, and the robot's self pairs; dt = 0.01 s. Each
library steps along the path in this one process; obstacles are moved between steps. The
timed region is one controller step: ours ``Controller.step``; pink and mink their
``Configuration.update`` (their kinematics and distances) + ``set_target`` + ``solve_ik``
(daqp). Quality is measured the same way for all three on the configurations each
produced. Then the scaling of our step with the number of obstacles and of self pairs,
with a linear fit and a plot in benchmarks/out/scaling.png. Numbers: docs/peers.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.metadata as md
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


class Pink:
    name = "pink"

    def __init__(self, scene: S.Scene, steps: int):
        import pinocchio as pin
        import pink
        from pink.barriers import SelfCollisionBarrier
        from pink.limits import ConfigurationLimit, VelocityLimit

        self.pin, self.pink = pin, pink
        self.scene = scene
        # one d_min for every pair: inflate the obstacle spheres so that the barrier's
        # obstacle clearance is CLEAR_OBS while its self clearance is CLEAR_SELF_HARD
        model, geom, self.obstacle_ids = S.pinocchio_models(
            scene, S.CLEAR_OBS - S.CLEAR_SELF_HARD)
        self.model, self.geom = model, geom
        q0 = scene.robot.home.copy()
        self.conf = pink.Configuration(model, model.createData(), q0, collision_model=geom)
        self.frame = pink.FrameTask("tip", position_cost=float(np.sqrt(S.W_POS)),
                                    orientation_cost=float(np.sqrt(S.W_ORI)))
        self.posture = pink.PostureTask(cost=S.POSTURE_COST)
        self.posture.set_target(q0)
        self.tasks = [self.frame, self.posture]
        self.limits = [ConfigurationLimit(model), VelocityLimit(model)]
        self.barriers = [SelfCollisionBarrier(len(geom.collisionPairs), gain=S.PINK_BARRIER_GAIN,
                                              safe_displacement_gain=0.0,
                                              d_min=S.CLEAR_SELF_HARD)]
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
                      minimum_distance_from_collisions=S.CLEAR_SELF_HARD,
                      collision_detection_distance=S.DETECT_SELF),
        ]
        if obst_pairs:
            self.limits.append(PairLimit(model, obst_pairs, gain=S.MINK_COLLISION_GAIN,
                                         minimum_distance_from_collisions=S.CLEAR_OBS,
                                         collision_detection_distance=S.DETECT_OBS))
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


def run_path(runner, scene: S.Scene, steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One pass along the path: (per-step times in us, configurations, rates)."""
    n = scene.robot.n
    qs = np.empty((steps + 1, n))
    qds = np.empty((steps, n))
    times = np.empty(steps)
    q = scene.robot.home.copy()
    qs[0] = q
    runner.reset()
    clock = time.perf_counter_ns
    for k in range(steps):
        runner.move_obstacles(k * S.DT)  # between steps, not timed
        t0 = clock()
        qd = runner.step(q, k)
        times[k] = (clock() - t0) * 1e-3
        qds[k] = qd
        q = q + S.DT * qds[k]
        qs[k + 1] = q
    return times, qs, qds


# ---------------------------------------------------------------- scaling of our step
def _ring_obstacles(count: int, rng: np.random.Generator) -> list:
    """``count`` static spheres around the arm, 0.1-0.5 m from the base axis."""
    out = []
    for _ in range(count):
        phi = rng.uniform(0, 2 * np.pi)
        rad = rng.uniform(0.1, 0.5)
        c = np.array([rad * np.cos(phi), rad * np.sin(phi), rng.uniform(0.2, 0.9)])
        out.append((c, np.zeros(3)))
    return out


def time_calls(fn, calls: int, repeats: int) -> float:
    """Median per-call time (us) over ``repeats`` x ``calls`` calls timed in tens."""
    out = []
    clock = time.perf_counter_ns
    for _ in range(repeats):
        for _ in range(calls // 10):
            t0 = clock()
            for _ in range(10):
                fn()
            out.append((clock() - t0) / 10e3)
    return float(np.median(out))


def scaling(scene: S.Scene, q_mid: np.ndarray, calls: int, repeats: int) -> dict:
    robot = scene.robot
    rng = np.random.default_rng(1)
    pool = _ring_obstacles(64, rng)
    t_mid = 1.0
    rows_o = []
    for count in (1, 2, 4, 8, 16, 32, 64):
        ctrl = S.ours_controller(S.make_scene(pool[:count], robot))
        ctrl.update_obstacles(t_mid)
        ctrl.step(q_mid, t_mid)
        us = time_calls(lambda c=ctrl: c.step(q_mid, t_mid), calls, repeats)
        rows_o.append((count, us, int(ctrl.prm.size and _active(ctrl, q_mid, t_mid))))
    rows_p = []
    pairs = np.asarray(robot.self_pairs)
    for count in (0, 3, 6, 9, 12, 15, 18, 21, 24, len(pairs)):
        sub = dataclasses.replace(robot, self_pairs=pairs[:count].reshape(-1, 2).copy())
        ctrl = S.ours_controller(S.make_scene(S.OBSTACLES, sub))
        ctrl.update_obstacles(t_mid)
        ctrl.step(q_mid, t_mid)
        us = time_calls(lambda c=ctrl: c.step(q_mid, t_mid), calls, repeats)
        rows_p.append((count, us, _active(ctrl, q_mid, t_mid)))
    fit_o = np.polyfit([r[0] for r in rows_o], [r[1] for r in rows_o], 1)
    fit_p = np.polyfit([r[0] for r in rows_p], [r[1] for r in rows_p], 1)
    return {"obstacles": rows_o, "pairs": rows_p,
            "fit_obstacles": [float(fit_o[1]), float(fit_o[0])],
            "fit_pairs": [float(fit_p[1]), float(fit_p[0])]}


def _active(ctrl: rd.Controller, q: np.ndarray, t: float) -> int:
    """Active constraint rows (obstacle + self) at (q, t), from a diagnostics controller."""
    ctrl.prm[rd.controller.L.P_COND] = 1.0
    ctrl.step(q, t)
    n = int(ctrl.value("n_obstacle") + ctrl.value("n_self"))
    ctrl.prm[rd.controller.L.P_COND] = 0.0
    return n


def plot_scaling(res: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    for ax, key, fit, label in ((axes[0], "obstacles", "fit_obstacles", "obstacles"),
                                (axes[1], "pairs", "fit_pairs", "self pairs")):
        x = np.array([r[0] for r in res[key]], float)
        y = np.array([r[1] for r in res[key]])
        a, b = res[fit]
        ax.plot(x, y, "o", label="measured (median)")
        xx = np.linspace(0, x.max(), 50)
        ax.plot(xx, a + b * xx, "-", label=f"fit {a:.1f} + {b:.2f} n us")
        ax.set_xlabel(f"number of {label}")
        ax.set_ylabel("step time (us)")
        ax.grid(alpha=0.3)
        ax.legend()
    axes[0].set_title("redundancy step vs obstacles (27 self pairs)")
    axes[1].set_title("redundancy step vs self pairs (2 obstacles)")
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
def version(dist: str) -> str:
    try:
        return md.version(dist)
    except md.PackageNotFoundError:
        return "-"


def available(module: str) -> bool:
    try:
        __import__(module)
    except Exception as exc:  # noqa: BLE001 - any import failure means "not usable"
        print(f"{module} is not usable here ({type(exc).__name__}: {exc}); skipping it")
        return False
    return True


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300, help="steps per pass (dt = 0.01 s)")
    ap.add_argument("--repeats", type=int, default=5, help="passes along the path per library")
    ap.add_argument("--skip-pink", action="store_true")
    ap.add_argument("--skip-mink", action="store_true")
    ap.add_argument("--skip-scaling", action="store_true")
    ap.add_argument("--scaling-calls", type=int, default=2000)
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)

    scene = S.make_scene()
    which = set()
    if not args.skip_pink and available("pink") and available("qpsolvers") \
            and available("daqp"):
        which.add("pink")
    if not args.skip_mink and available("mink") and available("mujoco") \
            and available("daqp"):
        which.add("mink")

    print(f"python {platform.python_version()}, numpy {version('numpy')}, "
          f"numba {version('numba')}, redundancy {rd.__version__}, pin {version('pin')}, "
          f"pin-pink {version('pin-pink')}, mink {version('mink')}, "
          f"mujoco {version('mujoco')}, daqp {version('daqp')}, "
          f"qpsolvers {version('qpsolvers')}")
    if which:
        for lib, (e_fk, e_d) in check_models(scene, which).items():
            print(f"model check {lib}: max |tip pose - ours| {e_fk:.1e}, "
                  f"max |distance - ours| {e_d:.1e} m over 30 random q")

    runners = [Ours(scene)]  # warms up numba before anything is timed
    if "pink" in which:
        runners.append(Pink(scene, args.steps))
    if "mink" in which:
        runners.append(Mink(scene, args.steps))
    for r in runners:  # one untimed pass each: imports, caches, first-call costs
        run_path(r, scene, min(args.steps, 20))

    times = {r.name: [] for r in runners}
    results = {}
    for rep in range(args.repeats):  # interleaved, so load drifts hit all alike
        for r in runners:
            ts, qs, qds = run_path(r, scene, args.steps)
            times[r.name].append(ts)
            if rep == 0:
                results[r.name] = S.metrics(scene, qs, qds)
                np.save(OUT / f"peers_q_{r.name}.npy", qs)

    base = np.median(np.concatenate(times["redundancy"]))
    print(f"\n{args.steps} steps x {args.repeats} repeats, dt = {S.DT} s; step time in us "
          "(median / p99 over all steps); quality on the path, measured alike")
    hdr = (f"{'library':11} {'median':>8} {'p99':>8} {'ratio':>7} {'max ep m':>9} "
           f"{'max eo rad':>10} {'min d_obs m':>11} {'min d_self m':>12} "
           f"{'jl margin':>9} {'|qd|/vmax':>9}")
    print(hdr)
    summary = {}
    for name, ts in times.items():
        all_ts = np.concatenate(ts)
        med, p99 = float(np.median(all_ts)), float(np.percentile(all_ts, 99))
        m = results[name]
        summary[name] = {"median_us": med, "p99_us": p99, "ratio": med / base,
                         **{k: v for k, v in m.items() if k != "series"}}
        print(f"{name:11} {med:8.1f} {p99:8.1f} {med / base:7.1f} {m['max_pos_err']:9.2e} "
              f"{m['max_ori_err']:10.2e} {m['min_obst_dist']:11.4f} {m['min_self_dist']:12.4f} "
              f"{m['min_limit_margin']:9.3f} {m['max_speed_ratio']:9.2f}")
    # how close the obstacles come to the arm if nobody avoided them
    nominal = _nominal(scene, args.steps)
    print(f"(without any avoidance the arm would come to {nominal:.4f} m of an obstacle)")

    report = {"steps": args.steps, "repeats": args.repeats, "summary": summary,
              "nominal_min_obst_dist": nominal}
    if not args.skip_scaling:
        q_mid = np.load(OUT / "peers_q_redundancy.npy")[min(100, args.steps)]
        res = scaling(scene, q_mid, args.scaling_calls, 5)
        report["scaling"] = res
        print("\nour step time vs number of obstacles (27 self pairs, static spheres around "
              "the arm, q mid-path)")
        print(f"{'obstacles':>9} {'median us':>10} {'active rows':>11}")
        for c, us, act in res["obstacles"]:
            print(f"{c:9d} {us:10.1f} {act:11d}")
        a, b = res["fit_obstacles"]
        print(f"fit: {a:.1f} us + {b:.3f} us per obstacle")
        print(f"\nour step time vs number of self pairs (the scene's 2 obstacles)")
        print(f"{'pairs':>9} {'median us':>10} {'active rows':>11}")
        for c, us, act in res["pairs"]:
            print(f"{c:9d} {us:10.1f} {act:11d}")
        a, b = res["fit_pairs"]
        print(f"fit: {a:.1f} us + {b:.3f} us per self pair")
        plot_scaling(res, OUT / "scaling.png")
        print(f"plot: {OUT / 'scaling.png'}")
    (OUT / "peers.json").write_text(json.dumps(report, indent=1))


def _nominal(scene: S.Scene, steps: int) -> float:
    """Closest obstacle approach (m) of the arm tracking the path with no obstacle task."""
    bare = S.make_scene(())
    bare = dataclasses.replace(scene, starts=bare.starts, velocities=bare.velocities)
    ctrl = S.ours_controller(bare)
    q = scene.robot.home.copy()
    qs = [q]
    for k in range(steps):
        q = q + S.DT * ctrl.step(q, k * S.DT)
        qs.append(q)
    qs = np.array(qs)
    return S.metrics(scene, qs, np.zeros((0, scene.robot.n)))["min_obst_dist"]


if __name__ == "__main__":
    main()
