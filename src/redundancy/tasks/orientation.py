"""Orientation task of a frame (eqs. 3.3.5, 3.3.6, 3.3.11; any frame: :mod:`.frame`).

    J_O column i = z_i   (revolute joints before the task's link)
    e_O = k sin(phi)            (book; = 1/2 sum_i n_i x n_d,i), or k phi  (form="angle")
    omega_r = omega_d + K_pO e_O

with (k, phi) the axis and angle of R_d R^T, the rotation taking the task's frame to the
desired one. Weight ``W_O`` diagonal, 1/rad^2 (no unit conversion needed).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .._validate import describe
from ..compiled.pose import FORM_ANGLE, FORM_SIN
from ..exceptions import InputError
from ..path import Path
from ..reference.pose import orientation_error
from .base import Configuration, TaskTerms, weight_vector
from .frame import ORIENTATION_AREA, FrameTarget

FORMS = {"sin": FORM_SIN, "angle": FORM_ANGLE}
# 1/rad^2: W_O of an orientation task given no weight: the default position weight 1e7 1/m^2
# times ORIENTATION_AREA = L^2 = 10 m^2, so 1 rad costs what 3.16 m do (= 1e8;
# docs/design.md "Choosing weights")
DEFAULT_WEIGHT = 1e7 * ORIENTATION_AREA


@dataclass(eq=False)
class OrientationTask(FrameTarget):
    """Track the orientation of a frame: by default the end effector along ``path``.

    Args:
        path: desired poses (only rotations are used here), or None with ``target``.
        weight: W_O diagonal, scalar or (3,), >= 0, 1/rad^2. Not given:
            ``DEFAULT_WEIGHT`` = 1e8, the default W_P times (sqrt(10) m)^2: 1 rad of
            orientation error costs what 3.16 m of position error do (the book's 10 per
            rad^2 against 10 per mm^2 made 1 rad cost what 1 mm does, and the pose gave its
            orientation away first: docs/design.md, "Choosing weights"); ``weight_given``
            says which.
        gain: K_pO (1/s), >= 0. Not given: 100, or 1/dt in a Controller whose period is
            longer than 10 ms, as the position task. ``gain_given`` says which.
        form: ``"sin"`` (the book's k sin(phi)) or ``"angle"`` (k phi: zero only when the
            orientations agree, also at phi = pi).
        target: a fixed 4x4 pose instead of a path; ``set_target``.
        link, offset: the frame (as :class:`~redundancy.PositionTask`); None: end effector.
        priority: level of the hierarchy (0 first; weights act within a level).
    """

    path: Path | None = None
    weight: ArrayLike | None = None
    gain: float | None = None
    form: str = "sin"
    target: ArrayLike | None = None
    link: int | str | None = None
    offset: ArrayLike | None = None
    priority: int = 0
    gain_given: bool = field(init=False, repr=False, default=True)
    weight_given: bool = field(init=False, repr=False, default=True)

    def __post_init__(self) -> None:
        if self.path is None and self.target is None:
            raise InputError("OrientationTask.path: must be a redundancy.Path (or give a target)")
        self.weight_given = self.weight is not None
        self.weight = weight_vector(
            DEFAULT_WEIGHT if self.weight is None else self.weight, "orientation weight", 3
        )
        if not isinstance(self.form, str) or self.form not in FORMS:
            raise InputError(
                f"orientation form: must be one of {tuple(FORMS)}, got {describe(self.form)}"
            )
        self._init_frame("OrientationTask", "orientation gain")

    def error(self, config: Configuration, t: float) -> np.ndarray:
        """e_O (rad), world frame."""
        return orientation_error(self.frame(config)[:3, :3], self.desired(t)[1], FORMS[self.form])

    def terms(self, config: Configuration, t: float) -> TaskTerms:
        """J_O (3, n), omega_r (rad/s), W_O."""
        _, Rd, _, wd = self.desired(t)
        e = orientation_error(self.frame(config)[:3, :3], Rd, FORMS[self.form])
        return TaskTerms(self.frame_jacobian(config)[3:], wd + self.gain * e, self.weight)
