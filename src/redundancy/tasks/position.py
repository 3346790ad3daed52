"""Position sub-task of the main task (eqs. 3.3.3, 3.3.4, 3.3.10).

    J_P column i = z_i x (p_8 - p_i)
    e_P = P_d - P
    P_r_dot = P_d_dot + K_pP e_P

Weight ``W_P`` is diagonal, in SI: 1/m^2 relative to the damping W_v (1/rad^2). A weight
given in the book's millimetre units is W_P[SI] = 1e6 W_P[mm].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._validate import as_scalar
from ..exceptions import InputError
from ..path import Path
from .base import Configuration, TaskTerms, weight_vector

DEFAULT_GAIN = 100.0  # 1/s: K of a position or orientation task given no gain


def gain_at_period(task, dt: float) -> float:
    """K (1/s) a position or orientation task runs with at control period ``dt`` (s): its
    gain if given, else min(DEFAULT_GAIN, 1/dt) (dead-beat, never unstable)."""
    return task.gain if task.gain_given else min(task.gain, 1.0 / dt)


@dataclass(eq=False)
class PositionTask:
    """Track the end-effector position along ``path``.

    Args:
        path: desired poses (only positions are used here).
        weight: W_P diagonal, scalar or (3,), >= 0, 1/m^2. Default 1e7: the book's
            W_P = 10 per mm^2, against W_v ~ 1 (docs/design.md, "Choosing weights").
        gain: K_pP (1/s), >= 0. Not given: ``DEFAULT_GAIN`` (100), lowered to 1/dt in a
            Controller whose period dt is longer than 10 ms: at the book's 10 ms step
            K dt = 1, dead-beat (the error of one step is corrected in the next, as pink's
            and mink's task gain 1; explicit Euler needs K dt < 2). ``gain_given`` says
            which (docs/design.md, "Choosing weights").
    """

    path: Path
    weight: object = 1e7
    gain: float | None = None
    gain_given: bool = field(init=False, repr=False, default=True)

    def __post_init__(self) -> None:
        if not isinstance(self.path, Path):
            raise InputError(
                f"PositionTask.path: must be a redundancy.Path, got {type(self.path).__name__}"
            )
        self.weight = weight_vector(self.weight, "position weight", 3)
        self.gain_given = self.gain is not None
        if self.gain is None:
            self.gain = DEFAULT_GAIN
        self.gain = as_scalar(self.gain, "position gain", minimum=0.0)

    def error(self, config: Configuration, t: float) -> np.ndarray:
        """e_P = P_d - P (m)."""
        return self.path(t)[0] - config.frames[-1, :3, 3]

    def terms(self, config: Configuration, t: float) -> TaskTerms:
        """J_P (3, n), P_r_dot (m/s), W_P."""
        pd, _, vd, _ = self.path(t)
        e = pd - config.frames[-1, :3, 3]
        return TaskTerms(config.jacobian[:3], vd + self.gain * e, self.weight)
