"""Orientation sub-task of the main task (eqs. 3.3.5, 3.3.6, 3.3.11).

    J_O column i = z_i
    e_O = k sin(phi)            (book; = 1/2 sum_i n_i x n_d,i), or k phi  (form="angle")
    omega_r = omega_d + K_pO e_O

with (k, phi) the axis and angle of R_d R^T, the rotation taking the end-effector frame to
the desired one. Weight ``W_O`` diagonal, 1/rad^2 (no unit conversion needed).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._validate import as_scalar, describe
from ..compiled.pose import FORM_ANGLE, FORM_SIN
from ..exceptions import InputError
from ..path import Path
from ..reference.pose import orientation_error
from .base import Configuration, TaskTerms, weight_vector
from .position import DEFAULT_GAIN

FORMS = {"sin": FORM_SIN, "angle": FORM_ANGLE}


@dataclass(eq=False)
class OrientationTask:
    """Track the end-effector orientation along ``path``.

    Args:
        path: desired poses (only rotations are used here).
        weight: W_O diagonal, scalar or (3,), >= 0, 1/rad^2. Default 1e3: with W_P = 1e7,
            1 rad of orientation error costs what 10 mm of position error does (the book's
            10 per rad^2 makes 1 rad cost what 1 mm does, so orientation gives way first).
        gain: K_pO (1/s), >= 0. Not given: 100, or 1/dt in a Controller whose period is
            longer than 10 ms, as the position task. ``gain_given`` says which.
        form: ``"sin"`` (the book's k sin(phi)) or ``"angle"`` (k phi: zero only when the
            orientations agree, also at phi = pi).
    """

    path: Path
    weight: object = 1e3
    gain: float | None = None
    form: str = "sin"
    gain_given: bool = field(init=False, repr=False, default=True)

    def __post_init__(self) -> None:
        if not isinstance(self.path, Path):
            raise InputError(
                f"OrientationTask.path: must be a redundancy.Path, got {type(self.path).__name__}"
            )
        self.weight = weight_vector(self.weight, "orientation weight", 3)
        self.gain_given = self.gain is not None
        if self.gain is None:
            self.gain = DEFAULT_GAIN
        self.gain = as_scalar(self.gain, "orientation gain", minimum=0.0)
        if not isinstance(self.form, str) or self.form not in FORMS:
            raise InputError(
                f"orientation form: must be one of {tuple(FORMS)}, got {describe(self.form)}"
            )

    def error(self, config: Configuration, t: float) -> np.ndarray:
        """e_O (rad), world frame."""
        return orientation_error(config.frames[-1, :3, :3], self.path(t)[1], FORMS[self.form])

    def terms(self, config: Configuration, t: float) -> TaskTerms:
        """J_O (3, n), omega_r (rad/s), W_O."""
        _, Rd, _, wd = self.path(t)
        e = orientation_error(config.frames[-1, :3, :3], Rd, FORMS[self.form])
        return TaskTerms(config.jacobian[3:], wd + self.gain * e, self.weight)
