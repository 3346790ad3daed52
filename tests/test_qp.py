"""The compiled dense QP (Goldfarb-Idnani dual active set) against known optima, KKT
conditions, daqp and quadprog.

Every random problem is built around a known optimum x0: some constraints are made active
at x0 with chosen multipliers and g is set so that x0 satisfies the KKT conditions, so x0
is the unique minimiser (H is SPD) and an oracle independent of any solver. daqp and
quadprog (through qpsolvers) are second and third oracles.

Accuracy bar: 1e-9 of max(1, |x|) in the max norm when cond(H) <= 1e5; above, no solver can
do better than about cond(H) * eps in that norm (the rounding of g alone moves the optimum
by that much; daqp and quadprog show the same spread), so the bar is 1e-14 cond(H). In
H's own norm |v|_H = sqrt(v^T H v) the bar is 1e-9 at every condition number.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tracemalloc

import numba as nb
import numpy as np
import pytest
import qpsolvers

from redundancy.compiled.qp import qp_workspace_size, solve_qp

SIZES = [(7, 10), (7, 30), (20, 40), (40, 80)]


# --------------------------------------------------------------------------- helpers
def solve(H, g, lbx, ubx, C, lb, ub, max_iter=1000, mcap=None):
    """Call the compiled solver with fresh buffers; returns (status, x, lam, n_active)."""
    nv, m = len(g), len(lb)
    mcap = m if mcap is None else mcap
    Cb = np.zeros((mcap, nv))
    Cb[:m] = C
    lbb = np.full(mcap, -7.0)  # junk past m: must be ignored
    ubb = np.full(mcap, -9.0)
    lbb[:m], ubb[:m] = lb, ub
    nf, ni = qp_workspace_size(nv, mcap)
    fws, iws = np.full(nf, np.nan), np.full(ni, -5, np.int64)
    x, lam = np.full(nv, np.nan), np.full(nv + mcap, np.nan)
    H0 = H.copy()
    st = solve_qp(H, g, lbx, ubx, Cb, lbb, ubb, m, x, lam, fws, iws, max_iter)
    assert np.array_equal(H, H0)  # read only
    assert np.all(lam[nv + m :] == 0.0)
    return st, x, lam[: nv + m], int(iws[0])


def random_qp(rng, nv, m, cond=None, scale=1.0, hscale=1.0, weak=0.1):
    """A strictly convex QP whose optimum x0 is known (see the module docstring).

    H = M^T M + eps I with M (k, nv), k random (rank-deficient like J^T W J), eps giving
    cond(H) (log-uniform up to 1e8 unless given); H scaled to lambda_max = hscale. Up to nv
    constraints (bounds or rows, random sides, some equalities) are active at x0, a fraction
    ``weak`` with zero multiplier (degenerate); the others are inactive by 5-100 % of scale,
    two-sided, one-sided or absent.
    """
    k = rng.integers(1, nv + 1)
    M = rng.normal(size=(k, nv))
    Hm = M.T @ M
    lmax = np.linalg.eigvalsh(Hm)[-1]
    cond = 10 ** rng.uniform(0, 8) if cond is None else cond
    H = (Hm + lmax / cond * np.eye(nv)) * (hscale / lmax)
    H = 0.5 * (H + H.T)
    x0 = rng.normal(size=nv) * scale
    C = rng.normal(size=(m, nv))
    N = np.vstack([np.eye(nv), C])
    nc = nv + m
    v = N @ x0
    margin = rng.uniform(0.05, 1.0, (2, nc)) * scale * np.linalg.norm(N, axis=1)
    lo, hi = v - margin[0], v + margin[1]
    kind = rng.integers(0, 4, nc)  # 0, 1 two-sided; 2 lower only; 3 upper only
    lo[kind == 3] = -np.inf
    hi[kind == 2] = np.inf
    lam = np.zeros(nc)
    for i in rng.choice(nc, size=rng.integers(0, nv + 1), replace=False):
        mult = 0.0 if rng.uniform() < weak else rng.uniform(0.01, 1.0) * hscale * scale
        typ = rng.integers(0, 5)
        if typ == 0:  # equality, multiplier of either sign
            lo[i] = hi[i] = v[i]
            lam[i] = rng.choice([-1.0, 1.0]) * mult
        elif typ in (1, 2):  # upper side active
            hi[i] = v[i]
            lam[i] = mult
        else:
            lo[i] = v[i]
            lam[i] = -mult
    g = -H @ x0 - N.T @ lam
    return H, g, lo[:nv], hi[:nv], C, lo[nv:], hi[nv:], x0


def oracle(H, g, lbx, ubx, C, lb, ub, solver="daqp"):
    """The same QP through qpsolvers: rows split into G x <= h and A x = b."""
    nv = len(g)
    eq = lb == ub
    up, dn = ~eq & np.isfinite(ub), ~eq & np.isfinite(lb)
    Gs, hs = [C[up], -C[dn]], [ub[up], -lb[dn]]
    A, b = C[eq], lb[eq]
    kw = {}
    if solver == "quadprog":  # no bounds argument with infinities: make them rows
        I = np.eye(nv)
        beq = lbx == ubx
        fu, fl = np.isfinite(ubx) & ~beq, np.isfinite(lbx) & ~beq
        Gs += [I[fu], -I[fl]]
        hs += [ubx[fu], -lbx[fl]]
        A, b = np.vstack([A, I[beq]]), np.r_[b, lbx[beq]]
    else:
        kw = dict(lb=lbx, ub=ubx, primal_tol=1e-12, dual_tol=1e-12)
    G, h = np.vstack(Gs), np.concatenate(hs)
    G, h = (G, h) if len(h) else (None, None)
    A, b = (A, b) if len(b) else (None, None)
    return qpsolvers.solve_qp(H, g, G, h, A, b, solver=solver, **kw)


def cond(H):
    ev = np.linalg.eigvalsh(H)
    return ev[-1] / ev[0]


def max_err(x, ref):
    return np.abs(x - ref).max() / max(1.0, np.abs(ref).max())


def h_err(H, x, ref):
    e = x - ref
    return np.sqrt(max(e @ H @ e, 0.0)) / max(1.0, np.sqrt(ref @ H @ ref))


def tol_for(H):
    return max(1e-9, 1e-14 * cond(H))


def check_kkt(H, g, lbx, ubx, C, lb, ub, x, lam, tol=1e-9):
    """KKT conditions, no solver involved: stationarity, primal feasibility, dual sign and
    complementarity (a nonzero multiplier only on an active side of the right sign)."""
    nv = len(g)
    N = np.vstack([np.eye(nv), C])
    lo, hi = np.r_[lbx, lb], np.r_[ubx, ub]
    v = N @ x
    res = H @ x + g + N.T @ lam
    scale = np.abs(H) @ np.abs(x) + np.abs(g) + np.abs(N.T) @ np.abs(lam)
    assert np.abs(res).max() <= tol * max(1.0, scale.max()), "stationarity"
    slack_tol = tol * (np.abs(np.where(np.isfinite(lo), lo, 0)) + np.abs(N) @ np.abs(x) + 1.0)
    assert np.all(v >= lo - slack_tol), "lower sides"
    assert np.all(v <= hi + slack_tol), "upper sides"
    big = np.abs(lam) > tol * max(1.0, np.abs(lam).max())
    up, dn = big & (lam > 0), big & (lam < 0)
    assert np.all(np.isfinite(hi[up])) and np.all(np.isfinite(lo[dn])), "dual sign"
    assert np.all(np.abs(hi[up] - v[up]) <= slack_tol[up]), "complementarity (upper)"
    assert np.all(np.abs(v[dn] - lo[dn]) <= slack_tol[dn]), "complementarity (lower)"


# --------------------------------------------------------------------------- random QPs
@pytest.mark.parametrize("nv,m", SIZES)
def test_random_qps_match_known_optimum_daqp_and_kkt(nv, m):
    rng = np.random.default_rng(100 * nv + m)
    daqp_off = 0
    n = 400
    for t in range(n):
        H, g, lbx, ubx, C, lb, ub, x0 = random_qp(rng, nv, m)
        st, x, lam, na = solve(H, g, lbx, ubx, C, lb, ub, mcap=m + t % 3)
        assert st == 0, t
        tol = tol_for(H)
        assert max_err(x, x0) <= tol, (t, max_err(x, x0), cond(H))
        assert h_err(H, x, x0) <= 1e-9, t
        check_kkt(H, g, lbx, ubx, C, lb, ub, x, lam)
        assert na >= np.count_nonzero(lam) and na <= nv
        xd = oracle(H, g, lbx, ubx, C, lb, ub)
        if xd is None or max_err(x, xd) > 2 * tol:  # both within tol of x0: within 2 tol
            # daqp missed (fails or stops early): it must be daqp that is off, not us
            assert xd is None or max_err(xd, x0) > tol, t
            daqp_off += 1
    assert daqp_off <= n // 100


@pytest.mark.parametrize("nv,m", SIZES)
def test_random_qps_match_quadprog(nv, m):
    rng = np.random.default_rng(7 + nv + m)
    for t in range(100):
        H, g, lbx, ubx, C, lb, ub, x0 = random_qp(rng, nv, m, cond=10 ** rng.uniform(0, 5))
        st, x, lam, _ = solve(H, g, lbx, ubx, C, lb, ub)
        assert st == 0
        xq = oracle(H, g, lbx, ubx, C, lb, ub, solver="quadprog")
        assert max_err(x, xq) <= 1e-9, t
        assert max_err(x, x0) <= 1e-9, t


@pytest.mark.parametrize("s", [1e2, 1e5, 1e8])
def test_scaled_weights_give_the_same_solution(s):
    """H entries 1 ... 1e8 (position weights 1e7 / m^2): scaling H and g together leaves the
    optimum unchanged; the solver's tolerances are relative, so it finds it to 1e-9."""
    rng = np.random.default_rng(int(s))
    for t in range(100):
        nv, m = SIZES[t % 4]
        H, g, lbx, ubx, C, lb, ub, x0 = random_qp(rng, nv, m, cond=10 ** rng.uniform(0, 4))
        _, x1, lam1, _ = solve(H, g, lbx, ubx, C, lb, ub)
        st, x, lam, _ = solve(s * H, s * g, lbx, ubx, C, lb, ub)
        assert st == 0
        assert max_err(x, x0) <= 1e-9 and max_err(x, x1) <= 1e-9, t
        assert np.abs(lam - s * lam1).max() <= 1e-8 * s * max(1.0, np.abs(lam1).max()), t
        check_kkt(s * H, s * g, lbx, ubx, C, lb, ub, x, lam)
        # the constraints' scale too: rows and their bounds times 1e3, x in mrad/s
        C3, lb3, ub3 = 1e3 * C, 1e3 * lb, 1e3 * ub
        st, x3, _, _ = solve(s * H, s * g, lbx, ubx, C3, lb3, ub3)
        assert st == 0 and max_err(x3, x0) <= 1e-9, t


