"""One configuration-control step, compiled: eqs. (3.3.7)-(3.3.15) in a single call.

    q_dot = A^-1 b
    A = J_P^T W_P J_P + J_O^T W_O J_O + sum_c w_c J_c^T J_c + W_v
    b = J_P^T W_P (v_d + K_P e_P) + J_O^T W_O (omega_d + K_O e_O) + sum_c w_c J_c^T zdot_c

The additional tasks (rows J_c, reference rates zdot_c, weights w_c) are:

* joint-limit avoidance, J_c = e_i^T (Sec. 3.3.3), weight scheduled in the buffer zone;
* obstacle avoidance, J_c = -u^T J(p_c) (eq. 3.3.15), zdot_c = K_c depth - u^T v_obstacle;
* self-collision avoidance, J_c = -u^T (J(p_a) - J(p_b)), zdot_c = K_s depth.

The plain-numpy twin of this kernel is :mod:`redundancy.reference.step` (task objects and
:func:`redundancy.solver.solve`); the tests hold both to 1e-12. Nothing here allocates.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from . import layout as L
from .distance import bound_distance, prim_distance
from .kinematics import axes_origins_into, ee_jacobian_into, frames_into
from .layout import ws_size
from .linalg import cholesky_solve, gerschgorin_lower, gram_into, sym_eigvals
from .pose import SEG, desired_into, orientation_error_into


@nb.njit(cache=True, inline="always")
def smoothstep(x):
    """0 for x <= 0, 1 for x >= 1, 3x^2 - 2x^3 between: a C^1 activation."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * (3.0 - 2.0 * x)


@nb.njit(cache=True, inline="always")
def _clamp01(x):
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


@nb.njit(cache=True)
def capsule_bound(a, b):
    """Lower bound (m) of the distance of packed rows a, b: the distance of the capsules on
    the same axes and radii, which enclose flat cylinders. Exact for sphere and capsule
    pairs; for cylinders a tight bound at the cost of one segment-segment query (Ericson's
    clamped closest points). It repeats the clamping of ``compiled.distance._seg_seg`` in
    scalars because it needs the distance only, not a deterministic witness pair, and runs
    2.5x faster that way (0.04 us), which matters for 70 self pairs per step."""
    d1x, d1y, d1z = a[4] - a[1], a[5] - a[2], a[6] - a[3]
    d2x, d2y, d2z = b[4] - b[1], b[5] - b[2], b[6] - b[3]
    if a[0] == 0.0:  # a sphere is its centre, whatever p1 holds
        d1x, d1y, d1z = 0.0, 0.0, 0.0
    if b[0] == 0.0:
        d2x, d2y, d2z = 0.0, 0.0, 0.0
    rx, ry, rz = a[1] - b[1], a[2] - b[2], a[3] - b[3]
    aa = d1x * d1x + d1y * d1y + d1z * d1z
    ee = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    tiny = 1e-24
    if aa <= tiny and ee <= tiny:
        s = 0.0
        t = 0.0
    elif aa <= tiny:
        s = 0.0
        t = _clamp01(f / ee)
    else:
        c = d1x * rx + d1y * ry + d1z * rz
        if ee <= tiny:
            t = 0.0
            s = _clamp01(-c / aa)
        else:
            bb = d1x * d2x + d1y * d2y + d1z * d2z
            den = aa * ee - bb * bb
            s = _clamp01((bb * f - c * ee) / den) if den > 1e-14 * aa * ee else 0.0
            t = (bb * s + f) / ee
            if t < 0.0:
                t = 0.0
                s = _clamp01(-c / aa)
            elif t > 1.0:
                t = 1.0
                s = _clamp01((bb - c) / aa)
    dx = rx + s * d1x - t * d2x
    dy = ry + s * d1y - t * d2y
    dz = rz + s * d1z - t * d2z
    return np.sqrt(dx * dx + dy * dy + dz * dz) - a[7] - b[7]


