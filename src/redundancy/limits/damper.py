"""Collision limits: velocity dampers on distances (Faverjon-Tournassoud; ours, beside the
book's weighted obstacle and self-collision tasks).

For each arm-obstacle pair and each self pair closer than the influence distance d_i (m),
with d (m) the exact signed distance of the primitives (the one the soft tasks use):

    d_dot >= -xi (d - d_s) / (d_i - d_s)

xi (m/s) is the approach speed allowed at d_i, falling to 0 at the safety distance d_s and
turning into a push-out below it. For an obstacle moving at v (m/s),
d_dot = r q_dot + u^T v with r = -u^T J(p_a) and u the unit normal from the arm to the
obstacle: its velocity is fed forward (the book's MOCA idea), so a moving obstacle is met
by the arm moving away in time, not by the damper noticing after the fact. In discrete time
(explicit Euler, period dt) the damper keeps d - d_s >= (d_0 - d_s)(1 - dt xi / (d_i - d_s))^k
to first order, which needs dt xi < d_i - d_s (checked).

A damper given no ``speed`` closes the gap at a default rate r = xi / (d_i - d_s):
20 1/s for obstacles, 25 1/s for self pairs, so that d - d_s shrinks by at most 20-25 % per
10 ms step (ours, chosen on benchmarks/equal_clearance.py: at the former 5-11 1/s the arm
gives way early and slowly and tracks 2x worse than mink, whose limit closes 85 % of the
gap per step; at 50 1/s the self pairs cost tracking again; at 30 1/s the seeded crossing
scenes of tests/test_limits.py need relaxing where the acceleration limits leave the arm
too little braking). With a period dt > 0.5 / r the default is lowered to
xi = 0.5 (d_i - d_s) / dt, half the stable bound; a speed given is kept as given.

The row is linear in q_dot and the distance is not, so a step can end closer than
d + dt d_dot (a link turning while it slides past: 0.4 mm below d_s on the README's scene).
With ``correct`` (default, ours) each row is tightened by the error the last step's
prediction of its distance turned out to have (a one-step disturbance observer, applied
when the steps come every dt; :mod:`redundancy.compiled.stages.limits`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from .._validate import as_scalar
from ..exceptions import InputError


@dataclass(eq=False)
class Damper:
    safety: float
    influence: float
    speed: float | None
    speed_given: bool = field(init=False, repr=False, default=True)
    default_rate: ClassVar[float] = 20.0  # 1/s: xi / (d_i - d_s) when no speed is given

    def __post_init__(self) -> None:
        if not isinstance(getattr(self, "correct", True), bool):
            raise InputError(f"correct: must be True or False, got {self.correct!r}")
        self.safety = as_scalar(self.safety, "safety", minimum=0.0)
        self.influence = as_scalar(self.influence, "influence", positive=True)
        if self.influence <= self.safety:
            raise InputError(f"influence ({self.influence} m) must exceed safety ({self.safety} m)")
        self.speed_given = self.speed is not None
        if self.speed is None:
            self.speed = self.default_rate * (self.influence - self.safety)
        self.speed = as_scalar(self.speed, "speed", positive=True)

    def at_period(self, dt: float):
        """This damper for control period ``dt`` (s): itself, or, when its speed is the
        default and dt > 0.5 / rate, a copy with xi = 0.5 (d_i - d_s) / dt."""
        span = self.influence - self.safety
        if self.speed_given or dt * self.speed <= 0.5 * span:
            return self
        out = replace(self, speed=0.5 * span / dt)
        out.speed_given = False
        return out

    def check_period(self, dt: float) -> None:
        """The damper is stable in discrete time only for dt xi < d_i - d_s."""
        if dt * self.speed >= self.influence - self.safety:
            raise InputError(
                f"speed: dt * speed ({dt * self.speed:.4g} m) must be below influence - safety "
                f"({self.influence - self.safety:.4g} m) for a stable damper"
            )

    def corrected(self, lower: float, d: float, predicted: float, dt: float) -> float:
        """The row's lower bound ``lower`` (m/s) tightened by the last step's prediction error
        e = d - predicted (m) when e < 0: lower - max(e, -0.1 (d_i - d_s)) / dt; unchanged
        when ``correct`` is off or there is no prediction (NaN)."""
        if not getattr(self, "correct", True) or not np.isfinite(predicted):
            return lower
        e = d - predicted
        if e >= 0.0:
            return lower
        return lower - max(e, -0.1 * (self.influence - self.safety)) / dt

    def lower_bound(self, d: np.ndarray) -> np.ndarray:
        """The damper's lower bound on d_dot (m/s) at distances d (m)."""
        return -self.speed * (np.asarray(d) - self.safety) / (self.influence - self.safety)
