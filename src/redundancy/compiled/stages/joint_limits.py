"""Stage: joint-limit avoidance as an additional task (Sec. 3.3.3), soft.

Inside a buffer zone of width beta at either limit, joint i gets the row e_i^T with the
reference rate K depth (back to the zone's edge) and weight w smoothstep(|depth| / beta).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .. import layout as L
from .common import smoothstep


@nb.njit(cache=True)
def joint_limit_rows(q, prm, blk, A, b, crit, nact):
    """Add the active joint-limit rows to A, b; log them in ``crit`` from row ``nact``.
    Returns the new ``nact`` and the number of rows added."""
    n = q.shape[0]
    njl = 0
    jk = prm[L.P_JK]
    for i in range(n):
        wj = blk[L.B_JW * n + i]
        if wj <= 0.0:
            continue
        beta = blk[L.B_JBETA * n + i]
        lo = blk[L.B_JLO * n + i]
        hi = blk[L.B_JHI * n + i]
        qi = q[i]
        if qi < lo + beta:
            depth = lo + beta - qi
        elif qi > hi - beta:
            depth = hi - beta - qi  # negative: push down
        else:
            continue
        w = wj * smoothstep(abs(depth) / beta)
        if w <= 0.0:
            continue
        A[i, i] += w
        b[i] += w * jk * depth
        crit[nact, 0] = L.C_JL
        crit[nact, 1] = i
        crit[nact, 2] = -1
        crit[nact, 3] = depth
        crit[nact, 4] = w
        crit[nact, 5] = qi
        for k in range(6, L.CRIT):
            crit[nact, k] = np.nan
        nact += 1
        njl += 1
    return nact, njl
