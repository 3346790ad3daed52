"""Stage: the solve. WDLS (the book, eq. 3.3.7): A q_dot = b by Cholesky, optionally scaled
down uniformly to the joint speed limits. QP (ours): the same objective

    minimise  1/2 q_dot^T A q_dot - b^T q_dot   s.t.  lo <= q_dot <= hi,  C q_dot >= c_lo

(A, b exactly as WDLS builds them, so both modes trade the tasks alike), by the dense dual
active-set solver of :mod:`redundancy.compiled.qp`. When the rows conflict with each other or
with the joint intervals, the least relaxation comes first and the objective second (a
lexicographic pair of QPs): one slack s_r >= 0 per row, C_r q_dot + s_r >= c_lo,r, the
slacks' sum of squares minimised within the joint intervals (plus EPS_X |q_dot|^2, which
only picks one q_dot among those giving the same slacks); then the step's own QP with each
row relaxed by its slack, C q_dot >= c_lo - s. So each row gives up as little as the joint
intervals allow, however hard the tasks pull, and the slacks are reported. (A single slack
QP with the tasks' objective and a finite slack weight, as before issue 24, let a large
pose error pull a row open by several times what was needed: benchmarks/crossing_scenes.py,
docs/qp.md "When the QP relaxes on a slow obstacle".)
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .. import layout as L
from ..linalg import cholesky_solve
from ..qp import solve_qp
from ..views import view2

EPS_X = 1e-8  # (rad/s)^-2 against the slacks' 1 (m/s)^-2: the least-slack QP's q_dot weight
EPS_ROW = 1e-12  # m/s: a relaxed row's extra give in the second QP (rounding of the first)


@nb.njit(cache=True)
def solve_wdls(A, b, x, prm, blk, diag):
    """x = A^-1 b (A is overwritten by its factor); uniform speed scaling when asked.
    Returns 0, or 1 when A is not positive definite."""
    n = b.shape[0]
    if not cholesky_solve(A, b, x):
        return 1
    vs = 0.0
    if prm[L.P_VLIM] > 0.0:
        for i in range(n):
            ratio = abs(x[i]) / blk[L.B_VMAX * n + i]
            if ratio > vs:
                vs = ratio
        if vs > 1.0:
            for i in range(n):
                x[i] /= vs
    diag[L.D_VSCALE] = vs
    return 0


@nb.njit(cache=True, inline="always")
def solve_limited(A, b, lo, hi, C, rlo, rhi, nr, x, g, lam, qws, lim, prm, diag, fws, iws):
    """The QP with the hard limits; returns 0, or 1 when A is not positive definite.

    ``qws`` is the scratch of the relaxed QP (see :func:`redundancy.compiled.layout.ws_size`);
    ``lim`` gets the relaxation and multiplier of each joint and row."""
    n = b.shape[0]
    it = int(prm[L.P_QPITER])
    for i in range(n):
        g[i] = -b[i]
    st = solve_qp(A, g, lo, hi, C, rlo, rhi, nr, x, lam, fws, iws, it)
    diag[L.D_QP] = 0.0
    if st == 3 or st == 4:
        return 1
    relax = 0.0
    for i in range(n):
        if lim[i, 6] > relax:
            relax = lim[i, 6]
    if st == 1 and nr > 0:
        smax = _relaxed(A, g, lo, hi, C, rlo, rhi, nr, x, lam, qws, lim, fws, iws, it)
        relax = max(relax, smax)
        diag[L.D_QP] = 1.0
    elif st == 2:
        diag[L.D_QP] = 2.0
    else:
        for i in range(n + nr):
            lim[i, 7] = lam[i]
    if relax > 0.0 and diag[L.D_QP] == 0.0:
        diag[L.D_QP] = 1.0
    nlim = 0
    for i in range(n + nr):
        if lim[i, 7] != 0.0:
            nlim += 1
    diag[L.D_RELAX] = relax
    diag[L.D_NLIM] = nlim
    diag[L.D_NROWS] = nr
    return 0


@nb.njit(cache=True, inline="always")
def _relaxed(A, g, lo, hi, C, rlo, rhi, nr, x, lam, qws, lim, fws, iws, it):
    """The least relaxation, then the objective under it; x gets q_dot, ``lim`` each row's
    relaxation (m/s) and every multiplier. Returns the largest relaxation.

    First QP, in (q_dot, s): minimise 1/2 EPS_X |q_dot|^2 + 1/2 |s|^2 s.t. lo <= q_dot <= hi,
    C q_dot + s >= c_lo, s >= 0 (always feasible: the joint intervals are consistent). Second:
    the step's QP (A, g = -b) with C q_dot >= c_lo - s (less EPS_ROW where s > 0); should it
    fail, the first QP's q_dot, which meets those rows, is kept. q_dot is then clipped to the
    joint intervals, which the solvers meet only to their tolerance."""
    n = g.shape[0]
    nv = n + nr
    o = 0
    H = view2(qws[o : o + nv * nv], nv, nv)
    o += nv * nv
    g2 = qws[o : o + nv]
    o += nv
    lbx = qws[o : o + nv]
    o += nv
    ubx = qws[o : o + nv]
    o += nv
    C2 = view2(qws[o : o + nr * nv], nr, nv)
    o += nr * nv
    lo2 = qws[o : o + nr]
    o += nr
    hi2 = qws[o : o + nr]
    o += nr
    x2 = qws[o : o + nv]
    o += nv
    lam2 = qws[o : o + nv + nr]
    for i in range(nv):
        g2[i] = 0.0
        lbx[i] = lo[i] if i < n else 0.0
        ubx[i] = hi[i] if i < n else np.inf
        for j in range(nv):
            H[i, j] = 0.0
        H[i, i] = EPS_X if i < n else 1.0
    for r in range(nr):
        for j in range(nv):
            C2[r, j] = C[r, j] if j < n else (1.0 if j - n == r else 0.0)
        lo2[r] = rlo[r]
        hi2[r] = np.inf
    solve_qp(H, g2, lbx, ubx, C2, lo2, hi2, nr, x2, lam2, fws, iws, it)
    # the rows relaxed by their least slacks (lo2 is free again)
    for r in range(nr):
        s = x2[n + r]
        lo2[r] = rlo[r] - s - EPS_ROW if s > 0.0 else rlo[r]
    st = solve_qp(A, g, lo, hi, C, lo2, rhi, nr, x, lam, fws, iws, it)
    if st != 0:  # keep the first QP's q_dot, which meets the relaxed rows
        for i in range(n):
            x[i] = x2[i]
            lam[i] = lam2[i]
        for r in range(nr):
            lam[n + r] = lam2[nv + r]
    smax = 0.0
    for i in range(n):  # the joint intervals exactly (the solvers meet them to ~1e-11 |x|)
        x[i] = min(max(x[i], lo[i]), hi[i])
        lim[i, 7] = lam[i]
    for r in range(nr):
        give = 0.0
        if x2[n + r] > 0.0:  # what the row gave way at the q_dot taken (m/s)
            cx = 0.0
            for j in range(n):
                cx += C[r, j] * x[j]
            give = max(rlo[r] - cx, 0.0)
        lim[n + r, 6] = give
        lim[n + r, 7] = lam[n + r]
        if give > smax:
            smax = give
    return smax