def test_control_step_qps():
    """nv = 7, H = J^T W J + damping with position weights 1e7 / m^2 and orientation weights
    1e3 / rad^2, box bounds +-2 rad/s, rows from collision dampers n^T J_c q_dot >= -xi h."""
    rng = np.random.default_rng(5)
    nv = 7
    hits = 0
    for t in range(300):
        J = rng.normal(size=(6, nv)) * np.r_[0.5, 0.5, 0.5, 1, 1, 1][:, None]  # m, rad
        W = np.r_[1e7, 1e7, 1e7, 1e3, 1e3, 1e3]
        lam_d = 10 ** rng.uniform(-2, 1)
        H = J.T @ (W[:, None] * J) + lam_d * np.eye(nv)
        xdot = rng.normal(size=6) * np.r_[0.5, 0.5, 0.5, 1, 1, 1]  # m/s, rad/s
        g = -J.T @ (W * xdot)
        m = rng.integers(0, 11)
        Jc = rng.normal(size=(m, 3, nv)) * 0.5
        n_dir = rng.normal(size=(m, 3))
        n_dir /= np.linalg.norm(n_dir, axis=1)[:, None]
        C = np.einsum("ki,kij->kj", n_dir, Jc)
        lb = -rng.uniform(0.0, 0.5, m)  # -xi (d - d_s) / (d_i - d_s), m/s
        ub = np.full(m, np.inf)
        lbx, ubx = np.full(nv, -2.0), np.full(nv, 2.0)
        st, x, lam, na = solve(H, g, lbx, ubx, C, lb, ub)
        assert st == 0
        check_kkt(H, g, lbx, ubx, C, lb, ub, x, lam)
        hits += na > 0
        xd = oracle(H, g, lbx, ubx, C, lb, ub)
        assert xd is not None and h_err(H, x, xd) <= 1e-9, t
        assert max_err(x, xd) <= tol_for(H), t
    assert hits > 100  # the limits matter in most of these steps


