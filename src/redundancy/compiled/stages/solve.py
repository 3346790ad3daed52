"""Stage: the solve. WDLS (the book, eq. 3.3.7): A q_dot = b by Cholesky, optionally scaled
down uniformly to the joint speed limits. QP (ours): the same objective

    minimise  1/2 q_dot^T A q_dot - b^T q_dot   s.t.  lo <= q_dot <= hi,  C q_dot >= c_lo

(A, b exactly as WDLS builds them, so both modes trade the tasks alike), by the dense dual
active-set solver of :mod:`redundancy.compiled.qp`. When the rows conflict with each other or
with the joint intervals, the QP is solved again with one slack s_r >= 0 per row,
C_r q_dot + s_r >= c_lo,r, at the cost 1/2 rho s^T s, rho = P_RHO max_i A_ii: each row gives
up as little as it can, and the slacks are reported.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .. import layout as L
from ..linalg import cholesky_solve
from ..qp import solve_qp
from ..views import view2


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
        relax = max(relax, _relaxed(A, b, lo, hi, C, rlo, nr, x, lam, qws, lim, prm, fws, iws, it))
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
def _relaxed(A, b, lo, hi, C, rlo, nr, x, lam, qws, lim, prm, fws, iws, it):
    """Re-solve with one slack per row; x gets q_dot. Returns the largest slack (m/s)."""
    n = b.shape[0]
    nv = n + nr
    o = 0
    H = view2(qws[o : o + nv * nv], nv, nv)
    o += nv * nv
    g = qws[o : o + nv]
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
    amax = 0.0
    for i in range(n):
        if A[i, i] > amax:
            amax = A[i, i]
    rho = prm[L.P_RHO] * max(amax, 1.0)
    for i in range(nv):
        g[i] = -b[i] if i < n else 0.0
        lbx[i] = lo[i] if i < n else 0.0
        ubx[i] = hi[i] if i < n else np.inf
        for j in range(nv):
            if i < n and j < n:
                H[i, j] = A[i, j]
            else:
                H[i, j] = rho if i == j else 0.0
    for r in range(nr):
        for j in range(nv):
            C2[r, j] = C[r, j] if j < n else (1.0 if j - n == r else 0.0)
        lo2[r] = rlo[r]
        hi2[r] = np.inf
    solve_qp(H, g, lbx, ubx, C2, lo2, hi2, nr, x2, lam2, fws, iws, it)
    smax = 0.0
    for i in range(n):
        x[i] = x2[i]
        lim[i, 7] = lam2[i]
    for r in range(nr):
        s = x2[n + r]
        if s < 0.0:
            s = 0.0
        lim[n + r, 6] = s
        lim[n + r, 7] = lam2[nv + r]
        if s > smax:
            smax = s
    return smax
