"""Stage: strict priorities, the levels below the first solved in the freedom the levels
above leave (ours; the lexicographic scheme of TSID, mc_rtc and daqp's hierarchical mode).

Level 0 is the book's solve (WDLS, eq. 3.3.7) or the QP under the hard limits, with the
damping W_v, giving x_0. With S_l = sum_{j<l} J_j^T W_j J_j the stacked tasks of the levels
above (damping excluded), every q_dot that keeps their task rates J_j q_dot = J_j x_{l-1}
is x_{l-1} + N z, N an orthonormal basis of the null space of S_l (pivoted Cholesky, which
stops at the first pivot below P_NULLTOL times the largest diagonal entry, then modified
Gram-Schmidt: :func:`redundancy.compiled.linalg.psd_null_basis`, a tenth of the cost of a
Jacobi eigensolver at n = 7). Level l then solves

    minimise  1/2 z^T N^T (A_l + W_v) N z + z^T N^T ((A_l + W_v) x_{l-1} - b_l)

unconstrained (WDLS: the classic null-space projection, by Cholesky) or (QP) subject to
the same hard limits written in z: lo - x <= N z <= hi - x and C N z >= c_lo - C x, where a
collision row relaxed by the first level keeps its relaxation, and no bound asks more than
z = 0 meets, widened by EPS = 1e-12 (a limit active at level 0 leaves the bound of its row at
exactly 0, where the dual active-set test, relative to |bound|, would count a 1e-17 rounding
as a violation). A lower
level can never change a higher level's task rates, hence its residual. When no freedom is
left (N empty) or a reduced QP fails, the levels from there on are not solved
(``diag[D_LSOLVED]`` says how many were). Nothing here allocates.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .. import layout as L
from ..linalg import cholesky_solve, psd_null_basis
from ..qp import solve_qp
from ..views import view2

EPS = 1e-12  # rad/s, m/s: the reduced rows' give at an active limit (see below)


@nb.njit(cache=True)
def task_part(A0, wv, S):
    """S = A0 - diag(W_v): level 0's tasks without the damping (before A0 is factored)."""
    n = A0.shape[0]
    for i in range(n):
        for j in range(n):
            S[i, j] = A0[i, j]
        S[i, i] -= wv[i]


@nb.njit(cache=True)
def lower_levels(As, bs, nlev, wv, x, qp, lo, hi, C, rlo, nr, lim, prm, fws, iws, sc):
    """Solve levels 1 .. nlev - 1 in turn, updating ``x`` (rad/s). ``sc`` starts with S (the
    level-0 task part, from :func:`task_part`). Returns the number of levels solved."""
    n = x.shape[0]
    o = 0
    S = view2(sc[o : o + n * n], n, n)
    o += n * n
    Sv = view2(sc[o : o + n * n], n, n)  # S's copy, factored by the pivoting
    o += n * n
    perm = iws[iws.shape[0] - n :]  # the last n ints: the pivoting's (step.qp_sizes)
    w = sc[o : o + n]
    o += n
    Ax = sc[o : o + n]
    o += n
    N = view2(sc[o : o + n * n], n, n)  # basis in the first r columns
    o += n * n
    z = sc[o : o + n]
    o += n
    g = sc[o : o + n]
    o += n
    mrows = n + nr
    oh = o  # the reduced Hessian (r, r), r <= n
    o += n * n
    Cz = sc[o : o + mrows * n]
    o += mrows * n
    zlo = sc[o : o + mrows]
    o += mrows
    zhi = sc[o : o + mrows]
    o += mrows
    lam = sc[o : o + 2 * n + nr]
    tol = prm[L.P_NULLTOL]
    it = int(prm[L.P_QPITER])
    solved = 1
    for lev in range(1, nlev):
        for i in range(n):
            for j in range(n):
                Sv[i, j] = S[i, j]
        r = psd_null_basis(Sv, tol, N, perm, w)
        if r == 0:
            break
        A = As[lev]
        b = bs[lev]
        for i in range(n):  # (A_l + W_v) x - b_l
            s = wv[i] * x[i] - b[i]
            for j in range(n):
                s += A[i, j] * x[j]
            Ax[i] = s
        Hr = view2(sc[oh : oh + r * r], r, r)
        for a in range(r):  # H = N^T (A_l + W_v) N, g = N^T Ax
            s = 0.0
            for i in range(n):
                s += N[i, a] * Ax[i]
            g[a] = s
            for c in range(a, r):
                s = 0.0
                for i in range(n):
                    ni = N[i, a]
                    if ni == 0.0:
                        continue
                    t = wv[i] * N[i, c]
                    for j in range(n):
                        t += A[i, j] * N[j, c]
                    s += ni * t
                Hr[a, c] = s
                Hr[c, a] = s
        zr = z[:r]
        gr = g[:r]
        if qp:
            Cr = view2(Cz[: mrows * r], mrows, r)
            for i in range(n):  # the joint intervals, in z
                for a in range(r):
                    Cr[i, a] = N[i, a]
                zlo[i] = min(lo[i] - x[i], 0.0) - EPS  # z = 0 stays feasible
                zhi[i] = max(hi[i] - x[i], 0.0) + EPS
            for k in range(nr):  # the collision rows, relaxed as the first level had to
                cx = 0.0
                for j in range(n):
                    cx += C[k, j] * x[j]
                for a in range(r):
                    s = 0.0
                    for j in range(n):
                        s += C[k, j] * N[j, a]
                    Cr[n + k, a] = s
                zlo[n + k] = min(rlo[k] - lim[n + k, 6] - cx, 0.0) - EPS
                zhi[n + k] = np.inf
            lbx = w[:r]  # scratch no longer needed: z is unbounded
            ubx = Ax[:r]
            for a in range(r):
                lbx[a] = -np.inf
                ubx[a] = np.inf
            st = solve_qp(Hr, gr, lbx, ubx, Cr, zlo[:mrows], zhi[:mrows], mrows, zr,
                          lam[: r + mrows], fws, iws, it)  # fmt: skip
            if st != 0:
                break
        else:
            for a in range(r):
                gr[a] = -g[a]
            if not cholesky_solve(Hr, gr, zr):
                break
        for i in range(n):
            s = 0.0
            for a in range(r):
                s += N[i, a] * zr[a]
            x[i] += s
        for i in range(n):
            for j in range(n):
                S[i, j] += A[i, j]
        solved += 1
    return solved
