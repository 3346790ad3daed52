"""How an obstacle moves: a rigid translation offset(t) (m) with its velocity (m/s).

The controller feeds the obstacle's velocity forward (eq. 3.3.12), so every motion here
gives its exact velocity, not a finite difference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._validate import as_array, as_scalar
from .exceptions import InputError


@dataclass(frozen=True)
class Static:
    """Does not move."""

    def offset(self, t: float) -> np.ndarray:
        return np.zeros(3)

    def velocity(self, t: float) -> np.ndarray:
        return np.zeros(3)


# init=False on the moving ones: the __init__ written out takes array-likes (a generated one
# would be typed by the fields, which hold the converted float64 arrays) and does what the
# generated one did
@dataclass(frozen=True, eq=False, init=False)
class Linear:
    """Straight line at constant ``velocity`` (m/s) from ``t_start`` to ``t_stop`` (s);
    at rest before and after."""

    velocity_mps: np.ndarray
    t_start: float = 0.0
    t_stop: float = np.inf

    def __init__(
        self, velocity_mps: ArrayLike, t_start: float = 0.0, t_stop: float = np.inf
    ) -> None:
        object.__setattr__(self, "velocity_mps", velocity_mps)
        object.__setattr__(self, "t_start", t_start)
        object.__setattr__(self, "t_stop", t_stop)
        self.__post_init__()

    def __post_init__(self) -> None:
        object.__setattr__(self, "velocity_mps", as_array(self.velocity_mps, "velocity", (3,)))
        t0 = as_scalar(self.t_start, "t_start")
        t1 = self.t_stop if self.t_stop == np.inf else as_scalar(self.t_stop, "t_stop")
        object.__setattr__(self, "t_start", t0)
        object.__setattr__(self, "t_stop", t1)
        if not self.t_stop > self.t_start:
            raise InputError("linear motion needs t_stop > t_start")

    def offset(self, t: float) -> np.ndarray:
        tau = min(max(t, self.t_start), self.t_stop) - self.t_start
        return self.velocity_mps * tau

    def velocity(self, t: float) -> np.ndarray:
        return self.velocity_mps.copy() if self.t_start <= t < self.t_stop else np.zeros(3)


@dataclass(frozen=True, eq=False, init=False)
class Waypoints:
    """Piecewise-linear through ``points`` (k, 3) offsets (m) reached at ``times`` (s)."""

    times: np.ndarray
    points: np.ndarray

    def __init__(self, times: ArrayLike, points: ArrayLike) -> None:
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "points", points)
        self.__post_init__()

    def __post_init__(self) -> None:
        ts = as_array(self.times, "waypoint times", (None,))
        if ts.size < 2 or np.any(np.diff(ts) <= 0):
            raise InputError("waypoint times must be >= 2 strictly increasing values")
        object.__setattr__(self, "times", ts)
        object.__setattr__(self, "points", as_array(self.points, "waypoint points", (ts.size, 3)))

    def _seg(self, t: float) -> int:
        return int(
            np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        )

    def offset(self, t: float) -> np.ndarray:
        return np.array([np.interp(t, self.times, self.points[:, i]) for i in range(3)])

    def velocity(self, t: float) -> np.ndarray:
        if t < self.times[0] or t >= self.times[-1]:
            return np.zeros(3)
        k = self._seg(t)
        return (self.points[k + 1] - self.points[k]) / (self.times[k + 1] - self.times[k])


@dataclass(frozen=True, eq=False, init=False)
class Periodic:
    """offset(t) = amplitude sin(2 pi t / period + phase): amplitude (3,) m, period s."""

    amplitude: np.ndarray
    period: float
    phase: float = 0.0

    def __init__(self, amplitude: ArrayLike, period: float, phase: float = 0.0) -> None:
        object.__setattr__(self, "amplitude", amplitude)
        object.__setattr__(self, "period", period)
        object.__setattr__(self, "phase", phase)
        self.__post_init__()

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", as_array(self.amplitude, "amplitude", (3,)))
        as_scalar(self.period, "period", positive=True)
        as_scalar(self.phase, "phase")

    def offset(self, t: float) -> np.ndarray:
        return self.amplitude * np.sin(2 * np.pi * t / self.period + self.phase)

    def velocity(self, t: float) -> np.ndarray:
        w = 2 * np.pi / self.period
        return self.amplitude * w * np.cos(w * t + self.phase)
