"""Tracking at equal clearance: our QP mode against mink on the peer scenes and held-out ones.

    PYTHONPATH=src python benchmarks/equal_clearance.py [--scenes two-balls 16-balls self]
                                                        [--steps 300] [--skip-mink]

For each scene (the three of benchmarks/_peer_scene.py, on which the library's defaults were
chosen, three held out on 2026-12-18 and three more on 2026-12-19: ``SCENES``) mink runs
first, as in benchmarks/peers.py (its floors: 30 mm to the balls, 10 mm between the arm's
bodies). Then our controller runs with
``solver="qp"`` and its floors d_s set to the clearance mink actually kept (rounded down to
0.1 mm, never above mink's own floors), in several variants:

* ``peers``: the tasks of peers.py's ``redundancy-qp`` row (soft JLA, self and obstacle
  tasks in the objective beside the hard limits, each with its weight);
* ``default``: what a user gets: ``JointLimitTask``, ``ObstacleTask`` and
  ``SelfCollisionTask`` given no weight (weighed 0 under their hard limits,
  ``redundancy.solver.qp_tasks``), pose gains, damper speeds and W_O as given in ``ROWS``
  or, where None, the library's defaults (K = min(100, 1/dt) 1/s, 100 here; dampers closing
  20 (obstacles) / 25 (self) 1/s of their gap; W_O = 1e3 /rad^2);
* ``no-soft``: the soft collision tasks at weight 0 (the hard dampers alone), JLA kept at
  its weight;
* ``bare``: no soft collision task and no JLA task (the hard limits alone).

``ROWS`` lists the runs; the table prints the K, xi and W_O each ran with. Quality is
measured with the same metrics as peers.py (``_peer_scene.metrics``). A row
"holds" when its max e_P and e_O are <= mink's, its clearances >= mink's (to 0.1 mm) and
every joint stays within its speed limit. Prints one table; numbers: docs/peers.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _peer_scene as S  # noqa: E402

import redundancy as rd  # noqa: E402
from redundancy.compiled import layout as L  # noqa: E402


def obstacles_of(scene: S.Scene) -> bool:
    return scene.n_obstacles > 0


def run(step, scene: S.Scene, steps: int, move=None):
    n = scene.robot.n
    qs = np.empty((steps + 1, n))
    qds = np.empty((steps, n))
    q = scene.robot.home.copy()
    qs[0] = q
    for k in range(steps):
        if move is not None:
            move(k * S.DT)
        qds[k] = step(q, k)
        q = q + S.DT * qds[k]
        qs[k + 1] = q
    return S.metrics(scene, qs, qds)


# (variant, K 1/s, xi obstacles m/s, xi self m/s, W_O 1/rad^2); None: the library's default
# (K = min(100, 1/dt); xi = 20 1/s (obstacles) or 25 1/s (self) times d_i - d_s; W_O = 1e3)
ROWS = (
    ("peers", 50.0, 0.5, 0.5, 1e3),
    ("default", 50.0, 0.5, 0.5, None),  # the defaults before 2026-12-18 (K 50, xi 0.5)
    ("default", None, None, None, None),
    ("default", None, None, None, 200.0),
    ("default", None, None, None, 100.0),
    ("no-soft", None, None, None, None),
    ("bare", None, None, None, 100.0),
    ("bare", 100.0, 0.5, 0.5, 10.0),
)


def ours(
    scene: S.Scene,
    ds_obs: float,
    ds_self: float,
    variant: str,
    gain=None,
    xi=None,
    w_ori=None,
    xi_self=None,
    w_jl=None,
):
    """Our QP controller with floors ds_obs, ds_self (m), the tasks of ``variant``, gains
    K (1/s), damper speeds xi (obstacles) and xi_self (self pairs), m/s, and orientation
    weight w_ori (1/rad^2); None leaves the library's default."""
    r = scene.robot
    obstacles = [
        rd.MovingObstacle(
            scene.obstacle_rows(0.0)[k],
            soi_margin=S.INFLUENCE_OBS,
            motion=rd.Linear(scene.velocities[k]),
        )
        for k in range(scene.n_obstacles)
    ]
    ori = {} if w_ori is None else {"weight": w_ori}
    tasks = [
        rd.PositionTask(scene.path, gain=gain),
        rd.OrientationTask(scene.path, gain=gain, **ori),
    ]
    if variant in ("peers", "no-soft"):  # JLA given its weight: kept under the hard limit
        tasks.append(rd.JointLimitTask(r.lower, r.upper, S.JL_BUFFER, S.W_JL, S.K_JL))
    elif variant == "default":  # given no weight: 0 under the hard position limit
        tasks.append(rd.JointLimitTask(r.lower, r.upper, S.JL_BUFFER, w_jl))
    if variant == "peers":
        tasks.append(rd.SelfCollisionTask(S.INFLUENCE_SELF, S.W_SELF, S.K_SELF, "smooth"))
        tasks.append(rd.ObstacleTask(obstacles, S.W_OBS, S.K_OBS, "smooth"))
    elif variant == "default":  # given no weight: 0 under their dampers
        tasks.append(rd.SelfCollisionTask(S.INFLUENCE_SELF))
        tasks.append(rd.ObstacleTask(obstacles))
    else:  # the hard dampers alone: the obstacles are known to the limit only
        tasks.append(rd.ObstacleTask(obstacles, weight=0.0))
    limits = [
        rd.JointPositionLimit(),
        rd.JointVelocityLimit(),
        rd.ObstacleLimit(safety=ds_obs, influence=ds_obs + S.INFLUENCE_OBS, speed=xi),
        rd.SelfCollisionLimit(
            safety=ds_self, influence=max(S.INFLUENCE_SELF, ds_self + 0.02), speed=xi_self
        ),
    ]
    if not obstacles:
        tasks = [t for t in tasks if not isinstance(t, rd.ObstacleTask)]
        limits = [lim for lim in limits if not isinstance(lim, rd.ObstacleLimit)]
    ctrl = rd.Controller(r, tasks, rd.FixedDamping(S.W_V), solver="qp", limits=limits)
    ctrl.update_obstacles(0.0)
    return ctrl


