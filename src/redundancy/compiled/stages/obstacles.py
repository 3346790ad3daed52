"""Stage: stationary and moving obstacle avoidance (eqs. 3.3.12-3.3.15), soft; and the exact
arm-obstacle distances that the report and the hard collision limit share.

For a body point p_c inside an obstacle's Surface of Influence (signed distance h < 0 to
the SOI primitive, unit normal u from the arm to the obstacle):

    J_c = -u^T J(p_c),   z_r = K_c (-h) - u^T v_obstacle,   weight W_c (or smoothstep)
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .. import layout as L
from ..distance import prim_distance
from ..kinematics import point_row_into
from .common import add_row, capsule_bound, log_crit, smoothstep, store_distance


@nb.njit(cache=True, inline="always")
def obstacle_distances(W, obst, prm, dres, odist):
    """Smallest arm-obstacle distance (m), exact below ``P_DEXACT`` (else the capsule bound);
    every pair closer than the obstacle limit's influence distance gets its exact result
    cached in ``odist[j * o + k]`` (record layout ``[valid, d, pa, pb, n]``)."""
    m = W.shape[0]
    no = obst.shape[0]
    dexact = prm[L.P_DEXACT]
    dlim = prm[L.P_LODI] if prm[L.P_LOON] > 0.0 else -np.inf
    dobs = np.inf
    for k in range(no):
        ob = obst[k]
        for j in range(m):
            rec = odist[j * no + k]
            rec[0] = 0.0
            if ob[L.O_ON] <= 0.0:
                continue
            real = ob[L.O_REAL : L.O_REAL + 8]
            lbr = capsule_bound(W[j], real)
            if lbr < dlim or (lbr < dobs and lbr < dexact):
                dr = prim_distance(W[j], real, dres)
                store_distance(rec, dres)
            else:
                dr = lbr
            if dr < dobs:
                dobs = dr
    return dobs


@nb.njit(cache=True, inline="always")
def obstacle_rows(Z, O, jtype, W, bodies, obst, prm, A, b, r, dres, crit, nact):
    """Add the rows of the body points inside an SOI to A, b (weight 0: measured only).
    Returns the new ``nact`` and the number of rows added."""
    n = Z.shape[0]
    m = W.shape[0]
    no = obst.shape[0]
    ow = prm[L.P_OW]
    if ow <= 0.0:
        return nact, 0
    okg = prm[L.P_OK]
    omode = int(prm[L.P_OMODE])
    nob = 0
    for k in range(no):
        ob = obst[k]
        if ob[L.O_ON] <= 0.0:
            continue
        soi = ob[L.O_SOI : L.O_SOI + 8]
        margin = soi[7] - ob[L.O_REAL + 7]
        for j in range(m):
            if capsule_bound(W[j], soi) >= 0.0:
                continue
            h = prim_distance(W[j], soi, dres)
            if h >= 0.0:
                continue
            u = dres[7:10]
            w = ow * smoothstep(-h / margin) if omode == 1 and margin > 0.0 else ow
            for i in range(n):
                r[i] = 0.0
            point_row_into(Z, O, jtype, int(bodies[j, 0]), dres[1:4], u, 1.0, r)
            zr = -okg * h - (u[0] * ob[L.O_VEL] + u[1] * ob[L.O_VEL + 1] + u[2] * ob[L.O_VEL + 2])
            add_row(A, b, r, w, zr, n)
            log_crit(crit, nact, L.C_OBST, j, k, h, w, dres[1:4], dres[4:7])
            nact += 1
            nob += 1
    return nact, nob
