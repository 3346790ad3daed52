"""The pose-only WDLS step of ``redundancy.compiled.step.step``, in plain Python on flat arrays.

Same arguments (``buf``, ``idx``, ``q``, ``t``), same buffer layout, same arithmetic in the
same order as the library's stages for this case: kinematics (``kinematics.py``), the pose
task (``stages/pose.py``, ``pose.py``), fixed damping (``stages/damping.py``), the soft
joint-limit rows (``stages/joint_limits.py``), the Cholesky solve (``stages/solve.py``,
``linalg.py``) and the residuals (``step.py``). It writes every scratch and output entry the
library's step writes for this case, so the two buffers agree after a step.

It covers one case only: fixed damping, one priority level, no table tasks, no obstacle or
self-collision tasks or diagnostics, the WDLS solver. Anything else returns 9.

One source, three uses: ``pythran -O3 pose_kernel.py`` compiles it (the export lines below),
``numba_variants.py`` jit-compiles it (and ``numba.pycc`` ahead of time), and CPython runs it
as it is (the fallback, and what one steps through in pdb). Pythran cannot reshape a slice
without a copy, hence the flat ``4 * r + c`` indexing instead of the library's 2-D views.
"""

# pythran export pose_step(float64[:], int64[:], float64[:], float64)
# pythran export empty(float64[:], int64[:], float64[:], float64)
# pythran export pose_loop(float64[:], int64[:], float64[:], float64, int)

import numpy as np

# idx slots (compiled/step.py)
I_N = 0
I_M = 1
I_O = 2
I_K = 3
I_S = 4
I_P = 5
I_AXES = 6
I_PATH = 8
I_PRM = 10
I_WS = 11
I_OUT = 12
I_NT = 17
I_NLEV = 18
I_HWS = 19
# prm scalars (compiled/layout.py), then blocks of n
P_WP = 0
P_KP = 6
P_KO = 7
P_EFORM = 8
P_DMODE = 9
P_COND = 14
P_JK = 23
P_OON = 24
P_POSON = 25
P_ORION = 26
P_VLIM = 28
P_SOLVER = 29
P_SON = 18
P_LOON = 37
P_LSON = 41
P_SCALARS = 58
B_WV = 0
B_JLO = 1
B_JHI = 2
B_JBETA = 3
B_JW = 4
B_VMAX = 5
B_JTYPE = 10
# diag
D_STATUS = 0
D_EP = 1
D_EO = 4
D_EPN = 7
D_EON = 8
D_COND = 9
D_CONDS = 10
D_WV = 11
D_DOBS = 12
D_DSELF = 13
D_NACT = 14
D_QDN = 15
D_PD = 16
D_RD = 19
D_P = 28
D_SMIN = 31
D_NJL = 32
D_NOB = 33
D_NSE = 34
D_PEN = 35
D_VSCALE = 36
D_RELAX = 37
D_NLIM = 38
D_NROWS = 39
D_NLEV = 42
D_LSOLVED = 43
D_RES = 44
MAXLEV = 4
DIAG = 48
CRIT = 11
C_JL = 0
# path segment rows (compiled/pose.py)
SEG_T0 = 0
SEG_T1 = 1
SEG_P0 = 2
SEG_P1 = 5
SEG_R0 = 8
SEG_K = 17
SEG_PHI = 20
SEG_MODE = 21
SEG = 22
MODE_SLERP = 1
FORM_SIN = 0


def rotate_about(F, f, axes, a, q, M):
    """M[:3, :3] = F_f[:3, :3] Rot(axes[a:a+3], q) (Rodrigues); F_f the 4x4 at F[f:]."""
    c = np.cos(q)
    s = np.sin(q)
    v = 1.0 - c
    ax = axes[a]
    ay = axes[a + 1]
    az = axes[a + 2]
    r00 = c + ax * ax * v
    r01 = ax * ay * v - az * s
    r02 = ax * az * v + ay * s
    r10 = ay * ax * v + az * s
    r11 = c + ay * ay * v
    r12 = ay * az * v - ax * s
    r20 = az * ax * v - ay * s
    r21 = az * ay * v + ax * s
    r22 = c + az * az * v
    for r in range(3):
        x0 = F[f + 4 * r]
        x1 = F[f + 4 * r + 1]
        x2 = F[f + 4 * r + 2]
        M[4 * r] = x0 * r00 + x1 * r10 + x2 * r20
        M[4 * r + 1] = x0 * r01 + x1 * r11 + x2 * r21
        M[4 * r + 2] = x0 * r02 + x1 * r12 + x2 * r22