# --------------------------------------------------------------------------- degenerate
def degenerate_variants(rng, nv, m):
    """Problems with the known optimum x0 plus constraints that x0 satisfies, so x0 stays
    the optimum: duplicated rows, parallel rows with other bounds, rows equal to a bound,
    equalities repeated as rows."""
    H, g, lbx, ubx, C, lb, ub, x0 = random_qp(rng, nv, m, cond=10 ** rng.uniform(0, 4))
    N = np.vstack([np.eye(nv), C]) if m else np.eye(nv)
    lo, hi = np.r_[lbx, lb], np.r_[ubx, ub]
    rows, rl, ru = [], [], []
    for i in rng.choice(nv + m, size=min(nv + m, 6), replace=False):
        c = N[i]
        v = c @ x0
        rows += [c, 2.5 * c, -c]  # duplicate, parallel (scaled), opposite
        rl += [lo[i], 2.5 * lo[i], -hi[i]]
        ru += [hi[i], 2.5 * hi[i], -lo[i]]
        rows.append(3.0 * c)  # parallel, other bounds, tight at x0 on the lower side
        rl.append(3.0 * v)
        ru.append(3.0 * v + 1.0)
    j = rng.integers(nv)
    rows.append(np.eye(nv)[j])  # a row equal to a bound
    rl.append(lbx[j])
    ru.append(ubx[j])
    C2 = np.vstack([C] + [np.array(rows)])
    return H, g, lbx, ubx, C2, np.r_[lb, rl], np.r_[ub, ru], x0


