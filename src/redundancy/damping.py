"""Singularity robustness: the damping W_v of eq. (3.3.8).

* :class:`FixedDamping` -- constant diagonal W_v (Figures 3.12-3.13: W_v = I or 20 I).
* :class:`VariableDamping` -- W_v = w I with ``w = clip(c / sigma_min, w_min, w_max)``,
  sigma_min the smallest singular value of the main-task Jacobian with its position rows
  divided by the characteristic length L (so that metres and radians weigh alike;
  Figure 3.14). ``bound="svd"`` takes sigma_min exactly (from the eigenvalues of
  J J^T, sigma_min^2 = lambda_min), ``bound="gerschgorin"`` takes the cheap lower bound
  sqrt(max(0, min_i (S_ii - sum_{j != i} |S_ij|))) of S = J J^T from Gerschgorin's discs,
  as the book suggests for real time. A bound of 0 gives w_max.

L defaults to the robot's :attr:`~redundancy.Robot.characteristic_length` (the mean distance
between consecutive joint origins at home), the length scale at which a metre of
end-effector motion and a radian of rotation cost about the same joint motion. Units: W_v
is in 1/rad^2, the unit against which all task weights are measured.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._validate import as_array, as_scalar
from .exceptions import InputError


@dataclass(eq=False)
class FixedDamping:
    """W_v = diag(value): scalar or (n,), >= 0 (0 gives the undamped solution)."""

    value: ArrayLike = 1.0

    def __post_init__(self) -> None:
        v = as_array(self.value, "damping value")
        if np.any(v < 0):
            raise InputError(f"damping value must be >= 0, got {v.tolist()}")
        self.value = v

    def matrix(self, J: np.ndarray, length: float) -> np.ndarray:
        n = J.shape[1]
        return np.diag(np.broadcast_to(self.value, (n,)).astype(float))


@dataclass(eq=False)
class VariableDamping:
    """W_v = clip(gain / sigma_min, minimum, maximum) I (see module docstring)."""

    gain: float = 0.1
    minimum: float = 0.0
    maximum: float = 100.0
    length: float | None = None
    bound: str = "svd"

    def __post_init__(self) -> None:
        self.gain = as_scalar(self.gain, "damping gain", minimum=0.0)
        self.minimum = as_scalar(self.minimum, "damping minimum", minimum=0.0)
        self.maximum = as_scalar(self.maximum, "damping maximum", minimum=0.0)
        if self.maximum < self.minimum:
            raise InputError("damping maximum must be >= damping minimum")
        if self.length is not None:
            self.length = as_scalar(self.length, "damping length", positive=True)
        if self.bound not in ("svd", "gerschgorin"):
            raise InputError(f"damping bound must be 'svd' or 'gerschgorin', got {self.bound!r}")

    def sigma_min(self, J: np.ndarray, length: float) -> float:
        """sigma_min (or its Gerschgorin lower bound) of [J_P / L; J_O]."""
        Js = np.vstack([J[:3] / length, J[3:6]])
        S = Js @ Js.T
        if self.bound == "svd":
            lam = np.linalg.eigvalsh(S)[0]
        else:
            lam = np.min(np.diag(S) - (np.abs(S).sum(axis=1) - np.abs(np.diag(S))))
        return float(np.sqrt(lam)) if lam > 0 else 0.0

    def scalar(self, J: np.ndarray, length: float) -> float:
        """The damping w (1/rad^2)."""
        s = self.sigma_min(J, length)
        w = self.maximum if s * self.maximum <= self.gain else self.gain / s
        return max(w, self.minimum)

    def matrix(self, J: np.ndarray, length: float) -> np.ndarray:
        return self.scalar(J, length) * np.eye(J.shape[1])
