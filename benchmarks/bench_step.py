"""Step benchmark: one configuration-control step per call, from Python.

    python benchmarks/bench_step.py [--calls 20000] [--repeats 7]

Cases (``CASES``, on the REDIESTRO stand-in and the Panda): pose tasks only (diagnostics
off), pose with the default diagnostics (condition number, self distances), the full step
(pose + JLA + two moving obstacles + all self pairs) with diagnostics off and on (the
difference is the condition number: the self distances are computed for the task anyway).
Reports the median and p99 of per-call time in microseconds, and the plain-numpy reference
solve of the same math for the ratio. Also the cold start of ``redundancy run`` (numba
compiling vs loading its cache). Numbers go in docs/performance.md.

Adding a case (or a solver mode) is one entry in ``CASES``: a name, whether the task set is
the full one, and the keyword arguments of ``rd.Controller``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import redundancy as rd
from redundancy.geometry import Sphere

ROOT = Path(__file__).resolve().parents[1]


def tasks_for(robot, case: str):
    T0 = robot.fk(robot.home)
    path = rd.Path.linear(T0[:3, 3], T0[:3, :3], T0[:3, 3] + [0.1, 0.1, -0.05], T0[:3, :3], 2.0)
    tasks = [rd.PositionTask(path, 1e7, 10.0), rd.OrientationTask(path, 10.0, 10.0)]
    if case == "full":
        tasks.append(
            rd.JointLimitTask(
                np.maximum(robot.lower, -3), np.minimum(robot.upper, 3), 0.2, 1000.0, 10.0
            )
        )
        W = robot.bodies_world(robot.home)
        obs = []
        for j, v in ((3, [0, -0.2, 0]), (8, [0.2, 0, 0])):
            c = 0.5 * (W[j, 1:4] + W[j, 4:7])
            obs.append(
                rd.MovingObstacle(
                    Sphere(c - 0.3 * np.array(v), 0.07),
                    soi_margin=0.03,
                    motion=rd.Linear(np.array(v, float)),
                )
            )
        tasks.append(rd.ObstacleTask(obs, 1e4, 1.0, "smooth"))
        tasks.append(rd.SelfCollisionTask(0.05, 1e4, 2.0))
    return tasks


CASES = [
    # (name, full task set?, Controller keyword arguments)
    ("pose", False, {"diagnostics": False}),
    ("pose+diag", False, {"diagnostics": True}),
    ("full-nodiag", True, {"diagnostics": False}),
    ("full", True, {"diagnostics": True}),
]


def time_calls(fn, calls: int, repeats: int) -> np.ndarray:
    """Per-call times (us): ``repeats`` batches of ``calls``, each timed call by call in
    chunks of 10 to keep the clock's own cost small."""
    out = []
    for _ in range(repeats):
        for _ in range(calls // 10):
            t0 = time.perf_counter_ns()
            for _ in range(10):
                fn()
            out.append((time.perf_counter_ns() - t0) / 10e3)
    return np.array(out)


def bench_case(robot, case: str, full: bool, kwargs: dict, calls: int, repeats: int) -> dict:
    tasks = tasks_for(robot, "full" if full else "pose")
    ctrl = rd.Controller(robot, tasks, rd.FixedDamping(1.0), **kwargs)
    q = robot.home + 0.05
    ctrl.update_obstacles(0.5)
    for _ in range(2000):
        ctrl.step(q, 0.5)
    ts = time_calls(lambda: ctrl.step(q, 0.5), calls, repeats)
    cfg_q = q.copy()
    ref = time_calls(
        lambda: rd.solve(rd.Configuration(robot, cfg_q), tasks, ctrl.damping, 0.5),
        max(10, calls // 200),
        1,
    )
    return {
        "robot": robot.name,
        "case": case,
        "median": float(np.median(ts)),
        "p99": float(np.percentile(ts, 99)),
        "numpy": float(np.median(ref)),
        "active": int(ctrl.value("n_active")),
        "pairs": int(ctrl.pairs.shape[0]),
    }


def cold_start() -> dict:
    """Wall time of `redundancy run` on a book scenario: first run with an empty numba cache,
    then with the cache warm."""
    scen = ROOT / "scenarios" / "fig3_13abc.toml"
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "redundancy", "run", str(scen), "--out", out, "--quiet"],
                env=env,
                check=True,
                capture_output=True,
            )
            times.append(time.perf_counter() - t0)
    return {"first": times[0], "later": float(np.median(times[1:]))}


def main() -> None:
    rd.wait_compiled()  # time the compiled kernels, never a first run's interpreted ones
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--no-cold", action="store_true", help="skip the cold-start measurement")
    args = ap.parse_args()
    rows = []
    for robot in (rd.robots.rediestro(), rd.robots.panda()):
        for case, full, kwargs in CASES:
            rows.append(bench_case(robot, case, full, kwargs, args.calls, args.repeats))
    print(
        f"{time.strftime('%Y-%m-%d')}\n{'robot':10} {'case':12} {'median us':>10} "
        f"{'p99 us':>8} {'numpy us':>10} {'ratio':>7} {'pairs':>6} {'active':>6}"
    )
    for r in rows:
        print(
            f"{r['robot']:10} {r['case']:12} {r['median']:10.2f} {r['p99']:8.2f} "
            f"{r['numpy']:10.0f} {r['numpy'] / r['median']:7.0f} {r['pairs']:6d} {r['active']:6d}"
        )
    if not args.no_cold:
        c = cold_start()
        print(
            f"cold start of `redundancy run` (fig3_13abc): first {c['first']:.1f} s, "
            f"later {c['later']:.2f} s"
        )


if __name__ == "__main__":
    main()