def kinematics(P, axes, jtype, q, F, M, Z, O, J, n):
    """World frames F (n+1 4x4), joint axes Z and origins O (n x 3), the end effector's
    Jacobian J (6 x n), all row-major."""
    for k in range(16):
        F[k] = P[k]
    for i in range(n):
        f = 16 * i
        if jtype[i] == 1.0:  # prismatic: M = F_i Trans(a_i q_i)
            a0 = axes[3 * i]
            a1 = axes[3 * i + 1]
            a2 = axes[3 * i + 2]
            for r in range(3):
                M[4 * r] = F[f + 4 * r]
                M[4 * r + 1] = F[f + 4 * r + 1]
                M[4 * r + 2] = F[f + 4 * r + 2]
                M[4 * r + 3] = F[f + 4 * r + 3] + q[i] * (
                    F[f + 4 * r] * a0 + F[f + 4 * r + 1] * a1 + F[f + 4 * r + 2] * a2
                )
        else:
            rotate_about(F, f, axes, 3 * i, q[i], M)
            M[3] = F[f + 3]
            M[7] = F[f + 7]
            M[11] = F[f + 11]
        p = 16 * (i + 1)
        for r in range(3):
            m0 = M[4 * r]
            m1 = M[4 * r + 1]
            m2 = M[4 * r + 2]
            for c in range(4):
                F[p + 4 * r + c] = m0 * P[p + c] + m1 * P[p + 4 + c] + m2 * P[p + 8 + c]
            F[p + 4 * r + 3] += M[4 * r + 3]
        F[p + 12] = 0.0
        F[p + 13] = 0.0
        F[p + 14] = 0.0
        F[p + 15] = 1.0
    for i in range(n):
        for r in range(3):
            R = 16 * i + 4 * r
            a = 3 * i
            Z[a + r] = F[R] * axes[a] + F[R + 1] * axes[a + 1] + F[R + 2] * axes[a + 2]
            O[a + r] = F[R + 3]
    e = 16 * n
    px = F[e + 3]
    py = F[e + 7]
    pz = F[e + 11]
    for k in range(n):
        zx = Z[3 * k]
        zy = Z[3 * k + 1]
        zz = Z[3 * k + 2]
        if jtype[k] == 1.0:
            J[k] = zx
            J[n + k] = zy
            J[2 * n + k] = zz
            J[3 * n + k] = 0.0
            J[4 * n + k] = 0.0
            J[5 * n + k] = 0.0
            continue
        dx = px - O[3 * k]
        dy = py - O[3 * k + 1]
        dz = pz - O[3 * k + 2]
        J[k] = zy * dz - zz * dy
        J[n + k] = zz * dx - zx * dz
        J[2 * n + k] = zx * dy - zy * dx
        J[3 * n + k] = zx
        J[4 * n + k] = zy
        J[5 * n + k] = zz


def desired(path, nseg, t, diag, vd, wd):
    """Desired position (diag[D_PD:]), rotation (diag[D_RD:], row-major), velocity vd and
    angular velocity wd at time t (compiled/pose.py: desired_into)."""
    k = 0
    while k < nseg - 1 and t >= path[SEG * k + SEG_T1]:
        k += 1
    g = SEG * k
    t0 = path[g + SEG_T0]
    t1 = path[g + SEG_T1]
    dur = t1 - t0
    if dur > 0.0:
        s = (t - t0) / dur
        sdot = 1.0 / dur
    else:
        s = 1.0
        sdot = 0.0
    if s < 0.0:
        s = 0.0
        sdot = 0.0
    elif s >= 1.0:
        s = 1.0
        sdot = 0.0
    for i in range(3):
        dp = path[g + SEG_P1 + i] - path[g + SEG_P0 + i]
        diag[D_PD + i] = path[g + SEG_P0 + i] + s * dp
        vd[i] = dp * sdot
    phi = path[g + SEG_PHI]
    if int(path[g + SEG_MODE]) == MODE_SLERP:
        theta = s * phi
        dtheta = phi
    else:
        sp = np.sin(phi)
        x = 1.0 - s * (1.0 - np.cos(phi))
        y = s * sp
        theta = np.arctan2(y, x)
        dtheta = sp / (x * x + y * y)
    kx = path[g + SEG_K]
    ky = path[g + SEG_K + 1]
    kz = path[g + SEG_K + 2]
    wd[0] = kx * dtheta * sdot
    wd[1] = ky * dtheta * sdot
    wd[2] = kz * dtheta * sdot
    c = np.cos(theta)
    sn = np.sin(theta)
    v = 1.0 - c
    g00 = c + kx * kx * v
    g01 = kx * ky * v - kz * sn
    g02 = kx * kz * v + ky * sn
    g10 = ky * kx * v + kz * sn
    g11 = c + ky * ky * v
    g12 = ky * kz * v - kx * sn
    g20 = kz * kx * v - ky * sn
    g21 = kz * ky * v + kx * sn
    g22 = c + kz * kz * v
    for j in range(3):
        r0 = path[g + SEG_R0 + j]
        r1 = path[g + SEG_R0 + 3 + j]
        r2 = path[g + SEG_R0 + 6 + j]
        diag[D_RD + j] = g00 * r0 + g01 * r1 + g02 * r2
        diag[D_RD + 3 + j] = g10 * r0 + g11 * r1 + g12 * r2
        diag[D_RD + 6 + j] = g20 * r0 + g21 * r1 + g22 * r2