@nb.njit(cache=True, inline="always")
def _add_row(A, b, r, w, z, n):
    """A += w r r^T, b += w r z (one scalar additional task)."""
    for i in range(n):
        wi = w * r[i]
        b[i] += wi * z
        for j in range(n):
            A[i, j] += wi * r[j]


@nb.njit(cache=True, inline="always")
def _crit(crit, c, kind, i, j, h, w, pa, pb):
    row = crit[c]
    row[0] = kind
    row[1] = i
    row[2] = j
    row[3] = h
    row[4] = w
    for k in range(3):
        row[5 + k] = pa[k]
        row[8 + k] = pb[k]


@nb.njit(cache=True, inline="always")
def _point_row(Z, O, link, p, u, sign, r):
    """r += sign * (-u^T J(p)) for a point p fixed to ``link`` (eq. 3.3.14-3.3.15)."""
    for k in range(link):
        dx = p[0] - O[k, 0]
        dy = p[1] - O[k, 1]
        dz = p[2] - O[k, 2]
        jx = Z[k, 1] * dz - Z[k, 2] * dy
        jy = Z[k, 2] * dx - Z[k, 0] * dz
        jz = Z[k, 0] * dy - Z[k, 1] * dx
        r[k] -= sign * (u[0] * jx + u[1] * jy + u[2] * jz)


# idx layout: sizes, then offsets into buf, then the self pairs
I_N, I_M, I_O, I_K, I_S = 0, 1, 2, 3, 4
I_P, I_AXES, I_BODIES, I_PATH, I_OBST, I_PRM, I_WS, I_OUT, I_PAIRS = 5, 6, 7, 8, 9, 10, 11, 12, 13
I_LEN = 14


@nb.njit(cache=True)
def step(buf, idx, q, t):
    """Compute q_dot at joint angles ``q`` (rad) and time ``t`` (s).

    Everything else travels packed in two arrays (few arguments keep numba's dispatch
    cheap): ``buf`` (float64) holds the chain, bodies, path, obstacles, parameters,
    scratch and outputs at the offsets listed in ``idx`` (int64), which also holds the
    self pairs; :class:`redundancy.Controller` builds both. Returns the status code (also
    in ``diag[D_STATUS]``).
    """
    n = idx[I_N]
    if q.shape[0] != n:
        return 4
    m = idx[I_M]
    no = idx[I_O]
    npair = idx[I_K]
    nseg = idx[I_S]
    P = buf[idx[I_P] : idx[I_P] + 16 * (n + 1)].reshape((n + 1, 4, 4))
    axes = buf[idx[I_AXES] : idx[I_AXES] + 3 * n].reshape((n, 3))
    bodies = buf[idx[I_BODIES] : idx[I_BODIES] + 9 * m].reshape((m, 9))
    path = buf[idx[I_PATH] : idx[I_PATH] + SEG * nseg].reshape((nseg, SEG))
    obst = buf[idx[I_OBST] : idx[I_OBST] + L.OBST * no].reshape((no, L.OBST))
    prm = buf[idx[I_PRM] : idx[I_PRM] + L.P_SCALARS + L.N_BLOCKS * n]
    ws = buf[idx[I_WS] : idx[I_WS] + ws_size(n, m, npair)]
    out = buf[idx[I_OUT] : idx[I_OUT] + n + L.DIAG + L.CRIT * L.crit_capacity(n, m, no, npair)]
    pairs = idx[idx[I_PAIRS] : idx[I_PAIRS] + 2 * npair].reshape((npair, 2))
    return _step(P, axes, bodies, pairs, path, obst, prm, q, t, ws, out)


