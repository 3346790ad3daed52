"""Stage: self-collision avoidance between pairs of the arm's own bodies (Sec. 3.3.4), soft;
and the exact self distances that the report and the hard self-collision limit share.

For a pair closer than the influence distance d_m (critical points p_a, p_b, unit normal u
from a to b):  J_c = u^T (J(p_b) - J(p_a)) = d(d)/dq,  z_r = K_s (d_m - d).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .. import layout as L
from ..distance import bound_distance, prim_distance
from ..kinematics import point_row_into
from .common import add_row, capsule_bound, log_crit, smoothstep, store_distance


@nb.njit(cache=True, inline="always")
def self_distances(W, pairs, prm, lbs, dres, sdist):
    """Smallest self distance (m) among the pairs, exact below ``P_DEXACT``; each pair closer
    than the soft task's margin or the hard limit's influence distance gets its exact result
    cached in ``sdist[p]``.

    Bounds first: the pair with the smallest bounding-sphere bound is solved first, so that
    the running minimum prunes most exact queries (the result stays exact); the capsule
    bound, tight, decides whether the exact query is needed."""
    npair = pairs.shape[0]
    dexact = prm[L.P_DEXACT]
    need = prm[L.P_SMARGIN] if prm[L.P_SON] > 0.0 else 0.0
    if prm[L.P_LSON] > 0.0 and prm[L.P_LSDI] > need:
        need = prm[L.P_LSDI]
    dself = np.inf
    pbest = -1
    for p in range(npair):
        sdist[p, 0] = 0.0
        lbs[p] = bound_distance(W[pairs[p, 0]], W[pairs[p, 1]])
        if pbest < 0 or lbs[p] < lbs[pbest]:
            pbest = p
    for pp in range(npair):
        p = pbest if pp == 0 else (pp - 1 if pp - 1 < pbest else pp)
        if lbs[p] >= dself and lbs[p] >= need and lbs[p] >= 0.0:
            continue  # (the sphere bound only holds when it is >= 0)
        lb = capsule_bound(W[pairs[p, 0]], W[pairs[p, 1]])
        if lb >= dself and lb >= need:
            continue
        if lb >= need and lb >= dexact:
            dself = lb  # far from contact: the capsule bound stands for the distance
            continue
        d = prim_distance(W[pairs[p, 0]], W[pairs[p, 1]], dres)
        store_distance(sdist[p], dres)
        if d < dself:
            dself = d
    return dself


@nb.njit(cache=True)
def self_rows(Z, O, jtype, bodies, pairs, prm, sdist, A, b, r, crit, nact):
    """Add the rows of the pairs closer than the margin to A, b. Returns the new ``nact``
    and the number of rows added."""
    n = Z.shape[0]
    smargin = prm[L.P_SMARGIN]
    sw = prm[L.P_SW]
    skg = prm[L.P_SK]
    smode = int(prm[L.P_SMODE])
    nse = 0
    for p in range(pairs.shape[0]):
        rec = sdist[p]
        if rec[0] <= 0.0 or rec[1] >= smargin:
            continue
        ia = pairs[p, 0]
        ib = pairs[p, 1]
        depth = smargin - rec[1]
        w = sw * smoothstep(depth / smargin) if smode == 1 else sw
        u = rec[8:11]
        for i in range(n):
            r[i] = 0.0
        point_row_into(Z, O, jtype, int(bodies[ia, 0]), rec[2:5], u, 1.0, r)
        point_row_into(Z, O, jtype, int(bodies[ib, 0]), rec[5:8], u, -1.0, r)
        add_row(A, b, r, w, skg * depth, n)
        log_crit(crit, nact, L.C_SELF, ia, ib, rec[1], w, rec[2:5], rec[5:8])
        nact += 1
        nse += 1
    return nact, nse