def orientation_error(F, f, Rd, d, form, e):
    """e (3) of the rotation F_f[:3, :3] towards Rd[d:d+9] (compiled/pose.py)."""
    e00 = Rd[d] * F[f] + Rd[d + 1] * F[f + 1] + Rd[d + 2] * F[f + 2]
    e11 = Rd[d + 3] * F[f + 4] + Rd[d + 4] * F[f + 5] + Rd[d + 5] * F[f + 6]
    e22 = Rd[d + 6] * F[f + 8] + Rd[d + 7] * F[f + 9] + Rd[d + 8] * F[f + 10]
    e01 = Rd[d] * F[f + 4] + Rd[d + 1] * F[f + 5] + Rd[d + 2] * F[f + 6]
    e10 = Rd[d + 3] * F[f] + Rd[d + 4] * F[f + 1] + Rd[d + 5] * F[f + 2]
    e02 = Rd[d] * F[f + 8] + Rd[d + 1] * F[f + 9] + Rd[d + 2] * F[f + 10]
    e20 = Rd[d + 6] * F[f] + Rd[d + 7] * F[f + 1] + Rd[d + 8] * F[f + 2]
    e12 = Rd[d + 3] * F[f + 8] + Rd[d + 4] * F[f + 9] + Rd[d + 5] * F[f + 10]
    e21 = Rd[d + 6] * F[f + 4] + Rd[d + 7] * F[f + 5] + Rd[d + 8] * F[f + 6]
    vx = 0.5 * (e21 - e12)
    vy = 0.5 * (e02 - e20)
    vz = 0.5 * (e10 - e01)
    if form == FORM_SIN:
        e[0] = vx
        e[1] = vy
        e[2] = vz
        return
    sn = np.sqrt(vx * vx + vy * vy + vz * vz)
    cs = 0.5 * (e00 + e11 + e22 - 1.0)
    phi = np.arctan2(sn, cs)
    if cs > -0.9:
        f = 1.0 if sn < 1e-12 else phi / sn
        e[0] = vx * f
        e[1] = vy * f
        e[2] = vz * f
        return
    dd = 1.0 / (1.0 - cs)
    kxx = (e00 - cs) * dd
    kyy = (e11 - cs) * dd
    kzz = (e22 - cs) * dd
    if kxx >= kyy and kxx >= kzz:
        kx = np.sqrt(max(kxx, 0.0))
        ky = 0.5 * (e01 + e10) * dd / kx
        kz = 0.5 * (e02 + e20) * dd / kx
    elif kyy >= kzz:
        ky = np.sqrt(max(kyy, 0.0))
        kx = 0.5 * (e01 + e10) * dd / ky
        kz = 0.5 * (e12 + e21) * dd / ky
    else:
        kz = np.sqrt(max(kzz, 0.0))
        kx = 0.5 * (e02 + e20) * dd / kz
        ky = 0.5 * (e12 + e21) * dd / kz
    nk = np.sqrt(kx * kx + ky * ky + kz * kz)
    kx /= nk
    ky /= nk
    kz /= nk
    if kx * vx + ky * vy + kz * vz < 0.0:
        kx = -kx
        ky = -ky
        kz = -kz
    e[0] = kx * phi
    e[1] = ky * phi
    e[2] = kz * phi


