# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False
"""The pose-only WDLS step of ``redundancy.compiled.step.step`` in Cython: ``pose_kernel.py``
with C types, typed memoryviews and ``nogil``. Same buffers, same arithmetic, same order."""

from libc.math cimport INFINITY, NAN, atan2, cos, fabs, isfinite, sin, sqrt
from libc.stdint cimport int64_t

# idx slots (compiled/step.py)
cdef enum:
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
cdef enum:
    P_WP = 0
    P_KP = 6
    P_KO = 7
    P_EFORM = 8
    P_DMODE = 9
    P_COND = 14
    P_SON = 18
    P_JK = 23
    P_OON = 24
    P_POSON = 25
    P_ORION = 26
    P_VLIM = 28
    P_SOLVER = 29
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
cdef enum:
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
cdef enum:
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


cdef void rotate_about(const double[::1] F, Py_ssize_t f, const double[::1] axes, Py_ssize_t a,
                       double q, double[::1] M) noexcept nogil:
    """M[:3, :3] = F_f[:3, :3] Rot(axes[a:a+3], q) (Rodrigues); F_f the 4x4 at F[f:]."""
    cdef double c = cos(q)
    cdef double s = sin(q)
    cdef double v = 1.0 - c
    cdef double ax = axes[a], ay = axes[a + 1], az = axes[a + 2]
    cdef double r00 = c + ax * ax * v
    cdef double r01 = ax * ay * v - az * s
    cdef double r02 = ax * az * v + ay * s
    cdef double r10 = ay * ax * v + az * s
    cdef double r11 = c + ay * ay * v
    cdef double r12 = ay * az * v - ax * s
    cdef double r20 = az * ax * v - ay * s
    cdef double r21 = az * ay * v + ax * s
    cdef double r22 = c + az * az * v
    cdef double x0, x1, x2
    cdef Py_ssize_t r
    for r in range(3):
        x0 = F[f + 4 * r]
        x1 = F[f + 4 * r + 1]
        x2 = F[f + 4 * r + 2]
        M[4 * r] = x0 * r00 + x1 * r10 + x2 * r20
        M[4 * r + 1] = x0 * r01 + x1 * r11 + x2 * r21
        M[4 * r + 2] = x0 * r02 + x1 * r12 + x2 * r22


cdef void kinematics(const double[::1] P, const double[::1] axes, const double[::1] jtype,
                     const double[::1] q, double[::1] F, double[::1] M, double[::1] Z,
                     double[::1] O, double[::1] J, Py_ssize_t n) noexcept nogil:
    """World frames F (n+1 4x4), joint axes Z and origins O (n x 3), the end effector's
    Jacobian J (6 x n), all row-major."""
    cdef Py_ssize_t i, k, r, c, f, p, R, e
    cdef double a0, a1, a2, m0, m1, m2, px, py, pz, zx, zy, zz, dx, dy, dz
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
            Z[3 * i + r] = (F[R] * axes[3 * i] + F[R + 1] * axes[3 * i + 1]
                            + F[R + 2] * axes[3 * i + 2])
            O[3 * i + r] = F[R + 3]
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


cdef void desired(const double[::1] path, Py_ssize_t nseg, double t, double[::1] diag,
                  double[::1] vd, double[::1] wd) noexcept nogil:
    """Desired position (diag[D_PD:]), rotation (diag[D_RD:], row-major), velocity vd and
    angular velocity wd at time t (compiled/pose.py: desired_into)."""
    cdef Py_ssize_t k = 0, g, i, j
    cdef double t0, t1, dur, s, sdot, dp, phi, theta, dtheta, sp, x, y
    cdef double kx, ky, kz, c, sn, v, r0, r1, r2
    cdef double g00, g01, g02, g10, g11, g12, g20, g21, g22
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
    if <int>path[g + SEG_MODE] == MODE_SLERP:
        theta = s * phi
        dtheta = phi
    else:
        sp = sin(phi)
        x = 1.0 - s * (1.0 - cos(phi))
        y = s * sp
        theta = atan2(y, x)
        dtheta = sp / (x * x + y * y)
    kx = path[g + SEG_K]
    ky = path[g + SEG_K + 1]
    kz = path[g + SEG_K + 2]
    wd[0] = kx * dtheta * sdot
    wd[1] = ky * dtheta * sdot
    wd[2] = kz * dtheta * sdot
    c = cos(theta)
    sn = sin(theta)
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