@pytest.mark.parametrize("nv,m", [(1, 0), (1, 3), (3, 0), (7, 10), (20, 40)])
def test_redundant_and_parallel_rows(nv, m):
    rng = np.random.default_rng(nv + 11 * m)
    for t in range(150):
        H, g, lbx, ubx, C, lb, ub, x0 = degenerate_variants(rng, nv, m)
        st, x, lam, _ = solve(H, g, lbx, ubx, C, lb, ub)
        assert st == 0, t
        assert max_err(x, x0) <= 1e-9, t
        check_kkt(H, g, lbx, ubx, C, lb, ub, x, lam)


@pytest.mark.parametrize("nv,m", [(1, 0), (1, 2), (7, 0), (7, 10), (40, 80)])
def test_equalities_one_sided_and_empty_sets(nv, m):
    rng = np.random.default_rng(3 * nv + m)
    for t in range(100):
        H, g, lbx, ubx, C, lb, ub, x0 = random_qp(rng, nv, m, cond=10 ** rng.uniform(0, 4))
        # all constraints inactive: the unconstrained optimum
        xu = -np.linalg.solve(H, g)
        big = 10 * (np.abs(xu).max() + 1) * np.abs(C).sum(1)
        st, x, lam, na = solve(H, g, -np.full(nv, np.inf), np.full(nv, np.inf), C, -big, big)
        assert st == 0 and na == 0 and max_err(x, xu) <= 1e-9 and np.all(lam == 0)
        # bounds exactly at the unconstrained optimum (active with zero multiplier)
        st, x, lam, _ = solve(H, g, xu, xu + (t % 2), C[:0], lb[:0], ub[:0])
        assert st == 0 and max_err(x, xu) <= 1e-9
        assert np.abs(lam).max() <= 1e-9 * max(1.0, np.abs(g).max())
        # every constraint one-sided
        one = np.where(rng.uniform(size=nv) < 0.5, np.inf, ubx)
        st, x, lam, _ = solve(H, g, np.where(np.isfinite(one), -np.inf, lbx), one, C, lb, ub)
        assert st == 0
        check_kkt(H, g, np.where(np.isfinite(one), -np.inf, lbx), one, C, lb, ub, x, lam)
        # equality rows through a chosen point
        if m:
            k = min(m, nv)
            lbe = lb.copy()
            ube = ub.copy()
            lbe[:k] = ube[:k] = C[:k] @ x0
            st, x, lam, _ = solve(H, g, lbx, ubx, C, lbe, ube)
            assert st == 0
            check_kkt(H, g, lbx, ubx, C, lbe, ube, x, lam)
            xd = oracle(H, g, lbx, ubx, C, lbe, ube)  # quadprog refuses dependent equalities
            assert max_err(x, xd) <= 1e-9, t


