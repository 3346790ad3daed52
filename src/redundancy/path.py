"""Desired end-effector paths: piecewise pose interpolation with exact rates (Sec. 3.3.2.3).

The book interpolates "linearly" between the initial and the final pose. We read that as
linear interpolation of the position and of the rotation matrix's entries, followed by
re-orthonormalisation (polar decomposition, i.e. the nearest rotation), which has the closed
form given in :mod:`redundancy.compiled.pose`. ``mode="slerp"`` gives the geodesic instead.
Times in s, positions in m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._validate import as_array, as_rotation, as_scalar, describe
from .exceptions import InputError
from .reference import pose as rpose

MODES = ("linear", "slerp")


@dataclass(frozen=True, eq=False)
class Path:
    """A desired pose trajectory: rows of segments (see
    :func:`redundancy.reference.pose.segment_row`)."""

    segments: np.ndarray

    @classmethod
    def hold(cls, position: ArrayLike, rotation: ArrayLike) -> Path:
        """Hold one pose forever (for servoing or the moving-obstacle runs)."""
        p = as_array(position, "position", (3,))
        R = as_rotation(rotation, "rotation")
        return cls(rpose.segment_row(0.0, 0.0, p, R, p, R)[None, :])

    @classmethod
    def waypoints(
        cls, times: ArrayLike, positions: ArrayLike, rotations: ArrayLike, mode: str = "linear"
    ) -> Path:
        """Interpolate through poses reached at ``times`` (s, increasing from the first)."""
        if not isinstance(mode, str) or mode not in MODES:
            raise InputError(f"path mode: must be one of {MODES}, got {describe(mode)}")
        ts = as_array(times, "times", (None,))
        if ts.size < 2 or np.any(np.diff(ts) <= 0):
            raise InputError("times: must hold at least two strictly increasing values")
        ps = as_array(positions, "positions", (ts.size, 3))
        if isinstance(rotations, str) or not hasattr(rotations, "__len__"):
            raise InputError("rotations: must be a sequence of 3x3 rotation matrices")
        Rs = [as_rotation(R, f"rotations[{i}]") for i, R in enumerate(rotations)]
        if len(Rs) != ts.size:
            raise InputError(f"rotations: must hold {ts.size} matrices, got {len(Rs)}")
        rows = [
            rpose.segment_row(ts[i], ts[i + 1], ps[i], Rs[i], ps[i + 1], Rs[i + 1], mode)
            for i in range(ts.size - 1)
        ]
        return cls(np.array(rows))

    @classmethod
    def linear(
        cls,
        p0: ArrayLike,
        R0: ArrayLike,
        p1: ArrayLike,
        R1: ArrayLike,
        duration: float,
        mode: str = "linear",
    ) -> Path:
        """From pose (p0, R0) at t = 0 to (p1, R1) at t = ``duration`` (s)."""
        T = as_scalar(duration, "duration", positive=True)
        return cls.waypoints([0.0, T], [p0, p1], [R0, R1], mode)

    @property
    def duration(self) -> float:
        """End time of the last segment (s)."""
        return float(self.segments[-1, 1])

    def __call__(self, t: float):
        """(p_d, R_d, v_d, omega_d) at time ``t`` (s): m, -, m/s, rad/s."""
        return rpose.desired(self.segments, as_scalar(t, "t"))
