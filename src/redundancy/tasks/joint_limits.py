"""Joint-limit avoidance, an additional task (Sec. 3.3.3; schedule: our design).

For joint i inside its buffer zone of width beta_i (rad) next to a limit:

    J_c = e_i^T,   z_r_dot = K_c (q_b - q_i),   w = w_max smoothstep(|q_b - q_i| / beta_i)

with q_b the buffer edge (lower + beta or upper - beta): the joint is drawn back to the edge
of the zone with a weight that grows from 0 at the edge to w_max at the limit
(:mod:`redundancy.tasks.schedule`). Weights 1/rad^2, gain 1/s.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .._validate import as_array, as_scalar, describe, holds_bool
from ..exceptions import InputError
from .base import Configuration, TaskTerms, weight_vector
from .frame import as_priority
from .schedule import smoothstep


def _limits(value: ArrayLike, name: str) -> np.ndarray:
    """A vector of limits (rad): numbers, +-inf allowed, no NaN."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):
        raw = np.asarray([None], dtype=object)
    if raw.dtype.kind not in "iuf" or raw.ndim != 1 or holds_bool(value):
        raise InputError(f"{name}: must be a vector of numbers, got {describe(value)}")
    arr = raw.astype(float)
    if np.isnan(arr).any():
        raise InputError(f"{name}: must not be NaN")
    return arr


@dataclass(eq=False)
class JointLimitTask:
    """Keep joints inside ``[lower, upper]`` (rad).

    Args:
        lower, upper: (n,) limits, rad (use -inf/inf to leave a side free).
        buffer: scalar or (n,) width of the zone of influence, rad, > 0.
        weight: scalar or (n,) w_max (1/rad^2); 0 disables a joint. Not given: 100, except
            under ``solver="qp"`` with a :class:`~redundancy.JointPositionLimit`, where the
            hard limit keeps the joints in and the default is 0 (the soft rows would only
            pull against tracking: benchmarks/equal_clearance.py). ``weight_given`` says which.
        gain: K_c (1/s).
    """

    lower: ArrayLike
    upper: ArrayLike
    buffer: ArrayLike = np.radians(10.0)
    weight: ArrayLike | None = None
    gain: float = 1.0
    priority: int = 0
    weight_given: bool = field(init=False, repr=False, default=True)

    def __post_init__(self) -> None:
        self.priority = as_priority(self.priority, f"{type(self).__name__}.priority")
        self.lower = _limits(self.lower, "joint-limit lower")
        self.upper = _limits(self.upper, "joint-limit upper")
        n = self.lower.size
        if self.upper.shape != (n,):
            raise InputError("joint-limit upper: must have the length of lower")
        if np.any(self.lower >= self.upper):
            raise InputError("joint-limit lower: must be < upper for every joint")
        buf = as_array(self.buffer, "joint-limit buffer")
        if buf.ndim > 1 or buf.size not in (1, n):
            raise InputError(
                f"joint-limit buffer: must be a scalar or have shape ({n},), got {buf.shape}"
            )
        self.buffer = np.broadcast_to(buf, (n,)).astype(float)
        if np.any(self.buffer <= 0):
            raise InputError("joint-limit buffer: must be > 0")
        self.weight_given = self.weight is not None
        if self.weight is None:
            self.weight = 100.0
        self.weight = weight_vector(self.weight, "joint-limit weight", n)
        self.gain = as_scalar(self.gain, "joint-limit gain", minimum=0.0)

    def terms(self, config: Configuration, t: float) -> TaskTerms:
        """Rows e_i^T for the joints inside their buffer zone."""
        n = config.robot.n
        if self.lower.size != n:
            raise InputError(
                f"joint-limit lower: joint limits have {self.lower.size} joints, the robot {n}"
            )
        rows, rates, weights, info = [], [], [], []
        for i in range(n):
            if self.weight[i] <= 0:
                continue
            qi = config.q[i]
            if qi < self.lower[i] + self.buffer[i]:
                depth = self.lower[i] + self.buffer[i] - qi
            elif qi > self.upper[i] - self.buffer[i]:
                depth = self.upper[i] - self.buffer[i] - qi
            else:
                continue
            w = self.weight[i] * smoothstep(abs(depth) / self.buffer[i])
            if w <= 0:
                continue
            e = np.zeros(n)
            e[i] = 1.0
            rows.append(e)
            rates.append(self.gain * depth)
            weights.append(w)
            info.append(("joint", i, depth, w))
        return TaskTerms(np.array(rows).reshape(-1, n), np.array(rates), np.array(weights), info)
