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
def bounding_sphere(a):
    """(cx, cy, cz, R) of a packed row ``a``: the sphere about its segment's midpoint that
    encloses the capsule on the same segment and radius, hence the primitive itself (a flat
    cylinder lies inside that capsule). |c_a - c_b| - R_a - R_b is a lower bound of the
    distance of two rows (tests/test_cull.py)."""
    if a[0] == 0.0:
        return a[1], a[2], a[3], a[7]
    dx, dy, dz = a[4] - a[1], a[5] - a[2], a[6] - a[3]
    h = 0.5 * np.sqrt(dx * dx + dy * dy + dz * dz)
    return 0.5 * (a[1] + a[4]), 0.5 * (a[2] + a[5]), 0.5 * (a[3] + a[6]), h + a[7]


@nb.njit(cache=True, inline="always")
def soi_is_inflated(ob):
    """True when obstacle row ``ob``'s SOI is its real primitive with a larger radius and
    both are spheres or capsules: the SOI is then the real primitive grown by the margin in
    every direction (a Minkowski sum with a ball), so against a sphere or capsule body the
    SOI's signed distance is the real one minus the margin, with the same normal and body
    point (``compiled.distance._swept_pair``)."""
    kind = ob[L.O_REAL]
    if kind != ob[L.O_SOI] or not (kind == 0.0 or kind == 1.0):
        return False
    if not ob[L.O_SOI + 7] > ob[L.O_REAL + 7]:
        return False
    for i in range(1, 7):
        if ob[L.O_SOI + i] != ob[L.O_REAL + i]:
            return False
    return True


@nb.njit(cache=True, inline="always")
def reuses_real(ob_inflated, body):
    """The soft row of this body and obstacle reads the cached real distance (see
    :func:`soi_is_inflated`): a sphere or capsule body (or a cylinder of radius 0)."""
    return ob_inflated and (body[0] != 2.0 or body[7] == 0.0)


@nb.njit(cache=True, inline="always")
def obstacle_distances(W, obst, prm, dres, odist):
    """Smallest arm-obstacle distance (m), exact below ``P_DEXACT`` (else the capsule bound);
    every pair closer than the obstacle limit's influence distance -- and, for the soft task,
    than the SOI margin when the SOI is the obstacle inflated (:func:`soi_is_inflated`) --
    gets its exact result cached in ``odist[j * o + k]`` (record layout
    ``[valid, d, pa, pb, n]``).

    Broad phase: a first pass writes each pair's bounding-sphere data (squared centre
    distance, sum of radii) into its record; a pair whose sphere bound is at least the
    distance it must be exact below and at least the running minimum is skipped. Its
    capsule bound and exact distance are no smaller than that bound, so skipping it
    changes neither the minimum nor any record (tests/test_cull.py compares with the
    unculled loop)."""
    m = W.shape[0]
    no = obst.shape[0]
    dexact = prm[L.P_DEXACT]
    dlim = prm[L.P_LODI] if prm[L.P_LOON] > 0.0 else -np.inf
    soft = prm[L.P_OON] > 0.0 and prm[L.P_OW] > 0.0
    for j in range(m):
        ax, ay, az, ra = bounding_sphere(W[j])
        for k in range(no):
            bx, by, bz, rb = bounding_sphere(obst[k, L.O_REAL : L.O_REAL + 8])
            rec = odist[j * no + k]
            rec[0] = 0.0
            rec[1] = (ax - bx) * (ax - bx) + (ay - by) * (ay - by) + (az - bz) * (az - bz)
            rec[2] = ra + rb
    dobs = np.inf
    for k in range(no):
        ob = obst[k]
        if ob[L.O_ON] <= 0.0:
            continue
        real = ob[L.O_REAL : L.O_REAL + 8]
        infl = soft and soi_is_inflated(ob)
        margin = ob[L.O_SOI + 7] - ob[L.O_REAL + 7]
        for j in range(m):
            rec = odist[j * no + k]
            need = dlim
            if reuses_real(infl, W[j]) and margin + 1e-9 > need:
                need = margin + 1e-9
            s = max(need, dobs) + rec[2]  # skip when |c_a - c_b| - R >= max(need, dobs)
            if s <= 0.0 or rec[1] >= s * s:
                continue
            lbr = capsule_bound(W[j], real)
            if lbr < need or (lbr < dobs and lbr < dexact):
                dr = prim_distance(W[j], real, dres)
                store_distance(rec, dres)
            else:
                dr = lbr
            if dr < dobs:
                dobs = dr
    return dobs


@nb.njit(cache=True, inline="always")
def obstacle_rows(Z, O, jtype, W, bodies, obst, prm, A, b, r, dres, crit, nact, odist):
    """Add the rows of the body points inside an SOI to A, b (weight 0: measured only).
    Reads the distances :func:`obstacle_distances` cached in ``odist`` where the SOI is the
    obstacle inflated. Returns the new ``nact`` and the number of rows added."""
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
        infl = soi_is_inflated(ob)
        for j in range(m):
            if reuses_real(infl, W[j]):
                # the SOI distance is the cached real one minus the margin (no record: the
                # pair is farther than the margin, obstacle_distances made sure of it)
                rec = odist[j * no + k]
                if rec[0] <= 0.0:
                    continue
                h = rec[1] - margin
                if h >= 0.0:
                    continue
                for i in range(3):
                    dres[1 + i] = rec[2 + i]
                    dres[7 + i] = rec[8 + i]
                    dres[4 + i] = rec[5 + i] - margin * rec[8 + i]
            else:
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
