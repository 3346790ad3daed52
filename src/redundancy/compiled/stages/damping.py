"""Stage: singularity robustness W_v (eq. 3.3.7, Fig. 3.14) and the condition numbers.

Fixed W_v (a diagonal), or a scalar w = clip(c / sigma_min, w_min, w_max) with sigma_min of
[J_P / L; J_O] (L the characteristic length, m), from the eigenvalues of its Gram matrix or
from the Gerschgorin lower bound on them.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .. import layout as L
from ..linalg import gerschgorin_lower, gram_into, sym_eigvals


@nb.njit(cache=True, inline="always")
def damping_into(J, prm, blk, A, S, ev, etmp, diag, wvd):
    """A += W_v (its diagonal also into ``wvd``); diagnostics sigma_min, W_v's largest
    entry and (when asked) cond."""
    n = J.shape[1]
    dmode = int(prm[L.P_DMODE])
    diag[L.D_SMIN] = np.nan
    wv_scalar = 0.0
    if dmode != 0:
        gram_into(J, 6, prm[L.P_LCHAR], S)
        if dmode == 1:
            sym_eigvals(S, ev, etmp)
            lam = ev[0]
        else:
            lam = gerschgorin_lower(S)
        smin = np.sqrt(lam) if lam > 0.0 else 0.0
        diag[L.D_SMIN] = smin
        c = prm[L.P_DGAIN]
        wv_scalar = prm[L.P_DMAX] if smin * prm[L.P_DMAX] <= c else c / smin
        if wv_scalar < prm[L.P_DMIN]:
            wv_scalar = prm[L.P_DMIN]
    wvmax = 0.0
    for i in range(n):
        wv = wv_scalar if dmode != 0 else blk[L.B_WV * n + i]
        A[i, i] += wv
        wvd[i] = wv
        if wv > wvmax:
            wvmax = wv
    diag[L.D_WV] = wvmax
    # condition numbers: the scaled one comes free with the SVD damping's eigenvalues
    diag[L.D_CONDS] = np.nan
    if dmode == 1:
        diag[L.D_CONDS] = np.sqrt(ev[5] / ev[0]) if ev[0] > 0.0 else np.inf
    diag[L.D_COND] = np.nan
    if prm[L.P_COND] > 0.0:
        gram_into(J, 6, 1.0, S)
        sym_eigvals(S, ev, etmp)
        diag[L.D_COND] = np.sqrt(ev[5] / ev[0]) if ev[0] > 0.0 else np.inf