def pose_rows(F, J, path, nseg, t, prm, A, b, diag, vd, wd, xr, eo, n):
    """A = J^T W J, b = J^T W x_r of the main task (stages/pose.py)."""
    desired(path, nseg, t, diag, vd, wd)
    e = 16 * n
    orientation_error(F, e, diag, D_RD, int(prm[P_EFORM]), eo)
    kp = prm[P_KP]
    ko = prm[P_KO]
    epn = 0.0
    eon = 0.0
    for i in range(3):
        ep = diag[D_PD + i] - F[e + 4 * i + 3]
        diag[D_EP + i] = ep
        diag[D_EO + i] = eo[i]
        diag[D_P + i] = F[e + 4 * i + 3]
        epn += ep * ep
        eon += eo[i] * eo[i]
        xr[i] = vd[i] + kp * ep
        xr[3 + i] = wd[i] + ko * eo[i]
    diag[D_EPN] = np.sqrt(epn)
    diag[D_EON] = np.sqrt(eon)
    for i in range(n):
        b[i] = 0.0
        for j in range(n):
            A[n * i + j] = 0.0
    row0 = 0 if prm[P_POSON] > 0.0 else 3
    row1 = 6 if prm[P_ORION] > 0.0 else 3
    for k in range(row0, row1):
        w = prm[P_WP + k]
        if w == 0.0:
            continue
        for i in range(n):
            wi = w * J[n * k + i]
            b[i] += wi * xr[k]
            for j in range(i, n):
                A[n * i + j] += wi * J[n * k + j]
    for i in range(n):
        for j in range(i):
            A[n * i + j] = A[n * j + i]


def joint_limit_rows(q, prm, blk, A, b, crit, n):
    """The soft joint-limit rows (stages/joint_limits.py); returns the rows added."""
    njl = 0
    jk = prm[P_JK]
    for i in range(n):
        wj = blk[B_JW * n + i]
        if wj <= 0.0:
            continue
        beta = blk[B_JBETA * n + i]
        lo = blk[B_JLO * n + i]
        hi = blk[B_JHI * n + i]
        qi = q[i]
        if qi < lo + beta:
            depth = lo + beta - qi
        elif qi > hi - beta:
            depth = hi - beta - qi
        else:
            continue
        x = abs(depth) / beta
        if x <= 0.0:
            s = 0.0
        elif x >= 1.0:
            s = 1.0
        else:
            s = x * x * (3.0 - 2.0 * x)
        w = wj * s
        if w <= 0.0:
            continue
        A[n * i + i] += w
        b[i] += w * jk * depth
        c = CRIT * njl
        crit[c] = C_JL
        crit[c + 1] = i
        crit[c + 2] = -1
        crit[c + 3] = depth
        crit[c + 4] = w
        crit[c + 5] = qi
        for k in range(6, CRIT):
            crit[c + k] = np.nan
        njl += 1
    return njl


