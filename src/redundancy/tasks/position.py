"""Position task of a frame (eqs. 3.3.3, 3.3.4, 3.3.10; any frame: :mod:`.frame`).

    J_P column i = z_i x (p - p_i)   (joints before the task's link)
    e_P = P_d - P
    P_r_dot = P_d_dot + K_pP e_P

Weight ``W_P`` is diagonal, in SI: 1/m^2 relative to the damping W_v (1/rad^2). A weight
given in the book's millimetre units is W_P[SI] = 1e6 W_P[mm].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from ..path import Path
from .base import Configuration, TaskTerms, weight_vector
from .frame import DEFAULT_GAIN, FrameTarget, gain_at_period

__all__ = ["DEFAULT_GAIN", "PositionTask", "gain_at_period"]


@dataclass(eq=False)
class PositionTask(FrameTarget):
    """Track the position of a point: by default the end effector along ``path``.

    Args:
        path: desired poses (only positions are used here), or None with ``target``.
        weight: W_P diagonal, scalar or (3,), >= 0, 1/m^2. Default 1e7: the book's
            W_P = 10 per mm^2, against W_v ~ 1 (docs/design.md, "Choosing weights").
        gain: K_pP (1/s), >= 0. Not given: ``DEFAULT_GAIN`` (100), lowered to 1/dt in a
            Controller whose period dt is longer than 10 ms: at the book's 10 ms step
            K dt = 1, dead-beat (the error of one step is corrected in the next, as pink's
            and mink's task gain 1; explicit Euler needs K dt < 2). ``gain_given`` says
            which (docs/design.md, "Choosing weights").
        target: a fixed point (3,) or 4x4 pose (m) instead of a path; ``set_target``.
        link: the link (index into ``robot.frames(q)`` or a name); None: the end effector.
        offset: a point (3,) (m) or 4x4 pose fixed to the link.
        priority: level of the hierarchy (0 first; weights act within a level).
    """

    path: Path | None = None
    weight: ArrayLike = 1e7
    gain: float | None = None
    target: ArrayLike | None = None
    link: int | str | None = None
    offset: ArrayLike | None = None
    priority: int = 0
    gain_given: bool = field(init=False, repr=False, default=True)
    _takes_point = True

    def __post_init__(self) -> None:
        if self.path is None and self.target is None:
            from ..exceptions import InputError

            raise InputError("PositionTask.path: must be a redundancy.Path (or give a target)")
        self.weight = weight_vector(self.weight, "position weight", 3)
        self._init_frame("PositionTask", "position gain")

    def error(self, config: Configuration, t: float) -> np.ndarray:
        """e_P = P_d - P (m)."""
        return self.desired(t)[0] - self.frame(config)[:3, 3]

    def terms(self, config: Configuration, t: float) -> TaskTerms:
        """J_P (3, n), P_r_dot (m/s), W_P."""
        pd, _, vd, _ = self.desired(t)
        e = pd - self.frame(config)[:3, 3]
        return TaskTerms(self.frame_jacobian(config)[:3], vd + self.gain * e, self.weight)
