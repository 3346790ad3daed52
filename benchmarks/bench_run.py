"""A whole run in one compiled call against the Python loop (issue: 401-step Fig 3.17 run
<= 4 ms after warm-up).

    python benchmarks/bench_run.py [--repeats 15]

For each listed scenario: median wall time of ``simulate`` (compiled chunks, the default)
and of ``simulate(..., compiled=False)`` (the Python loop, the reference), after one
warm-up run each; plus the bare run_chunk call without the Python bookkeeping. Numbers go
in docs/performance.md. Medians over repeats in one process; the machine is shared.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import redundancy as rd
from redundancy.reproduce import scenario_dir
from redundancy.simulation import simulate

NAMES = ["fig3_17_w1e-2", "fig3_17_w1e-5_qp", "fig3_12ab", "panda_moca_w1e4", "sca_on"]


def timed(fn, repeats: int) -> float:
    fn()
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)) * 1e3


def main() -> None:
    rd.wait_compiled()  # time the compiled kernels, never a first run's interpreted ones
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    print(f"{'scenario':20s} {'steps':>6s} {'compiled ms':>12s} {'loop ms':>9s} {'ratio':>6s}"
          f" {'us/step':>8s} {'no diag ms':>10s}")
    for name in NAMES:
        sc = rd.load_scenario(scenario_dir() / f"{name}.toml")
        c = sc.controller
        steps = int(round(sc.duration / sc.dt)) + 1

        def run(compiled, diagnostics=True, c=c, sc=sc):
            c.reset()
            simulate(c, sc.q0, sc.duration, sc.dt, compiled=compiled, diagnostics=diagnostics)

        a = timed(lambda: run(True), args.repeats)
        b = timed(lambda: run(False), max(3, args.repeats // 3))
        nd = timed(lambda: run(True, False), args.repeats)
        print(f"{name:20s} {steps:6d} {a:12.2f} {b:9.2f} {b / a:6.1f} {a * 1e3 / steps:8.1f}"
              f" {nd:10.2f}")


if __name__ == "__main__":
    main()
