// The pose-only WDLS step of redundancy.compiled.step.step in C++17, bound with nanobind:
// pose_kernel.py on raw pointers. Same buffers, same arithmetic, same order.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace nb = nanobind;

namespace {

// idx slots (compiled/step.py)
enum : int64_t { I_N = 0, I_M = 1, I_O = 2, I_K = 3, I_S = 4, I_P = 5, I_AXES = 6, I_PATH = 8,
                 I_PRM = 10, I_WS = 11, I_OUT = 12, I_NT = 17, I_NLEV = 18, I_HWS = 19 };
// prm scalars (compiled/layout.py), then blocks of n
enum : int64_t { P_WP = 0, P_KP = 6, P_KO = 7, P_EFORM = 8, P_DMODE = 9, P_COND = 14,
                 P_SON = 18, P_JK = 23, P_OON = 24, P_POSON = 25, P_ORION = 26, P_VLIM = 28,
                 P_SOLVER = 29, P_LOON = 37, P_LSON = 41, P_SCALARS = 58 };
enum : int64_t { B_WV = 0, B_JLO = 1, B_JHI = 2, B_JBETA = 3, B_JW = 4, B_VMAX = 5,
                 B_JTYPE = 10 };
// diag
enum : int64_t { D_STATUS = 0, D_EP = 1, D_EO = 4, D_EPN = 7, D_EON = 8, D_COND = 9,
                 D_CONDS = 10, D_WV = 11, D_DOBS = 12, D_DSELF = 13, D_NACT = 14, D_QDN = 15,
                 D_PD = 16, D_RD = 19, D_P = 28, D_SMIN = 31, D_NJL = 32, D_NOB = 33,
                 D_NSE = 34, D_PEN = 35, D_VSCALE = 36, D_RELAX = 37, D_NLIM = 38,
                 D_NROWS = 39, D_NLEV = 42, D_LSOLVED = 43, D_RES = 44 };
constexpr int64_t MAXLEV = 4, DIAG = 48, CRIT = 11, C_JL = 0;
// path segment rows (compiled/pose.py)
enum : int64_t { SEG_T0 = 0, SEG_T1 = 1, SEG_P0 = 2, SEG_P1 = 5, SEG_R0 = 8, SEG_K = 17,
                 SEG_PHI = 20, SEG_MODE = 21, SEG = 22 };
constexpr int MODE_SLERP = 1, FORM_SIN = 0;
constexpr double NaN = std::numeric_limits<double>::quiet_NaN();
constexpr double Inf = std::numeric_limits<double>::infinity();

// M[:3, :3] = F[:3, :3] Rot(a, q) (Rodrigues); F a 4x4, row-major.
void rotate_about(const double* F, const double* a, double q, double* M) {
    const double c = std::cos(q), s = std::sin(q), v = 1.0 - c;
    const double ax = a[0], ay = a[1], az = a[2];
    const double r00 = c + ax * ax * v, r01 = ax * ay * v - az * s, r02 = ax * az * v + ay * s;
    const double r10 = ay * ax * v + az * s, r11 = c + ay * ay * v, r12 = ay * az * v - ax * s;
    const double r20 = az * ax * v - ay * s, r21 = az * ay * v + ax * s, r22 = c + az * az * v;
    for (int r = 0; r < 3; ++r) {
        const double x0 = F[4 * r], x1 = F[4 * r + 1], x2 = F[4 * r + 2];
        M[4 * r] = x0 * r00 + x1 * r10 + x2 * r20;
        M[4 * r + 1] = x0 * r01 + x1 * r11 + x2 * r21;
        M[4 * r + 2] = x0 * r02 + x1 * r12 + x2 * r22;
    }
}

// World frames F (n+1 4x4), joint axes Z and origins O (n x 3), the end effector's
// Jacobian J (6 x n), all row-major.
void kinematics(const double* P, const double* axes, const double* jtype, const double* q,
                double* F, double* M, double* Z, double* O, double* J, int64_t n) {
    for (int k = 0; k < 16; ++k) F[k] = P[k];
    for (int64_t i = 0; i < n; ++i) {
        const double* Fi = F + 16 * i;
        if (jtype[i] == 1.0) {  // prismatic: M = F_i Trans(a_i q_i)
            const double* a = axes + 3 * i;
            for (int r = 0; r < 3; ++r) {
                M[4 * r] = Fi[4 * r];
                M[4 * r + 1] = Fi[4 * r + 1];
                M[4 * r + 2] = Fi[4 * r + 2];
                M[4 * r + 3] = Fi[4 * r + 3] + q[i] * (Fi[4 * r] * a[0] + Fi[4 * r + 1] * a[1] +
                                                       Fi[4 * r + 2] * a[2]);
            }
        } else {
            rotate_about(Fi, axes + 3 * i, q[i], M);
            M[3] = Fi[3];
            M[7] = Fi[7];
            M[11] = Fi[11];
        }
        const double* Pn = P + 16 * (i + 1);
        double* Fo = F + 16 * (i + 1);
        for (int r = 0; r < 3; ++r) {
            const double m0 = M[4 * r], m1 = M[4 * r + 1], m2 = M[4 * r + 2];
            for (int c = 0; c < 4; ++c) Fo[4 * r + c] = m0 * Pn[c] + m1 * Pn[4 + c] + m2 * Pn[8 + c];
            Fo[4 * r + 3] += M[4 * r + 3];
        }
        Fo[12] = 0.0;
        Fo[13] = 0.0;
        Fo[14] = 0.0;
        Fo[15] = 1.0;
    }
    for (int64_t i = 0; i < n; ++i) {
        const double* a = axes + 3 * i;
        for (int r = 0; r < 3; ++r) {
            const double* R = F + 16 * i + 4 * r;
            Z[3 * i + r] = R[0] * a[0] + R[1] * a[1] + R[2] * a[2];
            O[3 * i + r] = R[3];
        }
    }
    const double* pe = F + 16 * n;
    const double px = pe[3], py = pe[7], pz = pe[11];
    for (int64_t k = 0; k < n; ++k) {
        const double zx = Z[3 * k], zy = Z[3 * k + 1], zz = Z[3 * k + 2];
        if (jtype[k] == 1.0) {
            J[k] = zx;
            J[n + k] = zy;
            J[2 * n + k] = zz;
            J[3 * n + k] = 0.0;
            J[4 * n + k] = 0.0;
            J[5 * n + k] = 0.0;
            continue;
        }
        const double dx = px - O[3 * k], dy = py - O[3 * k + 1], dz = pz - O[3 * k + 2];
        J[k] = zy * dz - zz * dy;
        J[n + k] = zz * dx - zx * dz;
        J[2 * n + k] = zx * dy - zy * dx;
        J[3 * n + k] = zx;
        J[4 * n + k] = zy;
        J[5 * n + k] = zz;
    }
}

// Desired position (diag[D_PD:]), rotation (diag[D_RD:], row-major), velocity vd and
// angular velocity wd at time t (compiled/pose.py: desired_into).
void desired(const double* path, int64_t nseg, double t, double* diag, double* vd, double* wd) {
    int64_t k = 0;
    while (k < nseg - 1 && t >= path[SEG * k + SEG_T1]) ++k;
    const double* g = path + SEG * k;
    const double t0 = g[SEG_T0], t1 = g[SEG_T1], dur = t1 - t0;
    double s, sdot;
    if (dur > 0.0) {
        s = (t - t0) / dur;
        sdot = 1.0 / dur;
    } else {
        s = 1.0;
        sdot = 0.0;
    }
    if (s < 0.0) {
        s = 0.0;
        sdot = 0.0;
    } else if (s >= 1.0) {
        s = 1.0;
        sdot = 0.0;
    }
    for (int i = 0; i < 3; ++i) {
        const double dp = g[SEG_P1 + i] - g[SEG_P0 + i];
        diag[D_PD + i] = g[SEG_P0 + i] + s * dp;
        vd[i] = dp * sdot;
    }
    const double phi = g[SEG_PHI];
    double theta, dtheta;
    if (static_cast<int>(g[SEG_MODE]) == MODE_SLERP) {
        theta = s * phi;
        dtheta = phi;
    } else {
        const double sp = std::sin(phi), x = 1.0 - s * (1.0 - std::cos(phi)), y = s * sp;
        theta = std::atan2(y, x);
        dtheta = sp / (x * x + y * y);
    }
    const double kx = g[SEG_K], ky = g[SEG_K + 1], kz = g[SEG_K + 2];
    wd[0] = kx * dtheta * sdot;
    wd[1] = ky * dtheta * sdot;
    wd[2] = kz * dtheta * sdot;
    const double c = std::cos(theta), sn = std::sin(theta), v = 1.0 - c;
    const double g00 = c + kx * kx * v, g01 = kx * ky * v - kz * sn, g02 = kx * kz * v + ky * sn;
    const double g10 = ky * kx * v + kz * sn, g11 = c + ky * ky * v, g12 = ky * kz * v - kx * sn;
    const double g20 = kz * kx * v - ky * sn, g21 = kz * ky * v + kx * sn, g22 = c + kz * kz * v;
    for (int j = 0; j < 3; ++j) {
        const double r0 = g[SEG_R0 + j], r1 = g[SEG_R0 + 3 + j], r2 = g[SEG_R0 + 6 + j];
        diag[D_RD + j] = g00 * r0 + g01 * r1 + g02 * r2;
        diag[D_RD + 3 + j] = g10 * r0 + g11 * r1 + g12 * r2;
        diag[D_RD + 6 + j] = g20 * r0 + g21 * r1 + g22 * r2;
    }
}

// e (3) of the rotation R (the 3x3 of a row-major 4x4) towards Rd (3x3, row-major).
void orientation_error(const double* R, const double* Rd, int form, double* e) {
    const double e00 = Rd[0] * R[0] + Rd[1] * R[1] + Rd[2] * R[2];
    const double e11 = Rd[3] * R[4] + Rd[4] * R[5] + Rd[5] * R[6];
    const double e22 = Rd[6] * R[8] + Rd[7] * R[9] + Rd[8] * R[10];
    const double e01 = Rd[0] * R[4] + Rd[1] * R[5] + Rd[2] * R[6];
    const double e10 = Rd[3] * R[0] + Rd[4] * R[1] + Rd[5] * R[2];
    const double e02 = Rd[0] * R[8] + Rd[1] * R[9] + Rd[2] * R[10];
    const double e20 = Rd[6] * R[0] + Rd[7] * R[1] + Rd[8] * R[2];
    const double e12 = Rd[3] * R[8] + Rd[4] * R[9] + Rd[5] * R[10];
    const double e21 = Rd[6] * R[4] + Rd[7] * R[5] + Rd[8] * R[6];
    const double vx = 0.5 * (e21 - e12), vy = 0.5 * (e02 - e20), vz = 0.5 * (e10 - e01);
    if (form == FORM_SIN) {
        e[0] = vx;
        e[1] = vy;
        e[2] = vz;
        return;
    }
    const double sn = std::sqrt(vx * vx + vy * vy + vz * vz);
    const double cs = 0.5 * (e00 + e11 + e22 - 1.0);
    const double phi = std::atan2(sn, cs);
    if (cs > -0.9) {
        const double f = sn < 1e-12 ? 1.0 : phi / sn;
        e[0] = vx * f;
        e[1] = vy * f;
        e[2] = vz * f;
        return;
    }
    const double d = 1.0 / (1.0 - cs);
    const double kxx = (e00 - cs) * d, kyy = (e11 - cs) * d, kzz = (e22 - cs) * d;
    double kx, ky, kz;
    if (kxx >= kyy && kxx >= kzz) {
        kx = std::sqrt(std::max(kxx, 0.0));
        ky = 0.5 * (e01 + e10) * d / kx;
        kz = 0.5 * (e02 + e20) * d / kx;
    } else if (kyy >= kzz) {
        ky = std::sqrt(std::max(kyy, 0.0));
        kx = 0.5 * (e01 + e10) * d / ky;
        kz = 0.5 * (e12 + e21) * d / ky;
    } else {
        kz = std::sqrt(std::max(kzz, 0.0));
        kx = 0.5 * (e02 + e20) * d / kz;
        ky = 0.5 * (e12 + e21) * d / kz;
    }
    const double nk = std::sqrt(kx * kx + ky * ky + kz * kz);
    kx /= nk;
    ky /= nk;
    kz /= nk;
    if (kx * vx + ky * vy + kz * vz < 0.0) {
        kx = -kx;
        ky = -ky;
        kz = -kz;
    }
    e[0] = kx * phi;
    e[1] = ky * phi;
    e[2] = kz * phi;
}

// A = J^T W J, b = J^T W x_r of the main task (stages/pose.py).
void pose_rows(const double* F, const double* J, const double* path, int64_t nseg, double t,
               const double* prm, double* A, double* b, double* diag, double* vd, double* wd,
               double* xr, double* eo, int64_t n) {
    desired(path, nseg, t, diag, vd, wd);
    const double* Fe = F + 16 * n;
    orientation_error(Fe, diag + D_RD, static_cast<int>(prm[P_EFORM]), eo);
    const double kp = prm[P_KP], ko = prm[P_KO];
    double epn = 0.0, eon = 0.0;
    for (int i = 0; i < 3; ++i) {
        const double ep = diag[D_PD + i] - Fe[4 * i + 3];
        diag[D_EP + i] = ep;
        diag[D_EO + i] = eo[i];
        diag[D_P + i] = Fe[4 * i + 3];
        epn += ep * ep;
        eon += eo[i] * eo[i];
        xr[i] = vd[i] + kp * ep;
        xr[3 + i] = wd[i] + ko * eo[i];
    }
    diag[D_EPN] = std::sqrt(epn);
    diag[D_EON] = std::sqrt(eon);
    for (int64_t i = 0; i < n; ++i) {
        b[i] = 0.0;
        for (int64_t j = 0; j < n; ++j) A[n * i + j] = 0.0;
    }
    const int row0 = prm[P_POSON] > 0.0 ? 0 : 3, row1 = prm[P_ORION] > 0.0 ? 6 : 3;
    for (int k = row0; k < row1; ++k) {
        const double w = prm[P_WP + k];
        if (w == 0.0) continue;
        for (int64_t i = 0; i < n; ++i) {
            const double wi = w * J[n * k + i];
            b[i] += wi * xr[k];
            for (int64_t j = i; j < n; ++j) A[n * i + j] += wi * J[n * k + j];
        }
    }
    for (int64_t i = 0; i < n; ++i)
        for (int64_t j = 0; j < i; ++j) A[n * i + j] = A[n * j + i];
}

// The soft joint-limit rows (stages/joint_limits.py); returns the rows added.
int64_t joint_limit_rows(const double* q, const double* prm, const double* blk, double* A,
                         double* b, double* crit, int64_t n) {
    int64_t njl = 0;
    const double jk = prm[P_JK];
    for (int64_t i = 0; i < n; ++i) {
        const double wj = blk[B_JW * n + i];
        if (wj <= 0.0) continue;
        const double beta = blk[B_JBETA * n + i], lo = blk[B_JLO * n + i];
        const double hi = blk[B_JHI * n + i], qi = q[i];
        double depth;
        if (qi < lo + beta)
            depth = lo + beta - qi;
        else if (qi > hi - beta)
            depth = hi - beta - qi;
        else
            continue;
        const double x = std::abs(depth) / beta;
        const double s = x <= 0.0 ? 0.0 : (x >= 1.0 ? 1.0 : x * x * (3.0 - 2.0 * x));
        const double w = wj * s;
        if (w <= 0.0) continue;
        A[n * i + i] += w;
        b[i] += w * jk * depth;
        double* row = crit + CRIT * njl;
        row[0] = C_JL;
        row[1] = static_cast<double>(i);
        row[2] = -1;
        row[3] = depth;
        row[4] = w;
        row[5] = qi;
        for (int64_t k = 6; k < CRIT; ++k) row[k] = NaN;
        ++njl;
    }
    return njl;
}

// x = A^-1 b for SPD A (n x n, overwritten by its factor); false if not SPD.
bool cholesky_solve(double* A, const double* b, double* x, int64_t n) {
    for (int64_t j = 0; j < n; ++j) {
        double s = A[n * j + j];
        for (int64_t k = 0; k < j; ++k) s -= A[n * j + k] * A[n * j + k];
        if (!(s > 0.0)) return false;
        const double d = std::sqrt(s);
        A[n * j + j] = d;
        for (int64_t i = j + 1; i < n; ++i) {
            s = A[n * i + j];
            for (int64_t k = 0; k < j; ++k) s -= A[n * i + k] * A[n * j + k];
            A[n * i + j] = s / d;
        }
    }
    for (int64_t i = 0; i < n; ++i) {
        double s = b[i];
        for (int64_t k = 0; k < i; ++k) s -= A[n * i + k] * x[k];
        x[i] = s / A[n * i + i];
    }
    for (int64_t i = n - 1; i >= 0; --i) {
        double s = x[i];
        for (int64_t k = i + 1; k < n; ++k) s -= A[n * k + i] * x[k];
        x[i] = s / A[n * i + i];
    }
    return true;
}

int fail(double* qd, double* diag, int64_t n, int status) {
    for (int64_t k = 0; k < n; ++k) qd[k] = NaN;
    diag[D_QDN] = NaN;
    diag[D_STATUS] = status;
    return status;
}

int pose_step(double* buf, const int64_t* idx, const double* q, int64_t nq, double t) {
    const int64_t n = idx[I_N];
    if (nq != n) return 4;
    const int64_t m = idx[I_M], no = idx[I_O], npair = idx[I_K];
    const double* prm = buf + idx[I_PRM];
    const double* blk = prm + P_SCALARS;
    if (idx[I_NT] > 0 || idx[I_NLEV] > 1 || prm[P_DMODE] != 0.0 || prm[P_COND] > 0.0 ||
        prm[P_OON] > 0.0 || prm[P_LOON] > 0.0 || prm[P_SON] > 0.0 || prm[P_LSON] > 0.0 ||
        prm[P_SOLVER] > 0.0)
        return 9;
    // the scratch, as compiled/step.py cuts it
    double* F = buf + idx[I_WS];
    double* M = F + 16 * (n + 1);
    double* J = M + 16;
    double* Z = J + 6 * n;
    double* O = Z + 3 * n;
    double* A = O + 3 * n;
    double* b = A + n * n;
    double* x = b + 2 * n;
    double* vd = x + n + 36 + 6 + 18 + 10;
    double* wd = vd + 3;
    double* xr = vd + 6;
    double* eo = vd + 12;
    double* qd = buf + idx[I_OUT];
    double* diag = qd + n;
    double* crit = diag + DIAG;
    double* wvd = buf + idx[I_HWS] + MAXLEV * n * n + MAXLEV * n + 12 * n + 56;
    const int64_t cmax = n + m * no + npair;

    for (int64_t i = 0; i < n; ++i)
        if (!std::isfinite(q[i])) return fail(qd, diag, n, 3);
    if (!std::isfinite(t)) return fail(qd, diag, n, 5);
    kinematics(buf + idx[I_P], buf + idx[I_AXES], blk + B_JTYPE * n, q, F, M, Z, O, J, n);
    pose_rows(F, J, buf + idx[I_PATH], idx[I_S], t, prm, A, b, diag, vd, wd, xr, eo, n);
    // fixed damping W_v (stages/damping.py, mode 0)
    diag[D_SMIN] = NaN;
    double wvmax = 0.0;
    for (int64_t i = 0; i < n; ++i) {
        const double wv = blk[B_WV * n + i];
        A[n * i + i] += wv;
        wvd[i] = wv;
        if (wv > wvmax) wvmax = wv;
    }
    diag[D_WV] = wvmax;
    diag[D_CONDS] = NaN;
    diag[D_COND] = NaN;
    const int64_t njl = joint_limit_rows(q, prm, blk, A, b, crit, n);
    diag[D_DOBS] = Inf;
    diag[D_DSELF] = Inf;
    diag[D_NACT] = static_cast<double>(njl);
    diag[D_NJL] = static_cast<double>(njl);
    diag[D_NOB] = 0;
    diag[D_NSE] = 0;
    diag[D_PEN] = 0.0;
    for (int64_t c = njl; c < cmax; ++c) crit[CRIT * c] = -1.0;
    // the solve (stages/solve.py: solve_wdls)
    int status = 0;
    if (!cholesky_solve(A, b, x, n)) {
        status = 1;
    } else {
        double vs = 0.0;
        if (prm[P_VLIM] > 0.0) {
            for (int64_t i = 0; i < n; ++i) {
                const double ratio = std::abs(x[i]) / blk[B_VMAX * n + i];
                if (ratio > vs) vs = ratio;
            }
            if (vs > 1.0)
                for (int64_t i = 0; i < n; ++i) x[i] /= vs;
        }
        diag[D_VSCALE] = vs;
    }
    diag[D_RELAX] = 0.0;
    diag[D_NLIM] = 0.0;
    diag[D_NROWS] = 0.0;
    diag[D_NLEV] = 1;
    diag[D_LSOLVED] = 1;
    if (status != 0) return fail(qd, diag, n, status);
    double qn = 0.0;
    for (int64_t i = 0; i < n; ++i) {
        qd[i] = x[i];
        qn += x[i] * x[i];
    }
    if (!std::isfinite(qn)) return fail(qd, diag, n, 2);
    diag[D_QDN] = std::sqrt(qn);
    // the residual of the one level (step.py: _residuals)
    for (int64_t lv = 0; lv < MAXLEV; ++lv) diag[D_RES + lv] = 0.0;
    for (int k = 0; k < 6; ++k) {
        const bool on = k < 3 ? prm[P_POSON] > 0.0 : prm[P_ORION] > 0.0;
        const double w = prm[P_WP + k];
        if (!on || w == 0.0) continue;
        double d = -xr[k];
        for (int64_t j = 0; j < n; ++j) d += J[n * k + j] * x[j];
        diag[D_RES] += w * d * d;
    }
    for (int64_t lv = 0; lv < MAXLEV; ++lv) diag[D_RES + lv] = std::sqrt(diag[D_RES + lv]);
    diag[D_STATUS] = 0;
    return 0;
}

using Vec = nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using CVec = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using IVec = nb::ndarray<const int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

}  // namespace

NB_MODULE(pose_nb, m) {
    m.def(
        "pose_step",
        [](Vec buf, IVec idx, CVec q, double t) {
            return pose_step(buf.data(), idx.data(), q.data(), static_cast<int64_t>(q.shape(0)), t);
        },
        nb::arg("buf"), nb::arg("idx"), nb::arg("q"), nb::arg("t"),
        "q_dot at q (rad) and t (s) into the controller's buffer; returns the status.");
    m.def("empty", [](Vec, IVec, CVec, double) { return 0; }, "The call alone.");
    m.def(
        "pose_loop",
        [](Vec buf, IVec idx, CVec q, double t, int64_t reps) {
            int s = 0;
            nb::gil_scoped_release nogil;
            for (int64_t r = 0; r < reps; ++r)
                s = pose_step(buf.data(), idx.data(), q.data(), static_cast<int64_t>(q.shape(0)), t);
            return s;
        },
        "reps steps in one call: the arithmetic without the call from Python.");
}