cdef void orientation_error(const double[::1] F, Py_ssize_t f, const double[::1] Rd,
                            Py_ssize_t d, int form, double[::1] e) noexcept nogil:
    """e (3) of the rotation F_f[:3, :3] towards Rd[d:d+9] (compiled/pose.py)."""
    cdef double e00 = Rd[d] * F[f] + Rd[d + 1] * F[f + 1] + Rd[d + 2] * F[f + 2]
    cdef double e11 = Rd[d + 3] * F[f + 4] + Rd[d + 4] * F[f + 5] + Rd[d + 5] * F[f + 6]
    cdef double e22 = Rd[d + 6] * F[f + 8] + Rd[d + 7] * F[f + 9] + Rd[d + 8] * F[f + 10]
    cdef double e01 = Rd[d] * F[f + 4] + Rd[d + 1] * F[f + 5] + Rd[d + 2] * F[f + 6]
    cdef double e10 = Rd[d + 3] * F[f] + Rd[d + 4] * F[f + 1] + Rd[d + 5] * F[f + 2]
    cdef double e02 = Rd[d] * F[f + 8] + Rd[d + 1] * F[f + 9] + Rd[d + 2] * F[f + 10]
    cdef double e20 = Rd[d + 6] * F[f] + Rd[d + 7] * F[f + 1] + Rd[d + 8] * F[f + 2]
    cdef double e12 = Rd[d + 3] * F[f + 8] + Rd[d + 4] * F[f + 9] + Rd[d + 5] * F[f + 10]
    cdef double e21 = Rd[d + 6] * F[f + 4] + Rd[d + 7] * F[f + 5] + Rd[d + 8] * F[f + 6]
    cdef double vx = 0.5 * (e21 - e12)
    cdef double vy = 0.5 * (e02 - e20)
    cdef double vz = 0.5 * (e10 - e01)
    cdef double sn, cs, phi, fac, dd, kxx, kyy, kzz, kx, ky, kz, nk
    if form == FORM_SIN:
        e[0] = vx
        e[1] = vy
        e[2] = vz
        return
    sn = sqrt(vx * vx + vy * vy + vz * vz)
    cs = 0.5 * (e00 + e11 + e22 - 1.0)
    phi = atan2(sn, cs)
    if cs > -0.9:
        fac = 1.0 if sn < 1e-12 else phi / sn
        e[0] = vx * fac
        e[1] = vy * fac
        e[2] = vz * fac
        return
    dd = 1.0 / (1.0 - cs)
    kxx = (e00 - cs) * dd
    kyy = (e11 - cs) * dd
    kzz = (e22 - cs) * dd
    if kxx >= kyy and kxx >= kzz:
        kx = sqrt(max(kxx, 0.0))
        ky = 0.5 * (e01 + e10) * dd / kx
        kz = 0.5 * (e02 + e20) * dd / kx
    elif kyy >= kzz:
        ky = sqrt(max(kyy, 0.0))
        kx = 0.5 * (e01 + e10) * dd / ky
        kz = 0.5 * (e12 + e21) * dd / ky
    else:
        kz = sqrt(max(kzz, 0.0))
        kx = 0.5 * (e02 + e20) * dd / kz
        ky = 0.5 * (e12 + e21) * dd / kz
    nk = sqrt(kx * kx + ky * ky + kz * kz)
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


cdef void pose_rows(const double[::1] F, const double[::1] J, const double[::1] path,
                    Py_ssize_t nseg, double t, const double[::1] prm, double[::1] A,
                    double[::1] b, double[::1] diag, double[::1] vd, double[::1] wd,
                    double[::1] xr, double[::1] eo, Py_ssize_t n) noexcept nogil:
    """A = J^T W J, b = J^T W x_r of the main task (stages/pose.py)."""
    cdef Py_ssize_t e = 16 * n, i, j, k, row0, row1
    cdef double kp, ko, epn = 0.0, eon = 0.0, ep, w, wi
    desired(path, nseg, t, diag, vd, wd)
    orientation_error(F, e, diag, D_RD, <int>prm[P_EFORM], eo)
    kp = prm[P_KP]
    ko = prm[P_KO]
    for i in range(3):
        ep = diag[D_PD + i] - F[e + 4 * i + 3]
        diag[D_EP + i] = ep
        diag[D_EO + i] = eo[i]
        diag[D_P + i] = F[e + 4 * i + 3]
        epn += ep * ep
        eon += eo[i] * eo[i]
        xr[i] = vd[i] + kp * ep
        xr[3 + i] = wd[i] + ko * eo[i]
    diag[D_EPN] = sqrt(epn)
    diag[D_EON] = sqrt(eon)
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


cdef Py_ssize_t joint_limit_rows(const double[::1] q, const double[::1] prm,
                                 const double[::1] blk, double[::1] A, double[::1] b,
                                 double[::1] crit, Py_ssize_t n) noexcept nogil:
    """The soft joint-limit rows (stages/joint_limits.py); returns the rows added."""
    cdef Py_ssize_t njl = 0, i, c, k
    cdef double jk = prm[P_JK], wj, beta, lo, hi, qi, depth, x, s, w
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
        x = fabs(depth) / beta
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
            crit[c + k] = NAN
        njl += 1
    return njl


cdef bint cholesky_solve(double[::1] A, const double[::1] b, double[::1] x,
                         Py_ssize_t n) noexcept nogil:
    """x = A^-1 b for SPD A (n x n, overwritten by its factor); False if not SPD."""
    cdef Py_ssize_t i, j, k
    cdef double s, d
    for j in range(n):
        s = A[n * j + j]
        for k in range(j):
            s -= A[n * j + k] * A[n * j + k]
        if not s > 0.0:
            return False
        d = sqrt(s)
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


