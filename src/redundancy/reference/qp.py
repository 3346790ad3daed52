"""Plain-numpy twin of :mod:`redundancy.compiled.qp` (Goldfarb-Idnani dual active set).

The same steps, tolerances and conventions as the compiled solver, written for reading:
constraint i is row i of N = [I; C] with bounds lo[i] <= N[i] x <= hi[i]; an active
constraint has a side s (+1: lower, -1: upper) and works as the inequality s N[i] x >= s b.
Multipliers out: lam[i] = -s u_i (positive on an active upper side), so that
H x + g + N^T lam = 0 at the optimum.
"""

from __future__ import annotations

import numpy as np

from redundancy.compiled.qp import (
    BAD_INPUT,
    EPS_DEP,
    EPS_FEAS,
    EPS_R,
    INFEASIBLE,
    MAX_ITER,
    NOT_CONVEX,
    OPTIMAL,
)


def _rotation(a: float, b: float) -> tuple[float, float, float]:
    """(c, s, h) with [c s; -s c] [a; b] = [h; 0]."""
    h = np.sqrt(a * a + b * b)
    return a / h, b / h, h


def _rotate_rows(M: np.ndarray, i: int, j: int, c: float, s: float) -> None:
    M[i], M[j] = c * M[i] + s * M[j], c * M[j] - s * M[i]


