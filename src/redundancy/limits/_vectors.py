"""Per-joint limit vectors, checked (shared by the joint limits)."""

from __future__ import annotations

import numpy as np

from .._validate import as_array
from ..exceptions import InputError


def joint_vector(value, name: str, n: int, *, positive: bool = False) -> np.ndarray:
    arr = as_array(value, name)
    arr = np.full(n, float(arr)) if arr.ndim == 0 else arr
    if arr.shape != (n,):
        raise InputError(f"{name} must be a scalar or have shape ({n},), got {arr.shape}")
    if np.isnan(arr).any():
        raise InputError(f"{name} must not be NaN")
    if positive and np.any(arr <= 0):
        raise InputError(f"{name} must be > 0, got {np.round(arr, 6).tolist()}")
    return arr
