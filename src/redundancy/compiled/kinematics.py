"""Compiled forward kinematics and Jacobians of a serial chain (eqs. 3.3.1-3.3.5, 3.3.13).

The chain is stored as arrays, so DH tables and URDF chains share one kernel:

* ``P`` (n+1, 4, 4): fixed placements. ``P[0]`` places joint frame {1} in the world
  (base), ``P[i]`` places joint frame {i+1} in the moving frame of link i, and ``P[n]``
  places the end-effector frame {n+1} on the last link.
* ``axes`` (n, 3): unit joint axes, each in its own joint frame (``e_z`` for DH).

Joint frame {i} is fixed to link i-1 (as in the book, where frame {i}'s z axis is the
axis of joint i); link i moves with joint i and frame {i+1} is fixed to it. So

    F_1 = P_0,   F_{i+1} = F_i Rot(axes_i, q_i) P_i,   i = 1..n

and ``F[k]`` (k = 0..n) is the frame carried by link k (link 0 = base). A prismatic joint
(``jtype[i] == 1``) translates along its axis instead: F_{i+1} = F_i Trans(axes_i q_i) P_i,
with q_i in metres; its Jacobian column is [z_i; 0] instead of [z_i x (p - p_i); z_i].
``jtype`` is a float64 array (0 revolute, 1 prismatic) so that it packs with the parameters.

All kernels write into caller-provided arrays and allocate nothing.
"""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True, fastmath=False, inline="always")
def _rotate_about(Ri, a, q, Ro):
    """Ro = Ri @ Rot(a, q) (3x3, Rodrigues), writing into Ro (may not alias Ri)."""
    c = np.cos(q)
    s = np.sin(q)
    v = 1.0 - c
    ax, ay, az = a[0], a[1], a[2]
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
        x0, x1, x2 = Ri[r, 0], Ri[r, 1], Ri[r, 2]
        Ro[r, 0] = x0 * r00 + x1 * r10 + x2 * r20
        Ro[r, 1] = x0 * r01 + x1 * r11 + x2 * r21
        Ro[r, 2] = x0 * r02 + x1 * r12 + x2 * r22


@nb.njit(cache=True, fastmath=False)
def frames_into(P, axes, jtype, q, F, M):
    """Fill ``F`` (n+1, 4, 4) with the world frames {1}..{n+1}; ``M`` is a 4x4 scratch."""
    n = axes.shape[0]
    for r in range(4):  # F[0] = P[0], elementwise: no broadcasting error path to compile
        for c in range(4):
            F[0, r, c] = P[0, r, c]
    for i in range(n):
        Fi = F[i]
        if jtype[i] == 1.0:  # prismatic: M = F_i Trans(a_i q_i)
            a = axes[i]
            for r in range(3):
                M[r, 0] = Fi[r, 0]
                M[r, 1] = Fi[r, 1]
                M[r, 2] = Fi[r, 2]
                M[r, 3] = Fi[r, 3] + q[i] * (Fi[r, 0] * a[0] + Fi[r, 1] * a[1] + Fi[r, 2] * a[2])
        else:
            _rotate_about(Fi, axes[i], q[i], M)  # M[:3,:3] = R_i Rot(a_i, q_i)
            M[0, 3] = Fi[0, 3]
            M[1, 3] = Fi[1, 3]
            M[2, 3] = Fi[2, 3]
        Pn = P[i + 1]
        Fo = F[i + 1]
        for r in range(3):
            m0, m1, m2 = M[r, 0], M[r, 1], M[r, 2]
            for c in range(4):
                Fo[r, c] = m0 * Pn[0, c] + m1 * Pn[1, c] + m2 * Pn[2, c]
            Fo[r, 3] += M[r, 3]
        Fo[3, 0] = 0.0
        Fo[3, 1] = 0.0
        Fo[3, 2] = 0.0
        Fo[3, 3] = 1.0


