"""Benchmark: the compiled dense QP (redundancy.compiled.qp) vs daqp's Python API.

    python benchmarks/bench_qp.py [--problems 50] [--repeats 20]

For each size (nv, m) the same seeded random strictly convex QPs (H = M^T M + eps I with
cond(H) log-uniform in 1 ... 1e4; box bounds and two-sided rows, with about nv/2 of them
made active at a chosen point) go through ``solve_qp`` called ``repeats`` times from a numba
loop (time per solve), through ``daqp.solve`` called ``repeats`` times from Python (time
per call, and daqp's own C-side setup + solve time from its ``info``), and through daqp's C
entry point ``daqp_quadprog`` called from a numba loop (ctypes pointer into the daqp
extension module; the DAQPProblem/DAQPResult structs are laid out by hand, x86_64, daqp
0.9-0.11 headers; the solution is checked equal to ``daqp.solve``'s). Each time is the
fastest of 20 blocks of ``repeats`` calls (daqp's info: its fastest call); printed are
medians over problems in microseconds, the ratios to ours, and the median iteration counts.
"""

from __future__ import annotations

import argparse
import ctypes
import time

import daqp
import numba as nb
import numpy as np

from redundancy.compiled.qp import qp_workspace_size, solve_qp

SIZES = [(7, 10), (7, 30), (20, 40), (30, 60), (40, 80)]