@nb.njit(cache=True)
def _step(P, axes, bodies, pairs, path, obst, prm, q, t, ws, out):
    """The step over unpacked arrays (see :func:`step`)."""
    n = axes.shape[0]
    m = bodies.shape[0]
    no = obst.shape[0]
    npair = pairs.shape[0]
    # --- views into the scratch
    o_ = 0
    F = ws[o_ : o_ + 16 * (n + 1)].reshape((n + 1, 4, 4))
    o_ += 16 * (n + 1)
    M = ws[o_ : o_ + 16].reshape((4, 4))
    o_ += 16
    J = ws[o_ : o_ + 6 * n].reshape((6, n))
    o_ += 6 * n
    Z = ws[o_ : o_ + 3 * n].reshape((n, 3))
    o_ += 3 * n
    O = ws[o_ : o_ + 3 * n].reshape((n, 3))
    o_ += 3 * n
    A = ws[o_ : o_ + n * n].reshape((n, n))
    o_ += n * n
    b = ws[o_ : o_ + n]
    o_ += n
    r = ws[o_ : o_ + n]
    o_ += n
    x = ws[o_ : o_ + n]
    o_ += n
    S = ws[o_ : o_ + 36].reshape((6, 6))
    o_ += 36
    ev = ws[o_ : o_ + 6]
    o_ += 6
    etmp = ws[o_ : o_ + 18]
    o_ += 18
    dres = ws[o_ : o_ + 10]
    o_ += 10
    vd = ws[o_ : o_ + 3]
    wd = ws[o_ + 3 : o_ + 6]
    xr = ws[o_ + 6 : o_ + 12]
    eo = ws[o_ + 12 : o_ + 15]
    o_ += 24
    o_ += 6 * n
    W = ws[o_ : o_ + 8 * m].reshape((max(m, 0), 8))
    o_ += 8 * m
    lbs = ws[o_ : o_ + npair]
    o_ += npair
    qd = out[:n]
    diag = out[n : n + L.DIAG]
    cmax = L.crit_capacity(n, m, no, npair)
    crit = out[n + L.DIAG : n + L.DIAG + L.CRIT * cmax].reshape((cmax, L.CRIT))
    pd = diag[L.D_PD : L.D_PD + 3]
    Rd = diag[L.D_RD : L.D_RD + 9].reshape((3, 3))
    blk = prm[L.P_SCALARS :]

    for i in range(n):
        if not np.isfinite(q[i]):
            diag[L.D_STATUS] = 3
            for k in range(n):
                qd[k] = np.nan
            return 3
    # --- kinematics
    frames_into(P, axes, q, F, M)
    axes_origins_into(F, axes, Z, O)
    pe = F[n, :3, 3]
    ee_jacobian_into(Z, O, pe, J)

    # --- main task: errors and reference rates (eqs. 3.3.4, 3.3.6, 3.3.10, 3.3.11)
    desired_into(path, t, pd, Rd, vd, wd)
    orientation_error_into(F[n, :3, :3], Rd, int(prm[L.P_EFORM]), eo)
    kp = prm[L.P_KP]
    ko = prm[L.P_KO]
    epn = 0.0
    eon = 0.0
    for i in range(3):
        ep = pd[i] - pe[i]
        diag[L.D_EP + i] = ep
        diag[L.D_EO + i] = eo[i]
        diag[L.D_P + i] = pe[i]
        epn += ep * ep
        eon += eo[i] * eo[i]
        xr[i] = vd[i] + kp * ep
        xr[3 + i] = wd[i] + ko * eo[i]
    diag[L.D_EPN] = np.sqrt(epn)
    diag[L.D_EON] = np.sqrt(eon)

    # A = J^T W J + ..., b = J^T W x_r (W diagonal)
    for i in range(n):
        b[i] = 0.0
        for j in range(n):
            A[i, j] = 0.0
    row0 = 0 if prm[L.P_POSON] > 0.0 else 3
    row1 = 6 if prm[L.P_ORION] > 0.0 else 3
    for k in range(row0, row1):
        w = prm[L.P_WP + k]  # P_WO follows P_WP: indices 0..5
        if w == 0.0:
            continue
        for i in range(n):
            wi = w * J[k, i]
            b[i] += wi * xr[k]
            for j in range(i, n):
                A[i, j] += wi * J[k, j]
    for i in range(n):
        for j in range(i):
            A[i, j] = A[j, i]

    # --- singularity robustness W_v (fixed, or ~ 1 / sigma_min of the scaled Jacobian)
    dmode = int(prm[L.P_DMODE])
    lchar = prm[L.P_LCHAR]
    diag[L.D_SMIN] = np.nan
    wv_scalar = 0.0
    if dmode != 0:
        gram_into(J, 6, lchar, S)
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

    nact = 0
    njl = 0
    nob = 0
    nse = 0
    pen = 0.0
    # --- joint-limit avoidance: row e_i^T inside the buffer zone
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

    # --- arm bodies in the world (only when something measures them)
    need_bodies = prm[L.P_OON] > 0.0 or prm[L.P_SON] > 0.0 or prm[L.P_COND] > 0.0
    for j in range(m if need_bodies else 0):
        T = F[int(bodies[j, 0])]
        W[j, 0] = bodies[j, 1]
        for rr in range(3):
            W[j, 1 + rr] = (
                T[rr, 0] * bodies[j, 2]
                + T[rr, 1] * bodies[j, 3]
                + T[rr, 2] * bodies[j, 4]
                + T[rr, 3]
            )
            W[j, 4 + rr] = (
                T[rr, 0] * bodies[j, 5]
                + T[rr, 1] * bodies[j, 6]
                + T[rr, 2] * bodies[j, 7]
                + T[rr, 3]
            )
        W[j, 7] = bodies[j, 8]

    # --- obstacles: distance to the SOI drives avoidance, to the obstacle itself is reported
    dexact = prm[L.P_DEXACT]
    dobs = np.inf
    if prm[L.P_OON] > 0.0:
        ow = prm[L.P_OW]
        okg = prm[L.P_OK]
        omode = int(prm[L.P_OMODE])
        for k in range(no):
            ob = obst[k]
            if ob[L.O_ON] <= 0.0:
                continue
            real = ob[L.O_REAL : L.O_REAL + 8]
            soi = ob[L.O_SOI : L.O_SOI + 8]
            margin = soi[7] - real[7]
            for j in range(m):
                bj = W[j]
                lbr = capsule_bound(bj, real)
                if lbr < dobs:
                    # exact near the obstacle; far away the (tight) capsule bound will do
                    dr = prim_distance(bj, real, dres) if lbr < dexact else lbr
                    if dr < dobs:
                        dobs = dr
                if ow <= 0.0 or capsule_bound(bj, soi) >= 0.0:
                    continue  # (weight 0: obstacles only measured, as in soca_off)
                h = prim_distance(bj, soi, dres)
                if h >= 0.0:
                    continue
                link = int(bodies[j, 0])
                u = dres[7:10]
                if omode == 1 and margin > 0.0:
                    w = ow * smoothstep(-h / margin)
                else:
                    w = ow
                for i in range(n):
                    r[i] = 0.0
                _point_row(Z, O, link, dres[1:4], u, 1.0, r)
                zr = -okg * h - (
                    u[0] * ob[L.O_VEL] + u[1] * ob[L.O_VEL + 1] + u[2] * ob[L.O_VEL + 2]
                )
                _add_row(A, b, r, w, zr, n)
                _crit(crit, nact, L.C_OBST, j, k, h, w, dres[1:4], dres[4:7])
                nact += 1
                nob += 1
    diag[L.D_DOBS] = dobs
    if dobs < 0.0:
        pen = 1.0

    # --- self collision between pairs of the arm's own bodies
    dself = np.inf
    if prm[L.P_SON] > 0.0 or prm[L.P_COND] > 0.0:
        smargin = prm[L.P_SMARGIN] if prm[L.P_SON] > 0.0 else 0.0
        sw = prm[L.P_SW]
        skg = prm[L.P_SK]
        smode = int(prm[L.P_SMODE])
        # bounds first; the pair with the smallest bound is solved first, so that the
        # running minimum prunes most of the exact queries (the result stays exact)
        # (bounding spheres, the cheapest bound, order the work; the capsule bound, tight,
        # decides whether the exact query is needed)
        pbest = -1
        for p in range(npair):
            lbs[p] = bound_distance(W[pairs[p, 0]], W[pairs[p, 1]])
            if pbest < 0 or lbs[p] < lbs[pbest]:
                pbest = p
        for pp in range(npair):
            p = pbest if pp == 0 else (pp - 1 if pp - 1 < pbest else pp)
            if lbs[p] >= dself and lbs[p] >= smargin and lbs[p] >= 0.0:
                continue  # (the sphere bound only holds when it is >= 0)
            lb = capsule_bound(W[pairs[p, 0]], W[pairs[p, 1]])
            if lb >= dself and lb >= smargin:
                continue
            if lb >= smargin and lb >= dexact:
                dself = lb  # far from contact: the capsule bound stands for the distance
                continue
            ia = pairs[p, 0]
            ib = pairs[p, 1]
            d = prim_distance(W[ia], W[ib], dres)
            if d < dself:
                dself = d
            if prm[L.P_SON] <= 0.0 or d >= smargin:
                continue
            depth = smargin - d
            w = sw * smoothstep(depth / smargin) if smode == 1 else sw
            u = dres[7:10]
            for i in range(n):
                r[i] = 0.0
            _point_row(Z, O, int(bodies[ia, 0]), dres[1:4], u, 1.0, r)
            _point_row(Z, O, int(bodies[ib, 0]), dres[4:7], u, -1.0, r)
            _add_row(A, b, r, w, skg * depth, n)
            _crit(crit, nact, L.C_SELF, ia, ib, d, w, dres[1:4], dres[4:7])
            nact += 1
            nse += 1
    diag[L.D_DSELF] = dself
    if dself < 0.0:
        pen = 1.0
    diag[L.D_NACT] = nact
    diag[L.D_NJL] = njl
    diag[L.D_NOB] = nob
    diag[L.D_NSE] = nse
    diag[L.D_PEN] = pen
    for c in range(nact, cmax):
        crit[c, 0] = -1.0

    # --- solve A q_dot = b (eq. 3.3.7)
    status = 0
    if not cholesky_solve(A, b, x):
        status = 1
    # joint speed limits: scale the whole q_dot down, keeping its direction
    vs = 0.0
    if status == 0 and prm[L.P_VLIM] > 0.0:
        for i in range(n):
            ratio = abs(x[i]) / blk[L.B_VMAX * n + i]
            if ratio > vs:
                vs = ratio
        if vs > 1.0:
            for i in range(n):
                x[i] /= vs
    diag[L.D_VSCALE] = vs
    qn = 0.0
    for i in range(n):
        qd[i] = x[i] if status == 0 else np.nan
        qn += qd[i] * qd[i]
    if status == 0 and not np.isfinite(qn):
        status = 2
    diag[L.D_QDN] = np.sqrt(qn)
    diag[L.D_STATUS] = status
    return status


@nb.njit(cache=True)
def move_obstacle(obst, k, p, v):
    """Translate obstacle row k (its primitive and SOI) so its first point is at ``p`` (m) and
    set its velocity ``v`` (m/s): the sensor update of a real-time loop, allocation-free.
    Returns False (and changes nothing) when ``k`` is out of range or an input is not finite."""
    if k < 0 or k >= obst.shape[0] or p.shape[0] != 3 or v.shape[0] != 3:
        return False
    for i in range(3):
        if not (np.isfinite(p[i]) and np.isfinite(v[i])):
            return False
    row = obst[k]
    for i in range(3):
        d = p[i] - row[L.O_REAL + 1 + i]
        row[L.O_REAL + 1 + i] += d
        row[L.O_REAL + 4 + i] += d
        row[L.O_SOI + 1 + i] += d
        row[L.O_SOI + 4 + i] += d
        row[L.O_VEL + i] = v[i]
    return True
