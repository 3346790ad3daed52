"""Small dense linear algebra for the control step, allocation-free.

* :func:`cholesky_solve` solves the SPD system A x = b of eq. (3.3.7) in place.
* :func:`sym_eigvals` gives the eigenvalues of a small symmetric matrix (tridiagonal QL),
  used for the condition number and the minimum singular value of the main-task
  Jacobian (sigma_min^2 = lambda_min(J J^T)).
* :func:`gerschgorin_lower` is the book's cheap alternative: a lower bound on
  lambda_min(J J^T) from Gerschgorin's discs, which needs no iteration.
"""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True)
def cholesky_solve(A, b, x):
    """Solve A x = b for SPD A (n x n) by Cholesky; A is overwritten by its factor.

    Returns False (and leaves x undefined) when A is not positive definite.
    """
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        if not s > 0.0:  # also catches NaN
            return False
        d = np.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / d
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= A[i, k] * x[k]
        x[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= A[k, i] * x[k]
        x[i] = s / A[i, i]
    return True


@nb.njit(cache=True)
def sym_eigvals(S, w, tmp):
    """Eigenvalues of symmetric S (m x m) into w (m,), ascending; S is overwritten and
    ``tmp`` is scratch of 3 m floats.

    Householder reduction to tridiagonal form, then implicit QL iterations with Wilkinson
    shifts (eigenvalues only): about 1000 flops for m = 6, a fifth of cyclic Jacobi.
    """
    m = S.shape[0]
    e = tmp[:m]
    v = tmp[m : 2 * m]
    p = tmp[2 * m : 3 * m]
    # --- tridiagonalise: H S H with H = I - beta v v^T zeroing column k below k+1
    for k in range(m - 2):
        sig = 0.0
        for i in range(k + 1, m):
            sig += S[i, k] * S[i, k]
        xn = np.sqrt(sig)
        if xn == 0.0:
            continue
        alpha = -xn if S[k + 1, k] >= 0.0 else xn
        vv = 0.0
        for i in range(k + 1, m):
            v[i] = S[i, k]
        v[k + 1] -= alpha
        for i in range(k + 1, m):
            vv += v[i] * v[i]
        if vv == 0.0:
            continue
        beta = 2.0 / vv
        kk = 0.0
        for i in range(k + 1, m):
            acc = 0.0
            for j in range(k + 1, m):
                acc += S[i, j] * v[j]
            p[i] = beta * acc
            kk += v[i] * p[i]
        kk *= 0.5 * beta
        for i in range(k + 1, m):
            p[i] -= kk * v[i]  # now q
        for i in range(k + 1, m):
            for j in range(k + 1, m):
                S[i, j] -= v[i] * p[j] + p[i] * v[j]
        S[k + 1, k] = alpha
        S[k, k + 1] = alpha
        for i in range(k + 2, m):
            S[i, k] = 0.0
            S[k, i] = 0.0
    for i in range(m):
        w[i] = S[i, i]
        e[i] = S[i + 1, i] if i + 1 < m else 0.0
    # --- implicit QL on (w, e)
    for l in range(m):
        for _ in range(60):
            mm = l
            while mm < m - 1:
                dd = abs(w[mm]) + abs(w[mm + 1])
                if abs(e[mm]) <= 1e-16 * dd:
                    break
                mm += 1
            if mm == l:
                break
            g = (w[l + 1] - w[l]) / (2.0 * e[l])
            r = np.hypot(g, 1.0)
            g = w[mm] - w[l] + e[l] / (g + (r if g >= 0.0 else -r))
            sn = 1.0
            c = 1.0
            pp = 0.0
            i = mm - 1
            deflated = False
            while i >= l:
                f = sn * e[i]
                b = c * e[i]
                r = np.hypot(f, g)
                e[i + 1] = r
                if r == 0.0:
                    w[i + 1] -= pp
                    e[mm] = 0.0
                    deflated = True
                    break
                sn = f / r
                c = g / r
                g = w[i + 1] - pp
                r = (w[i] - g) * sn + 2.0 * c * b
                pp = sn * r
                w[i + 1] = g + pp
                g = c * r - b
                i -= 1
            if deflated:
                continue
            w[l] -= pp
            e[l] = g
            e[mm] = 0.0
    # insertion sort, m is tiny
    for i in range(1, m):
        x = w[i]
        j = i - 1
        while j >= 0 and w[j] > x:
            w[j + 1] = w[j]
            j -= 1
        w[j + 1] = x


@nb.njit(cache=True)
def gerschgorin_lower(S):
    """Lower bound on the smallest eigenvalue of symmetric S: min_i (S_ii - sum_j!=i |S_ij|)."""
    m = S.shape[0]
    lo = np.inf
    for i in range(m):
        r = 0.0
        for j in range(m):
            if j != i:
                r += abs(S[i, j])
        v = S[i, i] - r
        if v < lo:
            lo = v
    return lo


@nb.njit(cache=True)
def gram_into(J, rows, scale, S):
    """S = Js Js^T for the first ``rows`` rows of J, position rows (0..2) divided by ``scale``."""
    n = J.shape[1]
    for i in range(rows):
        fi = 1.0 / scale if i < 3 else 1.0
        for j in range(i, rows):
            fj = 1.0 / scale if j < 3 else 1.0
            s = 0.0
            for k in range(n):
                s += J[i, k] * J[j, k]
            S[i, j] = s * fi * fj
            S[j, i] = S[i, j]


@nb.njit(cache=True)
def psd_null_basis(S, tol, N, perm, y):
    """An orthonormal basis of the null space of the symmetric positive semi-definite
    ``S`` (n, n), in the first r columns of ``N`` (n, n); returns r. ``S`` is overwritten.

    Pivoted Cholesky (the largest remaining diagonal first) stops at the first pivot below
    ``tol`` times the largest diagonal entry of S: with P S P^T = [L11; L21][L11; L21]^T of
    rank k, the null space is P^T [-L11^-T L21^T; I] (n - k columns), orthonormalised by
    modified Gram-Schmidt, twice. About n^3 / 3 flops: a tenth of a Jacobi eigensolver's
    cost at n = 7. ``perm`` (int, n) and ``y`` (n) are scratch."""
    n = S.shape[0]
    dmax = 0.0
    for i in range(n):
        perm[i] = i
        if S[i, i] > dmax:
            dmax = S[i, i]
    k = 0
    while k < n:
        j = k
        for i in range(k + 1, n):
            if S[i, i] > S[j, j]:
                j = i
        if not S[j, j] > tol * dmax or dmax <= 0.0:
            break
        if j != k:  # symmetric swap of rows and columns k, j
            for c in range(n):
                t = S[k, c]
                S[k, c] = S[j, c]
                S[j, c] = t
            for r in range(n):
                t = S[r, k]
                S[r, k] = S[r, j]
                S[r, j] = t
            t = perm[k]
            perm[k] = perm[j]
            perm[j] = t
        d = np.sqrt(S[k, k])
        S[k, k] = d
        for i in range(k + 1, n):
            S[i, k] /= d
        for i in range(k + 1, n):
            for c in range(k + 1, i + 1):
                S[i, c] -= S[i, k] * S[c, k]
                S[c, i] = S[i, c]
        k += 1
    r = n - k
    for a in range(r):  # column a: y2 = e_a, y1 = -L11^-T L21^T e_a (back substitution)
        for i in range(n):
            y[i] = 0.0
        y[k + a] = 1.0
        for i in range(k - 1, -1, -1):
            s = -S[k + a, i]  # -(L21^T e_a)_i = -L21[a, i]
            for j in range(i + 1, k):
                s -= S[j, i] * y[j]
            y[i] = s / S[i, i]
        for i in range(n):
            N[perm[i], a] = y[i]
    for _ in range(2):  # modified Gram-Schmidt, twice
        for a in range(r):
            for b in range(a):
                s = 0.0
                for i in range(n):
                    s += N[i, a] * N[i, b]
                for i in range(n):
                    N[i, a] -= s * N[i, b]
            s = 0.0
            for i in range(n):
                s += N[i, a] * N[i, a]
            s = np.sqrt(s)
            for i in range(n):
                N[i, a] /= s
    return r