def test_nv1_closed_form():
    for h, g, lo, hi in [(2.0, -4.0, -1.0, 1.0), (2.0, 4.0, -1.0, 1.0), (3.0, 0.3, -1, 1)]:
        st, x, lam, na = solve(
            np.array([[h]]),
            np.array([g]),
            np.array([lo]),
            np.array([hi]),
            np.zeros((0, 1)),
            np.zeros(0),
            np.zeros(0),
        )
        xs = np.clip(-g / h, lo, hi)
        assert st == 0 and abs(x[0] - xs) <= 1e-15
        assert abs(lam[0] - (-(h * xs + g))) <= 1e-14  # h x + g + lam = 0


# --------------------------------------------------------------------------- infeasible
def infeasible_cases():
    nv = 7
    I, one = np.eye(nv), np.ones((1, nv))
    inf = np.inf
    box = (-np.ones(nv), np.ones(nv))
    yield box[0], box[1], one, [10.0], [inf]  # sum x >= 10 in the unit box
    yield box[0], box[1], np.vstack([one, one]), [1.0, -inf], [inf, 0.0]  # rows contradict
    yield box[0], box[1], np.vstack([one, 2 * one]), [1.0, -inf], [inf, 1.0]  # parallel
    yield box[0], box[1], I[:1], [2.0], [3.0]  # a row equal to a bound, beyond it
    yield np.r_[1.0, box[0][1:]], np.r_[0.0, box[1][1:]], one[:0], [], []  # lbx > ubx
    yield box[0], box[1], one, [1.0], [0.0]  # lb > ub
    yield -np.full(nv, inf), np.full(nv, inf), np.vstack([one, one]), [1.0, 2.0], [1.0, 2.0]
    yield box[0], box[1], np.vstack([I[:3], one]), [1, 1, 1, 7.5], [1, 1, 1, inf]  # equalities


def test_infeasible_problems_return_1_without_nan():
    rng = np.random.default_rng(9)
    for lbx, ubx, C, lb, ub in infeasible_cases():
        for _ in range(20):
            M = rng.normal(size=(7, 7))
            H = M.T @ M + 0.1 * np.eye(7)
            g = rng.normal(size=7) * 10
            st, x, lam, _ = solve(
                H,
                g,
                lbx,
                ubx,
                np.asarray(C, float),
                np.asarray(lb, float),
                np.asarray(ub, float),
                max_iter=200,
            )
            assert st == 1
            assert np.all(np.isfinite(x)) and np.all(np.isfinite(lam))


