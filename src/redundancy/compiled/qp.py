"""Dense convex QP for the control step: a dual active-set method (Goldfarb-Idnani).

Solves ::

    minimise   1/2 x^T H x + g^T x
    subject to lbx <= x <= ubx          (simple bounds, nv of them)
               lb  <= C x <= ub         (general rows, the first m rows of C)

for symmetric positive definite H (only its lower triangle is read). Bounds may be
-inf/+inf (one-sided or absent) or equal (lb = ub: an equality, whose multiplier is free).

Algorithm (Goldfarb & Idnani 1983, "A numerically stable dual method for solving strictly
convex quadratic programs"): start from the unconstrained minimum x = -H^-1 g, which is
dual feasible; repeatedly pick the most violated constraint (violation divided by the row
norm) and move primal and dual along the directions that keep the active constraints
active, until the new constraint is satisfied (full step: it joins the active set) or an
active multiplier reaches zero (partial step: that constraint leaves). The factorisation is
J = L^-T Q with H = L L^T and L^-1 N = Q [R; 0] (N the active normals); adding a constraint
is a sweep of Givens rotations on J, dropping one restores R's triangle with Givens
rotations on R and J. A new normal that is linearly dependent on the active ones (the part
of J^T n outside the active range is below the tolerance) gives a pure dual step that drops
a constraint; if no active inequality multiplier can decrease, the dual is unbounded, i.e.
the QP is primal infeasible (status 1). The dual objective rises at every step, so the
active set never repeats; max_iter bounds the work anyway. At the end one Newton correction
on the final active set (from the residuals of the data) removes the error of the
step-by-step updates and of the explicit inverse in J.

Sign convention of the multipliers ``lam`` (bounds first, then rows): positive when the
upper side is active, negative when the lower side is active, 0 when inactive, so that at
the optimum ::

    H x + g + lam[:nv] + C[:m]^T lam[nv:nv+m] = 0

(the convention of daqp and of qpsolvers' ``z_box``/``z``). An equality's multiplier may
have either sign.

Tolerances (all relative): a constraint counts as violated when its residual is below
-1e-11 (|b| + |n| |x|); a normal is linearly dependent on the active ones when
|J2^T n| <= 1e-10 |J|_F |n|; a dual direction component r_j counts as positive above
1e-12 max|r|.

After a call, ``iws[0]`` holds the number of active constraints (equalities included;
an active constraint may have a zero multiplier) and ``iws[1]`` the number of iterations.
``solve_qp`` allocates nothing: every buffer is a slice of ``fws``/``iws``.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .views import view2

OPTIMAL = 0
INFEASIBLE = 1
MAX_ITER = 2
NOT_CONVEX = 3
BAD_INPUT = 4

EPS_FEAS = 1e-11  # violation, relative to |b| + |n| |x|
EPS_DEP = 1e-10  # linear dependence, relative to |J|_F |n|
EPS_R = 1e-12  # positive dual direction, relative to max |r|
# reassociation lets LLVM vectorise the dot products; NaN/inf semantics stay (no nnan/ninf)
FASTMATH = {"reassoc", "contract"}


@nb.njit(cache=True)
def qp_workspace_size(nv: int, m: int) -> tuple[int, int]:
    """(floats, ints) of the workspaces ``solve_qp`` needs for nv variables and m rows."""
    return 2 * nv * nv + 5 * nv + 1 + m, 2 + 3 * nv + m


@nb.njit(cache=True)
def _finish(q, it, A, S, u, lam, iws):
    for i in range(lam.shape[0]):
        lam[i] = 0.0
    for j in range(q):
        lam[A[j]] = -S[j] * u[j]
    iws[0] = q
    iws[1] = it


@nb.njit(cache=True)
def _bad_float(v):
    return not (v - v == 0.0)  # NaN or +-inf


@nb.njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _correct(q, A, S, JT, R, H, g, C, lbx, ubx, lb, ub, x, u, r1, a, d, w):
    """One Newton correction of (x, u) on the equality QP of the active set, from the factors.

    Residuals r1 = -(H x + g - N u), r2 = b+ - N^T x (N the signed active normals). With
    L^T dx = Q1 a + Q2 c: R^T a = r2, c = J2^T r1, R du = a - J1^T r1, dx = J1 a + J2 c.
    From the dual active-set iterate this is one step of iterative refinement: it removes the
    error of the explicit inverse in J and of the step-by-step updates (cond(H) eps |x|).
    """
    nv = x.shape[0]
    for i in range(nv):
        s = -g[i]
        for k in range(i + 1):
            s -= H[i, k] * x[k]
        for k in range(i + 1, nv):
            s -= H[k, i] * x[k]  # lower triangle only
        r1[i] = s
    for j in range(q):
        i = A[j]
        cu = u[j] * S[j]
        if i < nv:
            r1[i] += cu
            b = lbx[i] if S[j] > 0 else ubx[i]
            v = x[i]
        else:
            b = lb[i - nv] if S[j] > 0 else ub[i - nv]
            v = 0.0
            for k in range(nv):
                ck = C[i - nv, k]
                r1[k] += cu * ck
                v += ck * x[k]
        s = S[j] * (b - v)
        for k in range(j):
            s -= R[k, j] * a[k]
        a[j] = s / R[j, j]
    for j in range(nv):
        s = 0.0
        for i in range(nv):
            s += JT[j, i] * r1[i]
        d[j] = s
    for j in range(nv):
        c = a[j] if j < q else d[j]
        for i in range(nv):
            x[i] += JT[j, i] * c
    for j in range(q - 1, -1, -1):
        s = a[j] - d[j]
        for k in range(j + 1, q):
            s -= R[j, k] * w[k]
        w[j] = s / R[j, j]
        u[j] += w[j]


@nb.njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def solve_qp(H, g, lbx, ubx, C, lb, ub, m, x, lam, fws, iws, max_iter) -> int:
    """Solve the QP above; returns the status (0 optimal, 1 infeasible, 2 max_iter reached,
    3 H not positive definite, 4 bad shapes or NaN/inf where not allowed).

    H (nv, nv) SPD (lower triangle read, not modified); g (nv,); lbx, ubx (nv,) may hold
    +-inf; C (mcap, nv), lb, ub (mcap,): only the first m rows are used; x (nv,) receives
    the solution (for status 1 and 2, the last iterate, which satisfies the constraints
    active so far; for 3, for 1 from the bound checks and for 4 from NaN/inf, zeros; a
    bad shape returns 4 before touching x and lam); lam (>= nv + m,) the multipliers (sign
    convention in the module docstring; entries past nv + m are zeroed); fws (float64), iws
    (int64) of at least ``qp_workspace_size(nv, m)``. Units are the caller's (x in rad/s
    for the step).
    """
    nv = H.shape[0]
    if nv < 1 or H.shape[1] != nv or g.shape[0] != nv or lbx.shape[0] != nv:
        return BAD_INPUT
    if ubx.shape[0] != nv or x.shape[0] != nv or m < 0 or C.shape[0] < m:
        return BAD_INPUT
    if (m > 0 and C.shape[1] != nv) or lb.shape[0] < m or ub.shape[0] < m:
        return BAD_INPUT
    if lam.shape[0] < nv + m or max_iter < 0:
        return BAD_INPUT
    nf, ni = qp_workspace_size(nv, m)
    if fws.shape[0] < nf or iws.shape[0] < ni:
        return BAD_INPUT
    nn = nv * nv
    JT = view2(fws[0:nn], nv, nv)  # J^T: row j is column j of J
    R = view2(fws[nn : 2 * nn], nv, nv)  # first L (Cholesky), then R (upper, q x q)
    o = 2 * nn
    d = fws[o : o + nv]
    z = fws[o + nv : o + 2 * nv]
    r = fws[o + 2 * nv : o + 3 * nv]
    u = fws[o + 3 * nv : o + 4 * nv + 1]
    du = fws[o + 4 * nv + 1 : o + 5 * nv + 1]  # multiplier correction
    rn = fws[o + 5 * nv + 1 : o + 5 * nv + 1 + m]  # row norms
    A = iws[2 : 2 + nv]  # active constraint indices (bounds 0..nv-1, rows nv..)
    S = iws[2 + nv : 2 + 2 * nv]  # their sides: +1 lower, -1 upper
    act = iws[2 + 2 * nv : 2 + 3 * nv + m]  # 1 if constraint i is active
    for i in range(nv):
        x[i] = 0.0
    for i in range(lam.shape[0]):
        lam[i] = 0.0
    iws[0] = 0
    iws[1] = 0

    # --- input checks: NaN anywhere, inf in H, g, C; bounds that admit no point
    for i in range(nv):
        if _bad_float(g[i]) or lbx[i] != lbx[i] or ubx[i] != ubx[i]:
            return BAD_INPUT
        for j in range(i + 1):
            if _bad_float(H[i, j]):
                return BAD_INPUT
    for k in range(m):
        if lb[k] != lb[k] or ub[k] != ub[k]:
            return BAD_INPUT
        s = 0.0
        for j in range(nv):
            c = C[k, j]
            if _bad_float(c):
                return BAD_INPUT
            s += c * c
        rn[k] = np.sqrt(s)
    infeasible = False
    for i in range(nv):
        if lbx[i] > ubx[i] or lbx[i] == np.inf or ubx[i] == -np.inf:
            infeasible = True
    for k in range(m):
        if lb[k] > ub[k] or lb[k] == np.inf or ub[k] == -np.inf:
            infeasible = True
        elif rn[k] == 0.0 and (lb[k] > 0.0 or ub[k] < 0.0):
            infeasible = True  # 0 x in [lb, ub] excludes 0
    if infeasible:
        return INFEASIBLE

    # --- Cholesky H = L L^T into R's storage
    L = R
    for j in range(nv):
        s = H[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return NOT_CONVEX
        dj = np.sqrt(s)
        L[j, j] = dj
        wj = 1.0 / dj
        for i in range(j + 1, nv):
            s = H[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s * wj
    # --- J^T = L^-1 (lower triangular), by forward substitution on the identity
    for i in range(nv):
        for j in range(nv):
            JT[i, j] = 0.0
    for i in range(nv):  # row i of L^-1 = (e_i - sum_k<i L[i, k] row k) / L[i, i]
        for k in range(i):
            lik = L[i, k]
            for j in range(k + 1):
                JT[i, j] -= lik * JT[k, j]
        JT[i, i] = 1.0
        w = 1.0 / L[i, i]
        for j in range(i + 1):
            JT[i, j] *= w
    jn = 0.0
    for i in range(nv):
        for j in range(i + 1):
            jn += JT[i, j] * JT[i, j]
    jn = np.sqrt(jn)  # |J|_F, invariant under the rotations
    # --- unconstrained minimum x = -J J^T g
    for i in range(nv):
        s = 0.0
        for k in range(i + 1):
            s += JT[i, k] * g[k]
        d[i] = s
    for k in range(nv):
        x[k] = 0.0
    for i in range(nv):
        di = d[i]
        for k in range(i + 1):
            x[k] -= JT[i, k] * di
    for i in range(nv + m):
        act[i] = 0

    q = 0
    it = 0
    refined = False
    while True:
        # --- step 1: the most violated inactive constraint (violation / row norm)
        xs = 0.0
        for i in range(nv):
            xs += x[i] * x[i]
        xs = np.sqrt(xs)
        p = -1
        side = 0
        best = 0.0
        for i in range(nv):
            if act[i] != 0:
                continue
            lo = lbx[i]
            hi = ubx[i]
            v = x[i]
            if lo > -np.inf:
                e = v - lo
                if e < -EPS_FEAS * (abs(lo) + xs) and e < best:
                    best = e
                    p = i
                    side = 1
            if hi < np.inf:
                e = hi - v
                if e < -EPS_FEAS * (abs(hi) + xs) and e < best:
                    best = e
                    p = i
                    side = -1
        for k in range(m):
            if act[nv + k] != 0 or rn[k] == 0.0:
                continue
            v = 0.0
            for j in range(nv):
                v += C[k, j] * x[j]
            lo = lb[k]
            hi = ub[k]
            w = 1.0 / rn[k]
            if lo > -np.inf:
                e = v - lo
                if e < -EPS_FEAS * (abs(lo) + rn[k] * xs) and e * w < best:
                    best = e * w
                    p = nv + k
                    side = 1
            if hi < np.inf:
                e = hi - v
                if e < -EPS_FEAS * (abs(hi) + rn[k] * xs) and e * w < best:
                    best = e * w
                    p = nv + k
                    side = -1
        if p < 0:
            if refined:
                _finish(q, it, A, S, u, lam, iws)
                return OPTIMAL
            # x and u were updated step by step (and x = -J J^T g carries the error of the
            # explicit inverse): one Newton correction on the final active set, from the
            # residuals of the data, then check the inactive constraints once more
            _correct(q, A, S, JT, R, H, g, C, lbx, ubx, lb, ub, x, u, z, r, d, du)
            refined = True
            continue
        refined = False
        if p < nv:
            pnorm = 1.0
            b = lbx[p] if side > 0 else ubx[p]
        else:
            pnorm = rn[p - nv]
            b = lb[p - nv] if side > 0 else ub[p - nv]
        u[q] = 0.0
        d_ok = False

        # --- step 2: move until p is satisfied (add it) or an active multiplier hits 0
        while True:
            if it >= max_iter:
                _finish(q, it, A, S, u, lam, iws)
                return MAX_ITER
            it += 1
            # d = J^T n+ with n+ = side * n_p (after a drop it is already rotated along)
            if d_ok:
                pass
            elif p < nv:
                for j in range(nv):
                    d[j] = side * JT[j, p]
            else:
                kp = p - nv
                for j in range(nv):
                    s = 0.0
                    for i in range(nv):
                        s += JT[j, i] * C[kp, i]
                    d[j] = side * s
            dd2 = 0.0
            for j in range(q, nv):
                dd2 += d[j] * d[j]
            # r = R^-1 d[:q] (back substitution)
            rmax = 0.0
            for j in range(q - 1, -1, -1):
                s = d[j]
                for k in range(j + 1, q):
                    s -= R[j, k] * r[k]
                r[j] = s / R[j, j]
                if abs(r[j]) > rmax:
                    rmax = abs(r[j])
            # partial (dual) step length: inequality multipliers may not go negative
            t1 = np.inf
            kd = -1
            for j in range(q):
                if r[j] > EPS_R * rmax:
                    aj = A[j]
                    if aj < nv:
                        is_eq = lbx[aj] == ubx[aj]
                    else:
                        is_eq = lb[aj - nv] == ub[aj - nv]
                    if not is_eq:
                        tj = u[j] / r[j]
                        if tj < t1:
                            t1 = tj
                            kd = j
            dep = dd2 <= (EPS_DEP * jn * pnorm) ** 2
            t2 = np.inf
            if not dep:
                # z = J2 d2 (primal direction); residual of p at x
                for i in range(nv):
                    z[i] = 0.0
                for j in range(q, nv):
                    dj = d[j]
                    for i in range(nv):
                        z[i] += JT[j, i] * dj
                if p < nv:
                    v = x[p]
                else:
                    v = 0.0
                    for j in range(nv):
                        v += C[p - nv, j] * x[j]
                sp = side * (v - b)
                t2 = max(-sp, 0.0) / dd2
            if t1 == np.inf and t2 == np.inf:
                _finish(q, it, A, S, u, lam, iws)
                return INFEASIBLE
            t = t2 if t2 <= t1 else t1
            if not dep:
                for i in range(nv):
                    x[i] += t * z[i]
            for j in range(q):
                u[j] -= t * r[j]
            u[q] += t
            if t2 <= t1:
                # full step: add p; rotate d[q+1:] into d[q], carrying the columns of J
                for j in range(nv - 1, q, -1):
                    a0 = d[j - 1]
                    b0 = d[j]
                    if b0 == 0.0:
                        continue
                    h = np.sqrt(a0 * a0 + b0 * b0)
                    c = a0 / h
                    sn = b0 / h
                    d[j - 1] = h
                    d[j] = 0.0
                    for i in range(nv):
                        y0 = JT[j - 1, i]
                        y1 = JT[j, i]
                        JT[j - 1, i] = c * y0 + sn * y1
                        JT[j, i] = c * y1 - sn * y0
                for j in range(q + 1):
                    R[j, q] = d[j]
                A[q] = p
                S[q] = side
                act[p] = 1
                q += 1
                break
            # partial step: drop active constraint kd, keep p as the candidate
            u[kd] = 0.0
            act[A[kd]] = 0
            for j in range(kd, q - 1):
                A[j] = A[j + 1]
                S[j] = S[j + 1]
                u[j] = u[j + 1]
                for i in range(j + 2):
                    R[i, j] = R[i, j + 1]
            u[q - 1] = u[q]
            q -= 1
            # R is upper Hessenberg from column kd: Givens on rows (j, j+1)
            for j in range(kd, q):
                a0 = R[j, j]
                b0 = R[j + 1, j]
                if b0 == 0.0:
                    continue
                h = np.sqrt(a0 * a0 + b0 * b0)
                c = a0 / h
                sn = b0 / h
                R[j, j] = h
                R[j + 1, j] = 0.0
                for k in range(j + 1, q):
                    y0 = R[j, k]
                    y1 = R[j + 1, k]
                    R[j, k] = c * y0 + sn * y1
                    R[j + 1, k] = c * y1 - sn * y0
                for i in range(nv):
                    y0 = JT[j, i]
                    y1 = JT[j + 1, i]
                    JT[j, i] = c * y0 + sn * y1
                    JT[j + 1, i] = c * y1 - sn * y0
                y0 = d[j]
                d[j] = c * y0 + sn * d[j + 1]
                d[j + 1] = c * d[j + 1] - sn * y0
            d_ok = True