# the three peer scenes the defaults were chosen on, and held-out ones (balls drifting near
# the default path, other seeds, counts and speeds: benchmarks/_peer_scene.near_obstacles;
# paths folding the arm other ways)
SCENES = {name: spec[1] for name, spec in S.SCENES.items()}
SCENES.update({
    "8-balls-fast": lambda: S.make_scene(S.near_obstacles(count=8, seed=11, speed=0.15)),
    "4-balls-close": lambda: S.make_scene(
        S.near_obstacles(count=4, seed=5, speed=0.1, band=(0.01, 0.04))
    ),
    "16-balls-s7": lambda: S.make_scene(S.near_obstacles(count=16, seed=7, speed=0.08)),
    # held out on 2026-12-19, after W_O = 200 was chosen on the six above
    "12-balls-s19": lambda: S.make_scene(S.near_obstacles(count=12, seed=19, speed=0.12)),
    "self-2": lambda: S.make_scene((), offset=(-0.3, 0.25, -0.35), yaw=0.4),
    "self-3": lambda: S.make_scene((), offset=(-0.2, -0.3, -0.45), yaw=-0.3),
})  # fmt: skip


def fmt(x: float, e: bool = True) -> str:
    if not np.isfinite(x):
        return "—"
    return f"{x:.2e}" if e else f"{x:.4f}"


def main(argv=None) -> int:
    rd.wait_compiled()  # time the compiled kernels, never a first run's interpreted ones
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), choices=list(SCENES))
    ap.add_argument("--steps", type=int, default=300)
    args = ap.parse_args(argv)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import peers  # noqa: PLC0415  (mink's runner, only when this script runs)

    print(
        "| scene | run | K 1/s | xi obs / self m/s | W_O | d_s obs / self mm | max e_P m "
        "| max e_O rad | min d_obs m | min d_self m | max |q̇|/v | holds |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in args.scenes:
        scene = SCENES[name]()
        mk = peers.Mink(scene, args.steps)
        mk.reset()
        m = run(mk.step, scene, args.steps, mk.move_obstacles)
        dob = m["min_obst_dist"]
        ds_obs = min(S.CLEAR_OBS, np.floor(dob * 1e4) / 1e4) if np.isfinite(dob) else S.CLEAR_OBS
        ds_self = min(S.CLEAR_SELF, np.floor(m["min_self_dist"] * 1e4) / 1e4)
        print(
            f"| {name} | mink | (1 step) | | "
            f"| {S.CLEAR_OBS * 1e3:.0f} / {S.CLEAR_SELF * 1e3:.0f} "
            f"| {fmt(m['max_pos_err'])} | {fmt(m['max_ori_err'])} | {fmt(dob, False)} "
            f"| {fmt(m['min_self_dist'], False)} | {m['max_speed_ratio']:.2f} | |"
        )
        for variant, gain, xi, xi_self, w_ori in ROWS:
            ctrl = ours(scene, ds_obs, ds_self, variant, gain, xi, w_ori, xi_self)

            def step(q, k, ctrl=ctrl):
                return ctrl.step(q, k * S.DT).copy()

            o = run(step, scene, args.steps, ctrl.update_obstacles)
            ok = (
                o["max_pos_err"] <= m["max_pos_err"]
                and o["max_ori_err"] <= m["max_ori_err"]
                and o["max_speed_ratio"] <= 1.0 + 1e-9
                and o["min_self_dist"] >= m["min_self_dist"] - 1e-4
                and (not np.isfinite(dob) or o["min_obst_dist"] >= dob - 1e-4)
            )
            K, lo, ls = ctrl.prm[L.P_KP], ctrl.prm[L.P_LOXI], ctrl.prm[L.P_LSXI]
            xi_o = f"{lo:.2g}" if obstacles_of(scene) else "—"
            print(
                f"| | {variant} | {K:.0f} | {xi_o} / {ls:.2g} "
                f"| {ctrl.prm[L.P_WO]:g} "
                f"| {ds_obs * 1e3:.1f} / {ds_self * 1e3:.1f} "
                f"| {fmt(o['max_pos_err'])} | {fmt(o['max_ori_err'])} "
                f"| {fmt(o['min_obst_dist'], False)} | {fmt(o['min_self_dist'], False)} "
                f"| {o['max_speed_ratio']:.2f} | {'yes' if ok else 'no'} |"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