def random_problem(rng: np.random.Generator, nv: int, m: int):
    """(H, g, lbx, ubx, C, lb, ub) with about nv/2 constraints active at the optimum."""
    M = rng.normal(size=(nv, nv))
    Hm = M.T @ M
    lmax = np.linalg.eigvalsh(Hm)[-1]
    H = Hm + lmax * 10 ** -rng.uniform(0, 4) * np.eye(nv)
    x0 = rng.normal(size=nv)
    C = rng.normal(size=(m, nv))
    N = np.vstack([np.eye(nv), C])
    v = N @ x0
    lo = v - rng.uniform(0.05, 1.0, nv + m)
    hi = v + rng.uniform(0.05, 1.0, nv + m)
    lam = np.zeros(nv + m)
    for i in rng.choice(nv + m, size=nv // 2 + 1, replace=False):
        if rng.uniform() < 0.5:
            hi[i], lam[i] = v[i], rng.uniform(0.1, 1.0)
        else:
            lo[i], lam[i] = v[i], -rng.uniform(0.1, 1.0)
    g = -H @ x0 - N.T @ lam
    return H, g, lo[:nv], hi[:nv], C, lo[nv:], hi[nv:]


def best_of(fn, blocks: int = 20) -> float:
    """Fastest of ``blocks`` timed runs of fn (s): the machine is shared, preemption only
    ever adds time."""
    times = []
    for _ in range(blocks):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


@nb.njit(cache=True)
def solve_many(n, H, g, lbx, ubx, C, lb, ub, m, x, lam, fws, iws):
    st = 0
    for _ in range(n):
        st = solve_qp(H, g, lbx, ubx, C, lb, ub, m, x, lam, fws, iws, 1000)
    return st


def time_ours(prob, repeats: int) -> tuple[float, int, np.ndarray]:
    H, g, lbx, ubx, C, lb, ub = prob
    nv, m = len(g), len(lb)
    nf, ni = qp_workspace_size(nv, m)
    x, lam = np.zeros(nv), np.zeros(nv + m)
    fws, iws = np.zeros(nf), np.zeros(ni, np.int64)
    args = (H, g, lbx, ubx, C, lb, ub, m, x, lam, fws, iws)
    assert solve_many(1, *args) == 0
    dt = best_of(lambda: solve_many(repeats, *args)) / repeats
    return dt, int(iws[1]), x.copy()


_daqp_quadprog = ctypes.CDLL(daqp.__file__).daqp_quadprog
_daqp_quadprog.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
_daqp_quadprog.restype = None


@nb.njit(cache=False)
def daqp_c_many(n, nv, m, H, f, A, bu, bl, sense, x, lam, prob, res):
    """Call daqp_quadprog(res, prob, NULL settings) n times; returns its exitflag."""
    # DAQPProblem: int n, m, ms; H*, f*, A*, bupper*, blower*, sense*, break_points*, int nh,
    # int problem_type (10 words); DAQPResult: x*, lam*, fval, soft_slack, int exitflag, ...
    prob[0] = nv | ((nv + m) << 32)
    prob[1] = nv
    prob[2] = H.ctypes.data
    prob[3] = f.ctypes.data
    prob[4] = A.ctypes.data
    prob[5] = bu.ctypes.data
    prob[6] = bl.ctypes.data
    prob[7] = sense.ctypes.data
    prob[8] = 0
    prob[9] = 0
    res[0] = x.ctypes.data
    res[1] = lam.ctypes.data
    for _ in range(n):
        _daqp_quadprog(res.ctypes.data, prob.ctypes.data, 0)
    return res[4] & 0xFFFFFFFF


def time_daqp_c(prob, repeats: int, x_ref: np.ndarray) -> float:
    H, g, lbx, ubx, C, lb, ub = prob
    nv, m = len(g), len(lb)
    bu, bl = np.r_[ubx, ub], np.r_[lbx, lb]
    sense = np.zeros(nv + m, np.int32)
    x, lam = np.zeros(nv), np.zeros(nv + m)
    P, R = np.zeros(10, np.int64), np.zeros(8, np.int64)
    args = (nv, m, H.copy(), g.copy(), np.ascontiguousarray(C), bu, bl, sense, x, lam, P, R)
    assert daqp_c_many(1, *args) == 1
    assert np.array_equal(x, x_ref)  # the same solver as daqp.solve: the structs are right
    return best_of(lambda: daqp_c_many(repeats, *args)) / repeats


def time_daqp(prob, repeats: int) -> tuple[float, float, int, np.ndarray]:
    H, g, lbx, ubx, C, lb, ub = prob
    bu, bl = np.r_[ubx, ub], np.r_[lbx, lb]
    sense = np.zeros(len(bu), dtype=np.intc)
    x, _, flag, info = daqp.solve(H, g, C, bu, bl, sense)
    assert flag == 1
    c_times = []

    def run():
        for _ in range(repeats):
            _, _, _, info = daqp.solve(H, g, C, bu, bl, sense)
            c_times.append(info["setup_time"] + info["solve_time"])

    dt = best_of(run) / repeats
    return dt, min(c_times), int(info["iterations"]), x


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", type=int, default=50)
    ap.add_argument("--repeats", type=int, default=20)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    print(
        f"{'nv':>3} {'m':>3} | {'ours us':>8} {'iters':>5} | {'daqp py us':>10} "
        f"{'daqp info':>9} {'numba->C':>8} {'iters':>5} | {'py/ours':>7} {'C/ours':>6} | max |dx|"
    )
    for nv, m in SIZES:
        rows = []
        for _ in range(args.problems):
            prob = random_problem(rng, nv, m)
            t_o, it_o, x_o = time_ours(prob, args.repeats)
            t_d, t_c, it_d, x_d = time_daqp(prob, args.repeats)
            t_n = time_daqp_c(prob, args.repeats, x_d)
            rows.append((t_o, it_o, t_d, t_c, t_n, it_d, np.abs(x_o - x_d).max()))
        a = np.array(rows)
        med = np.median(a, axis=0)
        print(
            f"{nv:3d} {m:3d} | {1e6 * med[0]:8.2f} {med[1]:5.0f} | {1e6 * med[2]:10.2f} "
            f"{1e6 * med[3]:9.2f} {1e6 * med[4]:8.2f} {med[5]:5.0f} | {med[2] / med[0]:7.1f} "
            f"{med[4] / med[0]:6.1f} | {a[:, 6].max():.1e}"
        )


if __name__ == "__main__":
    main()
