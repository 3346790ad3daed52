"""Small dense linear algebra for the control step, allocation-free.

* :func:`cholesky_solve` solves the SPD system A x = b of eq. (3.3.7) in place.
* :func:`sym_eigvals` gives the eigenvalues of a small symmetric matrix (cyclic Jacobi),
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
def sym_eigvals(S, w):
    """Eigenvalues of symmetric S (m x m) into w (m,), ascending; S is overwritten.

    Cyclic Jacobi rotations until the off-diagonal mass is below 1e-26 relative to the
    diagonal's (off-diagonal entries ~1e-13 of the matrix, so the eigenvalues, whose error is
    quadratic in them, are exact to rounding); at most 30 sweeps, 4 to 6 in practice.
    """
    m = S.shape[0]
    for _ in range(30):
        off = 0.0
        dia = 0.0
        for p in range(m):
            dia += S[p, p] * S[p, p]
            for q in range(p + 1, m):
                off += S[p, q] * S[p, q]
        if off <= 1e-26 * dia:
            break
        for p in range(m - 1):
            for q in range(p + 1, m):
                apq = S[p, q]
                if apq == 0.0:
                    continue
                theta = (S[q, q] - S[p, p]) / (2.0 * apq)
                t = 1.0 / (abs(theta) + np.sqrt(theta * theta + 1.0))
                if theta < 0.0:
                    t = -t
                c = 1.0 / np.sqrt(t * t + 1.0)
                s = t * c
                for k in range(m):
                    skp = S[k, p]
                    skq = S[k, q]
                    S[k, p] = c * skp - s * skq
                    S[k, q] = s * skp + c * skq
                for k in range(m):
                    spk = S[p, k]
                    sqk = S[q, k]
                    S[p, k] = c * spk - s * sqk
                    S[q, k] = s * spk + c * sqk
    for i in range(m):
        w[i] = S[i, i]
    # insertion sort, m is tiny
    for i in range(1, m):
        v = w[i]
        j = i - 1
        while j >= 0 and w[j] > v:
            w[j + 1] = w[j]
            j -= 1
        w[j + 1] = v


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