def test_random_infeasible_rows():
    """More independent rows pinned as equalities than variables: generically infeasible."""
    rng = np.random.default_rng(10)
    for t in range(200):
        nv = rng.integers(1, 15)
        m = nv + 1 + rng.integers(0, 5)
        H, g, lbx, ubx, _, _, _, _ = random_qp(rng, nv, 0, cond=10 ** rng.uniform(0, 4))
        C = rng.normal(size=(m, nv))
        v = rng.normal(size=m) * 3
        st, x, lam, _ = solve(H, g, lbx, ubx, C, v, v, max_iter=10 * (nv + m))
        assert st == 1, t
        assert np.all(np.isfinite(x))


# --------------------------------------------------------------------------- statuses
def test_max_iter_returns_2_with_active_constraints_satisfied():
    rng = np.random.default_rng(12)
    seen = 0
    for _ in range(50):
        H, g, lbx, ubx, C, lb, ub, x0 = random_qp(rng, 20, 40, cond=1e3, weak=0.0)
        st, x, lam, na = solve(H, g, lbx, ubx, C, lb, ub, max_iter=3)
        if st == 0:
            continue
        seen += 1
        assert st == 2 and np.all(np.isfinite(x))
        N = np.vstack([np.eye(20), C])
        v = N @ x
        lo, hi = np.r_[lbx, lb], np.r_[ubx, ub]
        on = lam != 0
        side = np.where(lam[on] > 0, hi[on], lo[on])
        assert np.abs(v[on] - side).max(initial=0) <= 1e-9 * (1 + np.abs(side).max(initial=0))
    assert seen > 10


def test_not_positive_definite_and_bad_input():
    nv, m = 4, 2
    H, g = np.eye(nv), np.ones(nv)
    lbx, ubx = -np.ones(nv), np.ones(nv)
    C, lb, ub = np.ones((m, nv)), -np.ones(m), np.ones(m)
    assert solve(np.diag([1.0, 1, 0, 1]), g, lbx, ubx, C, lb, ub)[0] == 3
    assert solve(np.diag([1.0, 1, -1, 1]), g, lbx, ubx, C, lb, ub)[0] == 3
    bad = g.copy()
    bad[1] = np.nan
    assert solve(H, bad, lbx, ubx, C, lb, ub)[0] == 4
    Hn = H.copy()
    Hn[2, 1] = np.inf
    assert solve(Hn, g, lbx, ubx, C, lb, ub)[0] == 4
    lbn = lb.copy()
    lbn[0] = np.nan
    assert solve(H, g, lbx, ubx, C, lbn, ub)[0] == 4
    nf, ni = qp_workspace_size(nv, m)
    x, lam = np.zeros(nv), np.zeros(nv + m)
    f, i = np.zeros(nf), np.zeros(ni, np.int64)
    assert solve_qp(H, g, lbx, ubx, C, lb, ub, m, x, lam, f[:-1], i, 10) == 4
    assert solve_qp(H, g, lbx, ubx, C, lb, ub, m, x, lam, f, i[:-1], 10) == 4
    assert solve_qp(H, g, lbx, ubx, C, lb, ub, m + 1, x, lam, f, i, 10) == 4
    assert solve_qp(H, g[:3], lbx, ubx, C, lb, ub, m, x, lam, f, i, 10) == 4
    assert solve_qp(H, g, lbx, ubx, C, lb, ub, m, x, lam[:-1], f, i, 10) == 4
    assert solve_qp(H, g, lbx, ubx, C, lb, ub, m, x, lam, f, i, 10) == 0


