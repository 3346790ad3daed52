"""Argument checks shared by every layer: one-line ``name: problem`` errors.

Booleans are never numbers here (``True`` is not 1.0 m), not even inside a list of floats,
which numpy would silently cast.
"""

from __future__ import annotations

import numpy as np

from .exceptions import InputError

ECHO = 80  # longest echo of a user's value in a message (characters)


def cut(text: str, limit: int = ECHO) -> str:
    """``text`` cut to ``limit`` characters (an oversized value must not flood a message)."""
    text = str(text)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def describe(value) -> str:
    """A short repr of a user's value for an error message (at most ``ECHO`` characters)."""
    try:
        text = repr(value)
    except Exception:  # a broken __repr__ must not hide the real error
        text = type(value).__name__
    return cut(text)


def holds_bool(value) -> bool:
    """True when ``value`` is a boolean or a (nested) sequence / array holding one.

    ``np.asarray([0.5, True])`` is a float array: this looks at the elements themselves.
    Call it on values numpy has already accepted as a regular array (at most 64 deep).
    """
    if isinstance(value, bool | np.bool_):
        return True
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "b":
            return True
        if value.dtype.kind != "O":
            return False
    elif not isinstance(value, list | tuple):
        return False
    try:
        flat = np.asarray(value, dtype=object).ravel()
    except (TypeError, ValueError):
        return False
    return any(isinstance(x, bool | np.bool_) for x in flat)


def as_array(value, name: str, shape: tuple[int | None, ...] | None = None) -> np.ndarray:
    """Return ``value`` as a finite float64 array of the given shape (None = any size).

    Raises :class:`InputError` naming ``name`` on a wrong shape, type (strings, booleans,
    complex numbers, ragged lists) or a non-finite entry.
    """
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: must be numeric, got {type(value).__name__}") from None
    if raw.dtype.kind not in "iuf" or holds_bool(value):
        raise InputError(f"{name}: must be numeric, got {describe(value)}")
    arr = raw.astype(np.float64, copy=False)
    if shape is not None:
        ok = arr.ndim == len(shape) and all(
            s is None or s == d for s, d in zip(shape, arr.shape, strict=False)
        )
        if not ok:
            dims = ["n" if s is None else str(s) for s in shape]
            want = "(" + ", ".join(dims) + ("," if len(dims) == 1 else "") + ")"
            raise InputError(f"{name}: must have shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: must be finite, got a NaN or inf")
    return arr


def as_index(value, name: str, lo: int, hi: int) -> int:
    """``value`` as an int in [lo, hi] (no floats, strings or booleans)."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise InputError(f"{name}: must be an integer, got {describe(value)}")
    if not lo <= int(value) <= hi:
        raise InputError(f"{name}: must be in {lo}..{hi}, got {value}")
    return int(value)


def as_scalar(value, name: str, *, minimum: float | None = None, positive: bool = False) -> float:
    """Return ``value`` as a finite float, optionally bounded below (no booleans)."""
    if isinstance(value, bool | np.bool_) or not isinstance(
        value, int | float | np.floating | np.integer
    ):
        raise InputError(f"{name}: must be a number, got {describe(value)}")
    x = float(value)
    if not np.isfinite(x):
        raise InputError(f"{name}: must be finite, got {x}")
    if positive and x <= 0.0:
        raise InputError(f"{name}: must be > 0, got {x}")
    if minimum is not None and x < minimum:
        raise InputError(f"{name}: must be >= {minimum}, got {x}")
    return x


def as_rotation(value, name: str, tol: float = 1e-2) -> np.ndarray:
    """Return the nearest rotation matrix to ``value`` (polar decomposition).

    Accepts matrices orthonormal to ``tol`` (the book prints its rotations to three
    decimals) and rejects anything further from SO(3).
    """
    m = as_array(value, name, (3, 3))
    u, _, vt = np.linalg.svd(m)
    r = u @ vt
    if np.linalg.det(r) < 0 or np.max(np.abs(m - r)) > tol:
        raise InputError(f"{name}: not a rotation matrix (orthonormal with det +1, to {tol})")
    return r
