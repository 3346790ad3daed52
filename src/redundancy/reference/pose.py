"""Plain-numpy desired-pose interpolation and orientation error (reference of compiled/pose.py).

Also builds the path-segment rows the compiled kernels read (:func:`segment_row`).
"""

from __future__ import annotations

import numpy as np

from ..compiled.pose import (
    FORM_SIN,
    MODE_LINEAR,
    MODE_SLERP,
    SEG,
    SEG_K,
    SEG_MODE,
    SEG_P0,
    SEG_P1,
    SEG_PHI,
    SEG_R0,
    SEG_T0,
    SEG_T1,
)
from .kinematics import rotation


def axis_angle(R: np.ndarray) -> tuple[np.ndarray, float]:
    """Unit axis k and angle phi in [0, pi] with R = Rot(k, phi) (k = e_z when phi = 0)."""
    v = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    c = 0.5 * (np.trace(R) - 1.0)
    phi = float(np.arctan2(np.linalg.norm(v), c))
    if phi < 1e-12:
        return np.array([0.0, 0.0, 1.0]), 0.0
    if c > -0.9:
        return v / np.linalg.norm(v), phi
    S = (R + R.T - 2 * c * np.eye(3)) / (2 * (1 - c))
    i = int(np.argmax(np.diag(S)))
    k = S[:, i] / np.sqrt(max(S[i, i], 0.0))
    k /= np.linalg.norm(k)
    if k @ v < 0:
        k = -k
    return k, phi


def segment_row(t0, t1, p0, R0, p1, R1, mode: str = "linear") -> np.ndarray:
    """One path-segment row (SEG,) from pose (p0, R0) at t0 to (p1, R1) at t1 (s, m)."""
    row = np.zeros(SEG)
    row[SEG_T0], row[SEG_T1] = t0, t1
    row[SEG_P0 : SEG_P0 + 3] = p0
    row[SEG_P1 : SEG_P1 + 3] = p1
    row[SEG_R0 : SEG_R0 + 9] = np.asarray(R0).ravel()
    k, phi = axis_angle(np.asarray(R0).T @ np.asarray(R1))
    row[SEG_K : SEG_K + 3] = np.asarray(R0) @ k
    row[SEG_PHI] = phi
    row[SEG_MODE] = {"linear": MODE_LINEAR, "slerp": MODE_SLERP}[mode]
    return row


def desired(path: np.ndarray, t: float):
    """(p_d, R_d, v_d, omega_d) at time t (s) on the segment rows ``path``."""
    k = 0
    while k < len(path) - 1 and t >= path[k, SEG_T1]:
        k += 1
    seg = path[k]
    dur = seg[SEG_T1] - seg[SEG_T0]
    s, sdot = ((t - seg[SEG_T0]) / dur, 1.0 / dur) if dur > 0 else (1.0, 0.0)
    if s < 0.0 or s >= 1.0:
        s, sdot = min(max(s, 0.0), 1.0), 0.0
    p0, p1 = seg[SEG_P0 : SEG_P0 + 3], seg[SEG_P1 : SEG_P1 + 3]
    R0 = seg[SEG_R0 : SEG_R0 + 9].reshape(3, 3)
    kw, phi = seg[SEG_K : SEG_K + 3], seg[SEG_PHI]
    if int(seg[SEG_MODE]) == MODE_SLERP:
        theta, dtheta = s * phi, phi
    else:
        x, y = 1 - s * (1 - np.cos(phi)), s * np.sin(phi)
        theta, dtheta = np.arctan2(y, x), np.sin(phi) / (x * x + y * y)
    Rd = rotation(kw, theta) @ R0
    return p0 + s * (p1 - p0), Rd, (p1 - p0) * sdot, kw * dtheta * sdot


def orientation_error(R: np.ndarray, Rd: np.ndarray, form: int = FORM_SIN) -> np.ndarray:
    """e_O of eq. (3.3.6): k sin(phi) (form 0, the book's) or k phi (form 1), world frame."""
    if form == FORM_SIN:
        return 0.5 * sum(np.cross(R[:, i], Rd[:, i]) for i in range(3))
    k, phi = axis_angle(Rd @ R.T)
    return k * phi
