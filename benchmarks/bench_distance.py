"""Benchmark: compiled batch distances vs coal (hpp-fcl) called from Python.

    python benchmarks/bench_distance.py [--pairs 2000] [--repeats 15]

For each pair type the same seeded random pairs (metres; about 10-20 % overlapping) go
through :func:`redundancy.compiled.distance.batch_distance` (one call for all pairs, median
of repeats) and through ``coal.distance`` in a Python loop that also sets both transforms
from numpy, as a controller would every step (median of repeats). Prints microseconds per
pair and the ratio (coal time / numba time). coal runs with its default request (GJK tolerance
1e-6) and with GJK tolerance 1e-10, about the accuracy our kernels certify (1e-10 of the pair
size for separated cylinders, rounding for the closed forms).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from redundancy.compiled.distance import batch_distance, prim_distance
from redundancy.geometry import distance, from_packed
from redundancy.reference.kinematics import z_to

KINDS = {0: "sphere", 1: "capsule", 2: "cylinder"}
PAIR_TYPES = [(0, 0), (1, 1), (2, 2), (0, 2), (1, 2)]


def random_row(rng: np.random.Generator, kind: int) -> np.ndarray:
    """Packed primitive: centre in [-1, 1]^3 m, length 0.1-1 m scale, radius 0.05-0.5 m."""
    p0 = rng.uniform(-1.0, 1.0, 3)
    r = rng.uniform(0.05, 0.5)
    if kind == 0:
        return np.r_[0.0, p0, p0, r]
    return np.r_[float(kind), p0, p0 + rng.normal(size=3) * rng.uniform(0.1, 1.0), r]


def coal_setup(coal, rows: np.ndarray):
    """coal geometries (built once) and the (R, t) of each row, as numpy arrays."""
    geoms, poses = [], []
    for row in rows:
        kind, p0, p1, r = int(row[0]), row[1:4], row[4:7], row[7]
        if kind == 0:
            geoms.append(coal.Sphere(r))
            poses.append((np.eye(3), p0.copy()))
            continue
        e = p1 - p0
        length = float(np.linalg.norm(e))
        geoms.append(coal.Capsule(r, length) if kind == 1 else coal.Cylinder(r, length))
        poses.append((z_to(e / length), 0.5 * (p0 + p1)))
    return geoms, poses


def median_time(fn, repeats: int) -> float:
    fn()  # warm up (and compile)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    try:
        import coal
    except ImportError:  # pragma: no cover
        coal = None
        print("coal not installed: numba timings only (pip install coal)")

    n = args.pairs
    pairs = np.c_[np.arange(n), np.arange(n)].astype(np.int64)
    out = np.empty((n, 10))
    print(f"{n} pairs per type, median of {args.repeats} repeats (numba) / "
          f"{max(3, args.repeats // 3)} (coal), microseconds per pair")  # fmt: skip
    head = (f"{'pair':<19}{'overlap':>8}{'numba':>9}{'  sep/ovl':>15}{'coal':>9}{'ratio':>8}"
            f"{'coal-1e-10':>11}{'ratio':>6}")  # fmt: skip
    print(head)
    print("-" * len(head))
    for ka, kb in PAIR_TYPES:
        rng = np.random.default_rng(1000 + 3 * ka + kb)
        a = np.array([random_row(rng, ka) for _ in range(n)])
        b = np.array([random_row(rng, kb) for _ in range(n)])
        t_nb = median_time(lambda a=a, b=b: batch_distance(a, b, pairs, out), args.repeats) / n
        over = out[:, 0] < 0
        split = ""
        if 0 < over.sum() < n:  # separated and overlapping subsets, timed on their own
            sub = []
            for mask in (~over, over):
                p, o = pairs[mask], np.empty((int(mask.sum()), 10))
                t = median_time(lambda a=a, b=b, p=p, o=o: batch_distance(a, b, p, o),
                                args.repeats)  # fmt: skip
                sub.append(t / len(p) * 1e6)
            split = f"{sub[0]:6.3f}/{sub[1]:.3f}"
        line = f"{KINDS[ka] + '-' + KINDS[kb]:<19}{over.mean():>8.1%}{t_nb * 1e6:>9.3f}{split:>15}"
        if coal is not None:
            ga, pa = coal_setup(coal, a)
            gb, pb = coal_setup(coal, b)
            res = coal.DistanceResult()
            ta, tb = coal.Transform3s(), coal.Transform3s()
            tight = coal.DistanceRequest()
            tight.gjk_tolerance = 1e-10  # about our certified accuracy
            tight.gjk_max_iterations = 1000
            for req in (coal.DistanceRequest(), tight):

                def run_coal(ga=ga, gb=gb, pa=pa, pb=pb, req=req, res=res, ta=ta, tb=tb):
                    for i in range(n):
                        ta.setRotation(pa[i][0])
                        ta.setTranslation(pa[i][1])
                        tb.setRotation(pb[i][0])
                        tb.setTranslation(pb[i][1])
                        coal.distance(ga[i], ta, gb[i], tb, req, res)

                t_coal = median_time(run_coal, max(3, args.repeats // 3)) / n
                line += f"{t_coal * 1e6:>9.3f}{t_coal / t_nb:>7.2f}x"
        print(line)

    # per-call costs from Python, for scale
    rng = np.random.default_rng(5)
    ra, rb = random_row(rng, 2), random_row(rng, 0)
    one = np.empty(10)
    sa, sb = from_packed(ra), from_packed(rb)
    k = 20000
    t_kernel = median_time(lambda: [prim_distance(ra, rb, one) for _ in range(k)], 5) / k
    t_api = median_time(lambda: [distance(sa, sb) for _ in range(k)], 5) / k
    print(f"\nfrom Python, one cylinder-sphere pair per call: prim_distance "
          f"{t_kernel * 1e6:.2f} us, geometry.distance {t_api * 1e6:.2f} us")  # fmt: skip


if __name__ == "__main__":
    main()
