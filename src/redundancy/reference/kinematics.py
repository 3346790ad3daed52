"""Plain-numpy forward kinematics and Jacobians (reference of compiled/kinematics.py)."""

from __future__ import annotations

import numpy as np


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix about a unit ``axis`` by ``angle`` (rad), Rodrigues' formula."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def z_to(u: np.ndarray) -> np.ndarray:
    """The rotation about z x u taking +z to the unit vector ``u`` (a primitive's local frame,
    axis along z, as coal and MuJoCo place capsules and cylinders); a half turn about x when
    ``u`` is -z."""
    v = np.array([-u[1], u[0], 0.0])  # z x u, written out: np.cross costs ~10x for 3-vectors
    s = float(np.hypot(u[0], u[1]))
    if s < 1e-15:
        return np.eye(3) if u[2] > 0 else np.diag([1.0, -1.0, -1.0])
    return rotation(v / s, float(np.arctan2(s, float(u[2]))))


def _prismatic(jtype, n: int) -> np.ndarray:
    return np.zeros(n, bool) if jtype is None else np.asarray(jtype) == 1.0


def frames(P: np.ndarray, axes: np.ndarray, q: np.ndarray, jtype=None) -> np.ndarray:
    """World frames {1}..{n+1}: F_1 = P_0, F_{i+1} = F_i Rot(a_i, q_i) P_i, or
    F_i Trans(a_i q_i) P_i for a prismatic joint (``jtype[i] == 1``, q_i in m)."""
    n = len(axes)
    pri = _prismatic(jtype, n)
    out = np.empty((n + 1, 4, 4))
    out[0] = P[0]
    for i in range(n):
        move = np.eye(4)
        if pri[i]:
            move[:3, 3] = axes[i] * q[i]
        else:
            move[:3, :3] = rotation(axes[i], q[i])
        out[i + 1] = out[i] @ move @ P[i + 1]
    return out


def jacobian(P: np.ndarray, axes: np.ndarray, q: np.ndarray, jtype=None) -> np.ndarray:
    """End-effector geometric Jacobian [J_P; J_O] (6, n), world frame: column i is
    [z_i x (p_e - p_i); z_i] for a revolute joint, [z_i; 0] for a prismatic one."""
    F = frames(P, axes, q, jtype)
    n = len(axes)
    pri = _prismatic(jtype, n)
    pe = F[n, :3, 3]
    J = np.zeros((6, n))
    for i in range(n):
        z = F[i, :3, :3] @ axes[i]
        if pri[i]:
            J[:3, i] = z
        else:
            J[:3, i] = np.cross(z, pe - F[i, :3, 3])
            J[3:, i] = z
    return J


def point_jacobian(
    P: np.ndarray, axes: np.ndarray, q: np.ndarray, link: int, p, jtype=None
) -> np.ndarray:
    """Linear Jacobian (3, n) of a world point ``p`` fixed to ``link`` (eq. 3.3.14)."""
    F = frames(P, axes, q, jtype)
    n = len(axes)
    pri = _prismatic(jtype, n)
    J = np.zeros((3, n))
    for k in range(min(link, n)):
        z = F[k, :3, :3] @ axes[k]
        J[:, k] = z if pri[k] else np.cross(z, np.asarray(p) - F[k, :3, 3])
    return J
