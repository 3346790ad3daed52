"""Denavit-Hartenberg tables to the chain arrays used by the kinematics kernels.

Two conventions are supported:

* ``"standard"`` -- the book's eq. (3.3.1), Angeles' notation: frame {i+1} is reached
  from frame {i} by ``Rz(theta_i) Tz(b_i) Tx(a_i) Rx(alpha_i)``; joint i turns about z_i.
* ``"modified"`` -- Craig's convention, used by many vendors (Franka publishes the Panda
  this way): ``Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``.

Both map onto the chain ``F_1 = P_0, F_{i+1} = F_i Rz(q_i) P_i`` of
:mod:`redundancy.compiled.kinematics`, with ``theta_i = q_i + offset_i``.
Lengths in metres, angles in radians.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._validate import holds_bool
from ..exceptions import ModelError

MAX_LENGTH = 1e6  # m: no arm's link is a thousand kilometres; beyond it frames overflow


def rot_x(a: float) -> np.ndarray:
    """4x4 rotation about x by ``a`` (rad)."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def rot_z(a: float) -> np.ndarray:
    """4x4 rotation about z by ``a`` (rad)."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def trans(x: float, y: float, z: float) -> np.ndarray:
    """4x4 translation (m)."""
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


def _transform(value: ArrayLike, name: str) -> np.ndarray:
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):
        raise ModelError(f"{name}: must be a 4x4 matrix of numbers") from None
    if raw.dtype.kind not in "iuf" or holds_bool(value):
        raise ModelError(f"{name}: must be a 4x4 matrix of numbers")
    T = raw.astype(float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ModelError(f"{name}: must be a finite 4x4 matrix")
    if np.max(np.abs(T[:3, :3])) > 1.0 + 1e-6:  # checked before R R^T can overflow
        raise ModelError(f"{name}: must be a rigid transform (rotation entries in [-1, 1])")
    if np.max(np.abs(T[:3, 3])) >= MAX_LENGTH:
        raise ModelError(f"{name}: translation must be below {MAX_LENGTH:g} m")
    return T


def dh_chain(
    a: ArrayLike,
    alpha: ArrayLike,
    d: ArrayLike,
    offset: ArrayLike | None = None,
    *,
    convention: str = "standard",
    base: ArrayLike | None = None,
    tip: ArrayLike | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(P, axes)`` for a revolute DH table.

    Args:
        a: link lengths a_i (m), length n.
        alpha: twists alpha_i (rad), length n.
        d: offsets along z (b_i in the book's notation, d_i in Craig's) (m), length n.
        offset: joint-angle offsets (rad): theta_i = q_i + offset_i. Default zeros.
        convention: ``"standard"`` (book eq. 3.3.1) or ``"modified"`` (Craig).
        base: 4x4 placement of the DH base frame in the world (default identity).
        tip: 4x4 transform appended after the last DH frame (flange or tool).
    """

    def column(x, name):
        try:
            raw = np.asarray(x)
        except (TypeError, ValueError):
            raise ModelError(f"{name}: DH column must be a list of numbers") from None
        if raw.dtype.kind not in "iuf" or raw.ndim > 1 or holds_bool(x):
            raise ModelError(f"{name}: DH column must be a list of numbers")
        return raw.astype(float).ravel()

    cols = [column(x, nm) for x, nm in ((a, "a"), (alpha, "alpha"), (d, "d"))]
    n = cols[0].size
    off = np.zeros(n) if offset is None else column(offset, "offset")
    for name, col in zip(("a", "alpha", "d", "offset"), [*cols, off], strict=True):
        if col.size != n:
            raise ModelError(f"{name}: DH column has {col.size} entries, expected {n}")
        if not np.all(np.isfinite(col)):
            raise ModelError(f"{name}: DH column has a non-finite entry")
    if n == 0:
        raise ModelError("a: DH table has no joints")
    for name, col in (("a", cols[0]), ("d", cols[2])):
        if np.max(np.abs(col)) >= MAX_LENGTH:
            raise ModelError(f"{name}: DH lengths must be below {MAX_LENGTH:g} m, got "
                             f"{np.max(np.abs(col)):g}")  # fmt: skip
    a_, al, d_ = cols
    base = np.eye(4) if base is None else _transform(base, "base")
    tip = np.eye(4) if tip is None else _transform(tip, "tip")
    P = np.empty((n + 1, 4, 4))
    if convention == "standard":
        P[0] = base
        for i in range(n):
            P[i + 1] = rot_z(off[i]) @ trans(0, 0, d_[i]) @ trans(a_[i], 0, 0) @ rot_x(al[i])
        P[n] = P[n] @ tip
    elif convention == "modified":

        def pre(i: int) -> np.ndarray:
            return rot_x(al[i]) @ trans(a_[i], 0, 0) @ trans(0, 0, d_[i]) @ rot_z(off[i])

        P[0] = base @ pre(0)
        for i in range(1, n):
            P[i] = pre(i)
        P[n] = tip
    else:
        raise ModelError(
            f"convention: must be 'standard' or 'modified', got {str(convention)[:40]!r}"
        )
    axes = np.tile([0.0, 0.0, 1.0], (n, 1))
    return P, axes
