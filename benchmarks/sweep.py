"""Sweep benchmark: an N-run sweep of the Fig 3.17 scene (W_c x ball speed grid) through
``redundancy sweep`` with the default LocalCluster, 1 worker vs 2 workers.

    python benchmarks/sweep.py [--runs 10000] [--workers 1 2]

Each case is the whole command in a fresh process (Python start, check, plan, numba cache
load, cluster start and stop, the runs, runs.parquet; no plots), timed from outside.
Reports the wall time, its phases (from DIR/sweep.json), the compute of one run (median of
the rows' wall_time) and the scheduling overhead per run:

    overhead/run = (time of the runs phase x workers - sum of the runs' wall_time) / runs

i.e. the worker time not spent inside a run (Dask scheduling, pickling, the chunk's trip,
writing the part). With --runs below 10,000 the 10,000-run time is extrapolated: the fixed
phases as measured plus the runs phase scaled by 10,000 / runs. Numbers go in docs/sweep.md.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

ROOT = Path(__file__).resolve().parents[1]

SWEEP = """
name = "bench_fig3_17"
base = "{base}"
[grid]
"tasks.obstacles.weight" = {{ logspace = [1e-6, 1e-1, {a}] }}
"obstacles[0].motion.velocity" = {{ linspace = [50, 1000, {b}], set = "magnitude" }}
"""


def grid_shape(runs: int) -> tuple[int, int]:
    a = max(1, int(round(math.sqrt(runs))))
    return a, max(1, int(round(runs / a)))


def run_case(sweep: Path, out: Path, workers: int) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
    cmd = [sys.executable, "-m", "redundancy", "sweep", str(sweep), "--out", str(out)]
    cmd += ["--workers", str(workers), "--quiet", "--no-plots"]
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    info = json.loads((out / "sweep.json").read_text())
    t = pq.read_table(out / "runs.parquet", columns=["wall_time", "status"])
    wt = t.column("wall_time").to_numpy()
    assert all(s == "ok" for s in t.column("status").to_pylist())
    runs_s = info["phases_s"]["runs"]
    return {
        "workers": workers,
        "runs": len(wt),
        "wall": wall,
        "phases": info["phases_s"],
        "chunk": info["chunk_size"],
        "compute_median": float(np.median(wt)),
        "compute_sum": float(wt.sum()),
        "overhead_per_run": (runs_s * workers - float(wt.sum())) / len(wt),
        "runs_phase": runs_s,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = ap.parse_args()
    a, b = grid_shape(args.runs)
    base = ROOT / "scenarios" / "fig3_17_w1e-2.toml"
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        sweep = Path(tmp) / "bench.toml"
        sweep.write_text(SWEEP.format(base=base, a=a, b=b))
        for w in args.workers:
            r = run_case(sweep, Path(tmp) / f"out{w}", w)
            results.append(r)
            print(json.dumps(r), flush=True)
    print()
    print(f"date (UTC): {datetime.now(UTC):%Y-%m-%d %H:%M}, load average {os.getloadavg()}")
    print(f"command: python benchmarks/sweep.py --runs {args.runs} --workers", *args.workers)
    print(f"grid {a} x {b} = {a * b} runs of the 401-step Fig 3.17 scene, cores {os.cpu_count()}")
    print()
    print(
        "| workers | runs | wall (s) | start (s) | runs phase (s) | stop+write (s) | "
        "compute/run (ms) | overhead/run (ms) | overhead % | runs/chunk | 10,000 runs (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in results:
        p = r["phases"]
        fixed = r["wall"] - r["runs_phase"]
        start = p["check_and_plan"] + p["warm_client"] + p["start_workers"]
        est = fixed + r["runs_phase"] * 10_000 / r["runs"]
        pct = 100 * r["overhead_per_run"] / r["compute_median"]
        print(
            f"| {r['workers']} | {r['runs']} | {r['wall']:.1f} | {start:.1f} | "
            f"{r['runs_phase']:.1f} | {p['stop_workers']:.1f} | {1e3 * r['compute_median']:.1f} | "
            f"{1e3 * r['overhead_per_run']:.2f} | {pct:.1f} | {r['chunk']} | {est:.0f} |"
        )
    if len(results) >= 2:
        r1, r2 = results[0], results[1]
        print(
            f"\nruns-phase speed-up {r2['workers']} vs {r1['workers']} workers: "
            f"{r1['runs_phase'] / r2['runs_phase']:.2f}x; whole command: "
            f"{r1['wall'] / r2['wall']:.2f}x"
        )


if __name__ == "__main__":
    main()