cdef int fail(double[::1] qd, double[::1] diag, Py_ssize_t n, int status) noexcept nogil:
    cdef Py_ssize_t k
    for k in range(n):
        qd[k] = NAN
    diag[D_QDN] = NAN
    diag[D_STATUS] = status
    return status


cdef int step_nogil(double[::1] buf, const int64_t[::1] idx, const double[::1] q,
                    double t) noexcept nogil:
    cdef Py_ssize_t n = idx[I_N]
    if q.shape[0] != n:
        return 4
    cdef Py_ssize_t m = idx[I_M], no = idx[I_O], npair = idx[I_K]
    cdef double[::1] prm = buf[idx[I_PRM]:]
    cdef double[::1] blk = buf[idx[I_PRM] + P_SCALARS:]
    if (idx[I_NT] > 0 or idx[I_NLEV] > 1 or prm[P_DMODE] != 0.0 or prm[P_COND] > 0.0
            or prm[P_OON] > 0.0 or prm[P_LOON] > 0.0 or prm[P_SON] > 0.0
            or prm[P_LSON] > 0.0 or prm[P_SOLVER] > 0.0):
        return 9
    # the scratch, as compiled/step.py cuts it
    cdef Py_ssize_t w0 = idx[I_WS]
    cdef Py_ssize_t oM = w0 + 16 * (n + 1)
    cdef Py_ssize_t oJ = oM + 16
    cdef Py_ssize_t oZ = oJ + 6 * n
    cdef Py_ssize_t oO = oZ + 3 * n
    cdef Py_ssize_t oA = oO + 3 * n
    cdef Py_ssize_t ob = oA + n * n
    cdef Py_ssize_t ox = ob + 2 * n
    cdef Py_ssize_t ovd = ox + n + 36 + 6 + 18 + 10
    cdef Py_ssize_t out = idx[I_OUT]
    cdef double[::1] F = buf[w0:]
    cdef double[::1] M = buf[oM:]
    cdef double[::1] J = buf[oJ:]
    cdef double[::1] Z = buf[oZ:]
    cdef double[::1] O = buf[oO:]
    cdef double[::1] A = buf[oA:]
    cdef double[::1] b = buf[ob:]
    cdef double[::1] x = buf[ox:]
    cdef double[::1] vd = buf[ovd:]
    cdef double[::1] wd = buf[ovd + 3:]
    cdef double[::1] xr = buf[ovd + 6:]
    cdef double[::1] eo = buf[ovd + 12:]
    cdef double[::1] qd = buf[out:]
    cdef double[::1] diag = buf[out + n:]
    cdef double[::1] crit = buf[out + n + DIAG:]
    cdef double[::1] wvd = buf[idx[I_HWS] + MAXLEV * n * n + MAXLEV * n + 12 * n + 56:]
    cdef Py_ssize_t cmax = n + m * no + npair, i, j, k, c, lv, njl
    cdef double wv, wvmax, vs, ratio, qn, w, d
    cdef int status
    cdef bint on

    for i in range(n):
        if not isfinite(q[i]):
            return fail(qd, diag, n, 3)
    if not isfinite(t):
        return fail(qd, diag, n, 5)
    kinematics(buf[idx[I_P]:], buf[idx[I_AXES]:], blk[B_JTYPE * n:], q, F, M, Z, O, J, n)
    pose_rows(F, J, buf[idx[I_PATH]:], idx[I_S], t, prm, A, b, diag, vd, wd, xr, eo, n)
    # fixed damping W_v (stages/damping.py, mode 0)
    diag[D_SMIN] = NAN
    wvmax = 0.0
    for i in range(n):
        wv = blk[B_WV * n + i]
        A[n * i + i] += wv
        wvd[i] = wv
        if wv > wvmax:
            wvmax = wv
    diag[D_WV] = wvmax
    diag[D_CONDS] = NAN
    diag[D_COND] = NAN
    njl = joint_limit_rows(q, prm, blk, A, b, crit, n)
    diag[D_DOBS] = INFINITY
    diag[D_DSELF] = INFINITY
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
                ratio = fabs(x[i]) / blk[B_VMAX * n + i]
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
    if not isfinite(qn):
        return fail(qd, diag, n, 2)
    diag[D_QDN] = sqrt(qn)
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
        diag[D_RES + lv] = sqrt(diag[D_RES + lv])
    diag[D_STATUS] = 0
    return 0


def pose_step(double[::1] buf, const int64_t[::1] idx, const double[::1] q, double t):
    """q_dot at q (rad) and t (s) into the controller's buffer; returns the status."""
    return step_nogil(buf, idx, q, t)


def empty(double[::1] buf, const int64_t[::1] idx, const double[::1] q, double t):
    """The call alone: the same arguments, nothing done."""
    return 0


def pose_loop(double[::1] buf, const int64_t[::1] idx, const double[::1] q, double t,
              Py_ssize_t reps):
    """``reps`` steps in one call: the step's arithmetic without the call from Python."""
    cdef int s = 0
    cdef Py_ssize_t r
    with nogil:
        for r in range(reps):
            s = step_nogil(buf, idx, q, t)
    return s


def empty_object(buf, idx, q, t):
    """The floor of a Cython call: four untyped arguments, no buffer acquired."""
    return 0