@nb.njit(cache=True, fastmath=False)
def axes_origins_into(F, axes, Z, O):
    """World joint axes ``Z`` (n,3) (the z_i of eq. 3.3.3) and origins ``O`` (n,3) (p_i)."""
    n = axes.shape[0]
    for i in range(n):
        R = F[i]
        a = axes[i]
        for r in range(3):
            Z[i, r] = R[r, 0] * a[0] + R[r, 1] * a[1] + R[r, 2] * a[2]
            O[i, r] = R[r, 3]


@nb.njit(cache=True, fastmath=False)
def point_jacobian_into(Z, O, jtype, link, p, J):
    """Linear Jacobian (3, n) of a point ``p`` (world, m) rigidly attached to ``link``.

    Column k < link is z_k x (p - p_k) (eq. 3.3.14), or z_k for a prismatic joint; columns
    k >= link are zero, since joints past the link do not move it (link 0 is the base).
    """
    n = Z.shape[0]
    for k in range(n):
        if k < link and jtype[k] == 1.0:
            J[0, k] = Z[k, 0]
            J[1, k] = Z[k, 1]
            J[2, k] = Z[k, 2]
        elif k < link:
            dx = p[0] - O[k, 0]
            dy = p[1] - O[k, 1]
            dz = p[2] - O[k, 2]
            J[0, k] = Z[k, 1] * dz - Z[k, 2] * dy
            J[1, k] = Z[k, 2] * dx - Z[k, 0] * dz
            J[2, k] = Z[k, 0] * dy - Z[k, 1] * dx
        else:
            J[0, k] = 0.0
            J[1, k] = 0.0
            J[2, k] = 0.0


@nb.njit(cache=True, fastmath=False)
def point_row_into(Z, O, jtype, link, p, u, sign, r):
    """r += sign * (-u^T J(p)) for a point p (m) fixed to ``link``: the row of one critical
    point (eqs. 3.3.14-3.3.15) without forming J(p)."""
    for k in range(link):
        if jtype[k] == 1.0:
            jx, jy, jz = Z[k, 0], Z[k, 1], Z[k, 2]
        else:
            dx = p[0] - O[k, 0]
            dy = p[1] - O[k, 1]
            dz = p[2] - O[k, 2]
            jx = Z[k, 1] * dz - Z[k, 2] * dy
            jy = Z[k, 2] * dx - Z[k, 0] * dz
            jz = Z[k, 0] * dy - Z[k, 1] * dx
        r[k] -= sign * (u[0] * jx + u[1] * jy + u[2] * jz)


@nb.njit(cache=True, fastmath=False)
def ee_jacobian_into(Z, O, jtype, pe, J):
    """Geometric Jacobian (6, n) of the end effector at ``pe``: [J_P; J_O] (eqs. 3.3.3, 3.3.5)."""
    n = Z.shape[0]
    for k in range(n):
        if jtype[k] == 1.0:
            J[0, k] = Z[k, 0]
            J[1, k] = Z[k, 1]
            J[2, k] = Z[k, 2]
            J[3, k] = 0.0
            J[4, k] = 0.0
            J[5, k] = 0.0
            continue
        dx = pe[0] - O[k, 0]
        dy = pe[1] - O[k, 1]
        dz = pe[2] - O[k, 2]
        J[0, k] = Z[k, 1] * dz - Z[k, 2] * dy
        J[1, k] = Z[k, 2] * dx - Z[k, 0] * dz
        J[2, k] = Z[k, 0] * dy - Z[k, 1] * dx
        J[3, k] = Z[k, 0]
        J[4, k] = Z[k, 1]
        J[5, k] = Z[k, 2]


@nb.njit(cache=True, fastmath=False)
def kinematics_into(P, axes, jtype, q, F, M, Z, O, J):
    """Frames, world axes/origins and end-effector Jacobian in one call (the step's first
    stage)."""
    frames_into(P, axes, jtype, q, F, M)
    axes_origins_into(F, axes, Z, O)
    n = axes.shape[0]
    ee_jacobian_into(Z, O, jtype, F[n, :3, 3], J)