# --------------------------------------------------------------------------- no allocation
@nb.njit(cache=True)
def _solve_many(n, H, g, lbx, ubx, C, lb, ub, m, x, lam, fws, iws):
    st = 0
    for _ in range(n):
        st = solve_qp(H, g, lbx, ubx, C, lb, ub, m, x, lam, fws, iws, 1000)
    return st


def _alloc_problem():
    rng = np.random.default_rng(3)
    H, g, lbx, ubx, C, lb, ub, _ = random_qp(rng, 7, 10, cond=1e3)
    nf, ni = qp_workspace_size(7, 10)
    return (
        H,
        g,
        lbx,
        ubx,
        C,
        lb,
        ub,
        10,
        np.zeros(7),
        np.zeros(17),
        np.zeros(nf),
        np.zeros(ni, np.int64),
    )


def test_solve_qp_allocates_nothing():
    args = _alloc_problem()
    assert _solve_many(10, *args) == 0
    assert args[-1][0] > 0  # some constraints active: the add/drop paths run
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for _ in range(200):
        _solve_many(50, *args)
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    grown = sum(s.size_diff for s in after.compare_to(before, "filename") if s.size_diff > 0)
    assert grown < 4096, f"{grown} bytes allocated over 10000 solves"


def test_solve_qp_makes_no_numba_allocation():
    """tracemalloc cannot see numba's own allocator: count its allocations (NRT stats)."""
    code = (
        "from numba.core.runtime import rtsys\n"
        "from test_qp import _solve_many, _alloc_problem\n"
        "a = _alloc_problem()\n"
        "_solve_many(1, *a)\n"
        "s0 = rtsys.get_allocation_stats()\n"
        "_solve_many(1, *a)\n"
        "s1 = rtsys.get_allocation_stats()\n"
        "_solve_many(1000, *a)\n"
        "s2 = rtsys.get_allocation_stats()\n"
        "print(s2.alloc - 2 * s1.alloc + s0.alloc, s2.mi_alloc - 2 * s1.mi_alloc + s0.mi_alloc)\n"
    )  # a call from Python makes one meminfo per array argument: 1000 solves, no more
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(
        os.environ,
        NUMBA_NRT_STATS="1",
        PYTHONPATH=os.pathsep.join([os.path.join(root, "src"), os.path.join(root, "tests")]),
    )
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=root, capture_output=True, text=True, check=True
    ).stdout.split()
    assert out == ["0", "0"], out


# --------------------------------------------------------------------------- numpy twin
def test_compiled_equals_the_numpy_reference():
    """The same algorithm in plain numpy (redundancy.reference.qp): same x, the same active
    set and multipliers where they are unique (no weakly active constraint), same statuses."""
    from redundancy.reference.qp import solve_qp as solve_ref

    rng = np.random.default_rng(21)
    for nv, m in [(1, 0), (1, 3), *SIZES]:
        for t in range(40):
            weak = 0.0 if t % 2 else 0.1
            H, g, lbx, ubx, C, lb, ub, _ = random_qp(
                rng, nv, m, cond=10 ** rng.uniform(0, 4), weak=weak
            )
            st, x, lam, na = solve(H, g, lbx, ubx, C, lb, ub)
            st_r, x_r, lam_r, na_r = solve_ref(H, g, lbx, ubx, C, lb, ub)
            assert st == st_r == 0
            assert max_err(x, x_r) <= 1e-11, (nv, m, t)
            if weak == 0.0:
                assert na == na_r
                assert np.abs(lam - lam_r).max() <= 1e-11 * max(1.0, np.abs(lam).max())
    for lbx, ubx, C, lb, ub in infeasible_cases():
        M = rng.normal(size=(7, 7))
        H, g = M.T @ M + 0.1 * np.eye(7), rng.normal(size=7)
        args = (
            H,
            g,
            lbx,
            ubx,
            np.reshape(C, (-1, 7)),
            np.asarray(lb, float),
            np.asarray(ub, float),
        )
        assert solve(*args)[0] == solve_ref(*args)[0] == 1