def solve_qp(
    H: np.ndarray,
    g: np.ndarray,
    lbx: np.ndarray,
    ubx: np.ndarray,
    C: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    max_iter: int = 1000,
) -> tuple[int, np.ndarray, np.ndarray, int]:
    """min 1/2 x^T H x + g^T x s.t. lbx <= x <= ubx, lb <= C x <= ub (C is (m, nv)).

    Returns (status, x (nv,), lam (nv + m,), number of active constraints); statuses as in
    :func:`redundancy.compiled.qp.solve_qp`. Only H's lower triangle is read.
    """
    nv, m = len(g), len(lb)
    H = np.tril(H) + np.tril(H, -1).T
    C = np.asarray(C, float).reshape(m, nv)
    x, lam = np.zeros(nv), np.zeros(nv + m)
    if not (np.all(np.isfinite(H)) and np.all(np.isfinite(g)) and np.all(np.isfinite(C))):
        return BAD_INPUT, x, lam, 0
    lo, hi = np.r_[lbx, lb].astype(float), np.r_[ubx, ub].astype(float)
    if np.isnan(lo).any() or np.isnan(hi).any():
        return BAD_INPUT, x, lam, 0
    N = np.vstack([np.eye(nv), C])
    rn = np.linalg.norm(N, axis=1)
    if np.any((lo > hi) | (lo == np.inf) | (hi == -np.inf) | ((rn == 0) & ((lo > 0) | (hi < 0)))):
        return INFEASIBLE, x, lam, 0
    try:
        L = np.linalg.cholesky(H)
    except np.linalg.LinAlgError:
        return NOT_CONVEX, x, lam, 0
    JT = np.linalg.solve(L, np.eye(nv))  # J^T = L^-1: row j of JT is column j of J
    jn = np.linalg.norm(JT)
    x = -JT.T @ (JT @ g)  # unconstrained minimum
    R = np.zeros((nv, nv))
    act: list[int] = []  # active constraint indices
    side: list[int] = []
    u = np.zeros(nv + 1)  # their multipliers (>= 0 for inequalities), then the candidate's
    is_eq = lo == hi
    it = 0
    refined = False

    def finish(status):
        lam = np.zeros(nv + m)
        q = len(act)
        lam[act] = -np.array(side, float) * u[:q]
        return status, x, lam, q

    while True:
        # step 1: most violated inactive constraint, violation / row norm
        v = N @ x
        xs = np.linalg.norm(x)
        with np.errstate(invalid="ignore", divide="ignore"):
            e_lo = np.where(v - lo < -EPS_FEAS * (np.abs(lo) + rn * xs), (v - lo) / rn, 0.0)
            e_hi = np.where(hi - v < -EPS_FEAS * (np.abs(hi) + rn * xs), (hi - v) / rn, 0.0)
        e_lo[act] = e_hi[act] = 0.0
        e_lo[rn == 0] = e_hi[rn == 0] = 0.0
        # the compiled scan visits lower then upper side of each constraint, keeping the first
        # strict minimum: interleave the two to pick the same one on ties
        e = np.column_stack([e_lo, e_hi]).ravel()
        k = int(np.argmin(e))
        if not e[k] < 0.0:
            if refined:
                return finish(OPTIMAL)
            _correct(H, g, N, lo, hi, JT, R, act, side, x, u)
            refined = True
            continue
        refined = False
        p, s_p = k // 2, (1 if k % 2 == 0 else -1)
        b = lo[p] if s_p > 0 else hi[p]
        u[len(act)] = 0.0
        # step 2
        while True:
            if it >= max_iter:
                return finish(MAX_ITER)
            it += 1
            q = len(act)
            d = JT @ (s_p * N[p])
            dd2 = d[q:] @ d[q:]
            r = np.zeros(q)
            for j in range(q - 1, -1, -1):  # r = R^-1 d[:q]
                r[j] = (d[j] - R[j, j + 1 : q] @ r[j + 1 :]) / R[j, j]
            rmax = np.abs(r).max(initial=0.0)
            t1, kd = np.inf, -1
            for j in range(q):
                if r[j] > EPS_R * rmax and not is_eq[act[j]] and u[j] / r[j] < t1:
                    t1, kd = u[j] / r[j], j
            dep = dd2 <= (EPS_DEP * jn * rn[p]) ** 2
            t2 = np.inf
            if not dep:
                z = JT[q:].T @ d[q:]
                t2 = max(-s_p * (N[p] @ x - b), 0.0) / dd2
            if t1 == np.inf and t2 == np.inf:
                return finish(INFEASIBLE)
            t = min(t1, t2)
            if not dep:
                x = x + t * z
            u[:q] -= t * r
            u[q] += t
            if t2 <= t1:  # full step: p joins, rotating d[q+1:] into d[q]
                for j in range(nv - 1, q, -1):
                    if d[j] != 0.0:
                        c, s, d[j - 1] = _rotation(d[j - 1], d[j])
                        d[j] = 0.0
                        _rotate_rows(JT, j - 1, j, c, s)
                R[: q + 1, q] = d[: q + 1]
                act.append(p)
                side.append(s_p)
                break
            # partial step: constraint kd leaves; restore R's triangle
            del act[kd], side[kd]
            u[kd:q] = u[kd + 1 : q + 1]
            R[:, kd : q - 1] = R[:, kd + 1 : q]
            R[:, q - 1] = 0.0
            for j in range(kd, q - 1):
                if R[j + 1, j] != 0.0:
                    c, s, h = _rotation(R[j, j], R[j + 1, j])
                    _rotate_rows(R, j, j + 1, c, s)
                    R[j, j], R[j + 1, j] = h, 0.0
                    _rotate_rows(JT, j, j + 1, c, s)


def _correct(H, g, N, lo, hi, JT, R, act, side, x, u) -> None:
    """One Newton correction of (x, u) on the equality QP of the active set (in place)."""
    q = len(act)
    S = np.array(side, float)
    NA = S[:, None] * N[act]  # signed active normals
    bA = S * np.where(S > 0, lo[act], hi[act])
    r1 = -(H @ x + g - NA.T @ u[:q])
    r2 = bA - NA @ x
    a = np.zeros(q)
    for j in range(q):  # R^T a = r2
        a[j] = (r2[j] - R[:j, j] @ a[:j]) / R[j, j]
    d = JT @ r1
    x += JT[:q].T @ a + JT[q:].T @ d[q:]
    w = a - d[:q]
    du = np.zeros(q)
    for j in range(q - 1, -1, -1):  # R du = a - J1^T r1
        du[j] = (w[j] - R[j, j + 1 : q] @ du[j + 1 :]) / R[j, j]
    u[:q] += du
