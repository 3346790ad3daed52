"""One configuration-control step, compiled: eqs. (3.3.7)-(3.3.15) in a single call.

    q_dot = A^-1 b                                                     (WDLS, the book)
    A = J_P^T W_P J_P + J_O^T W_O J_O + sum_c w_c J_c^T J_c + W_v
    b = J_P^T W_P (v_d + K_P e_P) + J_O^T W_O (omega_d + K_O e_O) + sum_c w_c J_c^T zdot_c

or, with the hard limits (solver "qp", ours), the same objective 1/2 q_dot^T A q_dot - b^T q_dot
minimised subject to the joint intervals and the collision dampers of
:mod:`redundancy.compiled.stages.limits`.

The step is a sequence of short stages (:mod:`redundancy.compiled.stages`), each a plain
function over views of the controller's workspace: kinematics, pose task, damping,
joint-limit task, bodies, obstacle distances and task, self distances and task, limits,
solve. The plain-numpy twin is the task objects with :func:`redundancy.solver.solve`; the
tests hold both to 1e-12. Nothing here allocates.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from . import layout as L
from .kinematics import kinematics_into
from .pose import SEG
from .qp import qp_workspace_size
from .stages.bodies import bodies_into
from .stages.common import capsule_bound  # noqa: F401  (re-exported for the tests)
from .stages.damping import damping_into
from .stages.hierarchy import lower_levels, task_part
from .stages.joint_limits import joint_limit_rows
from .stages.limits import collision_rows, joint_box, predict_distances
from .stages.obstacles import obstacle_distances, obstacle_rows
from .stages.pose import pose_rows
from .stages.self_collision import self_distances, self_rows
from .stages.solve import solve_limited, solve_wdls
from .stages.table import table_residual, table_rows
from .views import view2, view3

# idx layout: sizes, then offsets into buf, then the self pairs, then the QP's int scratch
I_N, I_M, I_O, I_K, I_S = 0, 1, 2, 3, 4
I_P, I_AXES, I_BODIES, I_PATH, I_OBST, I_PRM, I_WS, I_OUT, I_PAIRS = 5, 6, 7, 8, 9, 10, 11, 12, 13
I_QPF, I_QPI = 14, 15
I_TAB, I_NT, I_NLEV, I_HWS, I_SALL = 16, 17, 18, 19, 20  # task table, levels, all segments
I_QPFN = 21  # the QP's float scratch length: qp_sizes' in QP mode, 0 in WDLS mode
I_WSN = 22  # the scratch's length: ws_size's, less the relaxed QP's in WDLS mode
I_LEN = 23


@nb.njit(cache=True)
def qp_sizes(n, m, o, k):
    """(floats, ints) of QP scratch for the largest QP a step can meet: the relaxed one
    (n + r variables, r rows) or a lower priority level's (at most n variables, n + r rows),
    plus n ints for the lower levels' pivoting (:mod:`.stages.hierarchy`)."""
    r = L.row_capacity(m, o, k)
    f1, i1 = qp_workspace_size(n + r, r)
    f2, i2 = qp_workspace_size(n, n + r)
    return max(f1, f2), max(i1, i2) + n