def cholesky_solve(A, b, x, n):
    """x = A^-1 b for SPD A (n x n, overwritten by its factor); False if not SPD."""
    for j in range(n):
        s = A[n * j + j]
        for k in range(j):
            s -= A[n * j + k] * A[n * j + k]
        if not s > 0.0:
            return False
        d = np.sqrt(s)
        A[n * j + j] = d
        for i in range(j + 1, n):
            s = A[n * i + j]
            for k in range(j):
                s -= A[n * i + k] * A[n * j + k]
            A[n * i + j] = s / d
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= A[n * i + k] * x[k]
        x[i] = s / A[n * i + i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= A[n * k + i] * x[k]
        x[i] = s / A[n * i + i]
    return True


def fail(qd, diag, n, status):
    for k in range(n):
        qd[k] = np.nan
    diag[D_QDN] = np.nan
    diag[D_STATUS] = status
    return status


def pose_step(buf, idx, q, t):
    """q_dot at q (rad) and t (s) into the controller's buffer; returns the status."""
    n = idx[I_N]
    if q.shape[0] != n:
        return 4
    m = idx[I_M]
    no = idx[I_O]
    npair = idx[I_K]
    prm = buf[idx[I_PRM] :]
    blk = buf[idx[I_PRM] + P_SCALARS :]
    unsupported = (
        idx[I_NT] > 0 or idx[I_NLEV] > 1 or prm[P_DMODE] != 0.0 or prm[P_COND] > 0.0
        or prm[P_OON] > 0.0 or prm[P_LOON] > 0.0 or prm[P_SON] > 0.0 or prm[P_LSON] > 0.0
        or prm[P_SOLVER] > 0.0
    )  # fmt: skip
    if unsupported:
        return 9
    P = buf[idx[I_P] :]
    axes = buf[idx[I_AXES] :]
    jtype = buf[idx[I_PRM] + P_SCALARS + B_JTYPE * n :]
    path = buf[idx[I_PATH] :]
    # the scratch, as compiled/step.py cuts it
    w0 = idx[I_WS]
    oM = w0 + 16 * (n + 1)
    oJ = oM + 16
    oZ = oJ + 6 * n
    oO = oZ + 3 * n
    oA = oO + 3 * n
    ob = oA + n * n
    ox = ob + 2 * n
    ovd = ox + n + 36 + 6 + 18 + 10
    F = buf[w0:]
    M = buf[oM:]
    J = buf[oJ:]
    Z = buf[oZ:]
    O = buf[oO:]
    A = buf[oA:]
    b = buf[ob:]
    x = buf[ox:]
    vd = buf[ovd:]
    wd = buf[ovd + 3 :]
    xr = buf[ovd + 6 :]
    eo = buf[ovd + 12 :]
    out = idx[I_OUT]
    qd = buf[out:]
    diag = buf[out + n :]
    crit = buf[out + n + DIAG :]
    cmax = n + m * no + npair
    wvd = buf[idx[I_HWS] + MAXLEV * n * n + MAXLEV * n + 12 * n + 56 :]

    for i in range(n):
        if not np.isfinite(q[i]):
            return fail(qd, diag, n, 3)
    if not np.isfinite(t):
        return fail(qd, diag, n, 5)
    kinematics(P, axes, jtype, q, F, M, Z, O, J, n)
    pose_rows(F, J, path, idx[I_S], t, prm, A, b, diag, vd, wd, xr, eo, n)
    # fixed damping W_v (stages/damping.py, mode 0)
    diag[D_SMIN] = np.nan
    wvmax = 0.0
    for i in range(n):
        wv = blk[B_WV * n + i]
        A[n * i + i] += wv
        wvd[i] = wv
        if wv > wvmax:
            wvmax = wv
    diag[D_WV] = wvmax
    diag[D_CONDS] = np.nan
    diag[D_COND] = np.nan
    njl = joint_limit_rows(q, prm, blk, A, b, crit, n)
    diag[D_DOBS] = np.inf
    diag[D_DSELF] = np.inf
    diag[D_NACT] = njl
    diag[D_NJL] = njl
    diag[D_NOB] = 0
    diag[D_NSE] = 0
    diag[D_PEN] = 0.0
    for c in range(njl, cmax):
        crit[CRIT * c] = -1.0
    # the solve (stages/solve.py: solve_wdls)
    status = 0
    if not cholesky_solve(A, b, x, n):
        status = 1
    else:
        vs = 0.0
        if prm[P_VLIM] > 0.0:
            for i in range(n):
                ratio = abs(x[i]) / blk[B_VMAX * n + i]
                if ratio > vs:
                    vs = ratio
            if vs > 1.0:
                for i in range(n):
                    x[i] /= vs
        diag[D_VSCALE] = vs
    diag[D_RELAX] = 0.0
    diag[D_NLIM] = 0.0
    diag[D_NROWS] = 0.0
    diag[D_NLEV] = 1
    diag[D_LSOLVED] = 1
    if status != 0:
        return fail(qd, diag, n, status)
    qn = 0.0
    for i in range(n):
        qd[i] = x[i]
        qn += x[i] * x[i]
    if not np.isfinite(qn):
        return fail(qd, diag, n, 2)
    diag[D_QDN] = np.sqrt(qn)
    # the residual of the one level (step.py: _residuals)
    for lv in range(MAXLEV):
        diag[D_RES + lv] = 0.0
    for k in range(6):
        on = prm[P_POSON] > 0.0 if k < 3 else prm[P_ORION] > 0.0
        w = prm[P_WP + k]
        if not on or w == 0.0:
            continue
        d = -xr[k]
        for j in range(n):
            d += J[n * k + j] * x[j]
        diag[D_RES] += w * d * d
    for lv in range(MAXLEV):
        diag[D_RES + lv] = np.sqrt(diag[D_RES + lv])
    diag[D_STATUS] = 0
    return 0


def empty(buf, idx, q, t):
    """The call alone: the same arguments, nothing done."""
    return 0


def pose_loop(buf, idx, q, t, reps):
    """``reps`` steps in one call: the step's arithmetic without the call from Python."""
    s = 0
    for _ in range(reps):
        s = pose_step(buf, idx, q, t)
    return s