@nb.njit(cache=True)
def step(buf, idx, q, t):
    """Compute q_dot at joint positions ``q`` (rad, or m for prismatic joints) and time ``t`` (s).

    Everything else travels packed in two arrays (few arguments keep numba's dispatch
    cheap): ``buf`` (float64) holds the chain, bodies, path, obstacles, parameters,
    scratch and outputs at the offsets listed in ``idx`` (int64), which also holds the
    self pairs and the QP's integer scratch; :class:`redundancy.Controller` builds both.
    Returns the status code (also in ``diag[D_STATUS]``): 0 ok, 1 A not positive definite,
    2 non-finite rates, 3 non-finite q, 4 q of the wrong length, 5 non-finite t.
    """
    n = idx[I_N]
    if q.shape[0] != n:
        return 4
    m = idx[I_M]
    no = idx[I_O]
    npair = idx[I_K]
    nseg = idx[I_S]
    P = view3(buf[idx[I_P] : idx[I_P] + 16 * (n + 1)], n + 1, 4, 4)
    axes = view2(buf[idx[I_AXES] : idx[I_AXES] + 3 * n], n, 3)
    bodies = view2(buf[idx[I_BODIES] : idx[I_BODIES] + 9 * m], m, 9)
    path = view2(buf[idx[I_PATH] : idx[I_PATH] + SEG * nseg], nseg, SEG)
    pathflat = buf[idx[I_PATH] : idx[I_PATH] + SEG * idx[I_SALL]]
    nt = idx[I_NT]
    nlev = idx[I_NLEV]
    tw = L.task_width(n)
    tab = view2(buf[idx[I_TAB] : idx[I_TAB] + tw * nt], nt, tw)
    obst = view2(buf[idx[I_OBST] : idx[I_OBST] + L.OBST * no], no, L.OBST)
    prm = buf[idx[I_PRM] : idx[I_PRM] + L.P_SCALARS + L.N_BLOCKS * n]
    ws = buf[idx[I_WS] : idx[I_WS] + idx[I_WSN]]
    out = buf[idx[I_OUT] : idx[I_OUT] + L.out_size(n, m, no, npair)]
    pairs = view2(idx[idx[I_PAIRS] : idx[I_PAIRS] + 2 * npair], npair, 2)
    fws = buf[idx[I_QPF] : idx[I_QPF] + idx[I_QPFN]]
    iws = idx[idx[I_QPI] :]  # the QP's int scratch ends idx
    # --- views into the scratch (the order ws_size counts them in)
    rcap = L.row_capacity(m, no, npair)
    o_ = 0
    F = view3(ws[o_ : o_ + 16 * (n + 1)], n + 1, 4, 4)
    o_ += 16 * (n + 1)
    M = view2(ws[o_ : o_ + 16], 4, 4)
    o_ += 16
    J = view2(ws[o_ : o_ + 6 * n], 6, n)
    o_ += 6 * n
    Z = view2(ws[o_ : o_ + 3 * n], n, 3)
    o_ += 3 * n
    O = view2(ws[o_ : o_ + 3 * n], n, 3)
    o_ += 3 * n
    oA = o_  # A, then b: one level's (the book's step) unless the levels get their own
    o_ += n * n
    o_ += n
    r = ws[o_ : o_ + n]
    o_ += n
    x = ws[o_ : o_ + n]
    o_ += n
    S = view2(ws[o_ : o_ + 36], 6, 6)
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
    W = view2(ws[o_ : o_ + 8 * m], m, 8)
    o_ += 8 * m
    lbs = ws[o_ : o_ + npair]
    o_ += npair
    odist = view2(ws[o_ : o_ + L.DREC * m * no], m * no, L.DREC)
    o_ += L.DREC * m * no
    sdist = view2(ws[o_ : o_ + L.DREC * npair], npair, L.DREC)
    o_ += L.DREC * npair
    lo = ws[o_ : o_ + n]
    hi = ws[o_ + n : o_ + 2 * n]
    o_ += 2 * n
    g = ws[o_ : o_ + n]
    o_ += n
    C = view2(ws[o_ : o_ + rcap * n], rcap, n)
    o_ += rcap * n
    rlo = ws[o_ : o_ + rcap]
    rhi = ws[o_ + rcap : o_ + 2 * rcap]
    o_ += 2 * rcap
    lam = ws[o_ : o_ + n + rcap]
    o_ += n + rcap
    ns = L.state_size(m, no, npair)
    wlen = ws.shape[0]
    qws = ws[o_ : wlen - ns]
    state = ws[wlen - ns :]  # kept from one step to the next (limits.predict_distances)
    qd = out[:n]
    diag = out[n : n + L.DIAG]
    cmax = L.crit_capacity(n, m, no, npair)
    crit = view2(out[n + L.DIAG : n + L.DIAG + L.CRIT * cmax], cmax, L.CRIT)
    o2 = n + L.DIAG + L.CRIT * cmax
    lim = view2(out[o2 : o2 + L.LIM * (n + rcap)], n + rcap, L.LIM)
    blk = prm[L.P_SCALARS :]
    jtype = blk[L.B_JTYPE * n : (L.B_JTYPE + 1) * n]
    # the levels' A and b: one level uses the scratch's own (the book's step, unchanged)
    hws = buf[idx[I_HWS] : idx[I_HWS] + L.levels_size(n, rcap)]
    lvA = L.MAXLEV * n * n
    lvb = L.MAXLEV * n
    if nlev > 1:
        As = view3(hws[:lvA], L.MAXLEV, n, n)
        bs = view2(hws[lvA : lvA + lvb], L.MAXLEV, n)
    else:
        As = view3(ws[oA : oA + n * n], 1, n, n)
        bs = view2(ws[oA + n * n : oA + n * n + n], 1, n)
    o3 = lvA + lvb + 12 * n + 56
    tsc = hws[lvA + lvb : o3]  # the task table's scratch
    wvd = hws[o3 : o3 + n]  # W_v's diagonal
    hsc = hws[o3 + n :]  # the lower levels' scratch
    A = As[0]
    b = bs[0]

    for i in range(n):
        if not np.isfinite(q[i]):
            return _fail(qd, diag, 3)
    if not np.isfinite(t):
        return _fail(qd, diag, 5)
    # --- kinematics, main task, damping
    kinematics_into(P, axes, jtype, q, F, M, Z, O, J)
    if nlev > 1:
        for lv in range(nlev):
            for i in range(n):
                bs[lv, i] = 0.0
                for j in range(n):
                    As[lv, i, j] = 0.0
    lp = int(prm[L.P_LEVP]) if nlev > 1 else 0
    lo_ = int(prm[L.P_LEVO]) if nlev > 1 else 0
    pose_rows(F, J, path, t, prm, As[lp], bs[lp], As[lo_], bs[lo_], diag, vd, wd, xr, eo)
    damping_into(J, prm, blk, A, S, ev, etmp, diag, wvd)
    if nt > 0:  # every other pose, frame, posture and joint task, from the table
        table_rows(F, Z, O, jtype, q, tab, pathflat, t, As, bs, tsc)
    # --- additional tasks (soft) and the distances the limits share
    lj = int(prm[L.P_LEVJ]) if nlev > 1 else 0
    nact, njl = joint_limit_rows(q, prm, blk, As[lj], bs[lj], crit, 0)
    obst_on = prm[L.P_OON] > 0.0 or prm[L.P_LOON] > 0.0
    self_on = prm[L.P_SON] > 0.0 or prm[L.P_COND] > 0.0 or prm[L.P_LSON] > 0.0
    if obst_on or self_on:
        bodies_into(F, bodies, W)
    dobs = np.inf
    nob = 0
    if obst_on:
        dobs = obstacle_distances(W, obst, prm, dres, odist)
        if prm[L.P_OON] > 0.0:
            lb = int(prm[L.P_LEVOB]) if nlev > 1 else 0
            nact, nob = obstacle_rows(
                Z, O, jtype, W, bodies, obst, prm, As[lb], bs[lb], r, dres, crit, nact, odist
            )
    dself = np.inf
    nse = 0
    if self_on:
        dself = self_distances(W, pairs, prm, lbs, dres, sdist)
        if prm[L.P_SON] > 0.0:
            ls = int(prm[L.P_LEVS]) if nlev > 1 else 0
            nact, nse = self_rows(
                Z, O, jtype, bodies, pairs, prm, sdist, As[ls], bs[ls], r, crit, nact
            )
    diag[L.D_DOBS] = dobs
    diag[L.D_DSELF] = dself
    diag[L.D_NACT] = nact
    diag[L.D_NJL] = njl
    diag[L.D_NOB] = nob
    diag[L.D_NSE] = nse
    diag[L.D_PEN] = 1.0 if dobs < 0.0 or dself < 0.0 else 0.0
    for c in range(nact, cmax):
        crit[c, 0] = -1.0
    if nlev > 1:  # level 0's tasks without damping, before the solve factors A
        task_part(A, wvd, view2(hsc[: n * n], n, n))
    solved = 1
    # --- solve (eq. 3.3.7), or the QP with the hard limits; then the lower levels
    if prm[L.P_SOLVER] > 0.0:
        for i in range(n):  # the last command is the acceleration limit's reference
            if not np.isfinite(qd[i]):
                qd[i] = 0.0
        joint_box(q, qd, prm, blk, lo, hi, lim)
        nr = collision_rows(
            Z, O, jtype, bodies, obst, pairs, prm, odist, sdist, C, rlo, rhi, lim, n, state, t
        )
        status = solve_limited(
            A, b, lo, hi, C, rlo, rhi, nr, x, g, lam, qws, lim, prm, diag, fws, iws
        )
        if status == 0 and nlev > 1:
            solved = lower_levels(
                As, bs, nlev, wvd, x, True, lo, hi, C, rlo, nr, lim, prm, fws, iws, hsc
            )
        if status == 0:
            predict_distances(C, x, nr, lim, n, prm, state, t)
        else:
            state[0] = 0.0
    else:
        status = solve_wdls(A, b, x, prm, blk, diag)
        if status == 0 and nlev > 1:
            solved = lower_levels(
                As, bs, nlev, wvd, x, False, lo, hi, C, rlo, 0, lim, prm, fws, iws, hsc
            )
        diag[L.D_RELAX] = 0.0
        diag[L.D_NLIM] = 0.0
        diag[L.D_NROWS] = 0.0
    diag[L.D_NLEV] = nlev
    diag[L.D_LSOLVED] = solved
    if status != 0:
        return _fail(qd, diag, status)
    qn = 0.0
    for i in range(n):
        qd[i] = x[i]
        qn += x[i] * x[i]
    if not np.isfinite(qn):
        return _fail(qd, diag, 2)
    diag[L.D_QDN] = np.sqrt(qn)
    _residuals(J, xr, prm, nlev, tab, x, diag)
    diag[L.D_STATUS] = 0
    return 0


@nb.njit(cache=True)
def _residuals(J, xr, prm, nlev, tab, x, diag):
    """diag[D_RES + l]: each level's weighted rate residual of its pose and table rows."""
    res = diag[L.D_RES : L.D_RES + L.MAXLEV]
    for lv in range(L.MAXLEV):
        res[lv] = 0.0
    n = x.shape[0]
    for k in range(6):
        on = prm[L.P_POSON] > 0.0 if k < 3 else prm[L.P_ORION] > 0.0
        w = prm[L.P_WP + k]
        if not on or w == 0.0:
            continue
        lv = 0 if nlev <= 1 else int(prm[L.P_LEVP] if k < 3 else prm[L.P_LEVO])
        d = -xr[k]
        for j in range(n):
            d += J[k, j] * x[j]
        res[lv] += w * d * d
    table_residual(tab, x, res)
    for lv in range(L.MAXLEV):
        res[lv] = np.sqrt(res[lv])


@nb.njit(cache=True)
def _fail(qd, diag, status):
    for k in range(qd.shape[0]):
        qd[k] = np.nan
    diag[L.D_QDN] = np.nan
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
