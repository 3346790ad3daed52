"""Joint position limit, a bound of the QP (ours; the book keeps joint limits as a weighted
task, Sec. 3.3.3).

Step form (mink's configuration limit): q + dt q_dot / gain stays within
[lower + margin, upper - margin], i.e. q_dot_i <= gain (upper_i - margin_i - q_i) / dt and
likewise below; with an acceleration limit also the discrete braking bound (step form:
v (v + a_i dt) <= 2 a_i (room_i - c a_i dt^2), c = (2 - gain)^2 / (8 gain^2); damper form:
sqrt(2 a_i room_i)), so that the joint can still brake in time
(:func:`redundancy.limits.joint_interval.braking_bound`). Damper form: inside a zone next to
a limit, q_dot_i <= gain room_i / zone. Units: rad (m for a prismatic joint), s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._validate import as_scalar
from ..exceptions import InputError
from ._vectors import joint_vector

FORMS = ("step", "damper")


@dataclass(eq=False)
class JointPositionLimit:
    """Keep q_i within [lower_i + margin, upper_i - margin] (rad, or m if prismatic).

    ``form="step"`` (mink's configuration limit): q + dt q_dot / gain stays inside, i.e.
    q_dot_i <= gain (upper_i - margin - q_i) / dt, and likewise below; with an acceleration
    limit also a braking bound, so the joint can still brake in time (step form: the
    discrete braking curve, with which the acceleration limit never has to give way to the
    position limit; :func:`redundancy.limits.joint_interval.braking_bound`).
    ``form="damper"``: inside a zone (rad) next to a limit, q_dot_i <= gain room_i / zone,
    a velocity damper that allows ``gain`` (rad/s) at the zone's edge and 0 at the limit.

    Args:
        lower, upper: (n,) limits; None takes the robot's.
        margin: scalar or (n,) distance kept from the limits (rad), >= 0.
        form: "step" or "damper".
        gain: step form: fraction of the room covered per step, in (0, 1]; damper form:
            the speed (rad/s) allowed at the zone's edge, > 0.
        zone: damper form: width of the zone of influence (rad), > 0.
    """

    lower: ArrayLike | None = None
    upper: ArrayLike | None = None
    margin: ArrayLike = 0.0
    form: str = "step"
    gain: float = 0.95
    zone: float = 0.2

    def __post_init__(self) -> None:
        if self.form not in FORMS:
            raise InputError(f"form must be one of {FORMS}, got {self.form!r}")
        self.gain = as_scalar(self.gain, "gain", positive=True)
        if self.form == "step" and self.gain > 1.0:
            raise InputError(f"gain of the step form must be in (0, 1], got {self.gain}")
        self.zone = as_scalar(self.zone, "zone", positive=True)

    def resolve(self, robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lower, upper, margin) arrays for ``robot``, checked."""
        n = robot.n
        lo = robot.lower if self.lower is None else joint_vector(self.lower, "lower", n)
        hi = robot.upper if self.upper is None else joint_vector(self.upper, "upper", n)
        mg = joint_vector(self.margin, "margin", n)
        if np.any(mg < 0):
            raise InputError("margin must be >= 0")
        if np.any(lo + mg > hi - mg):
            j = int(np.argmax(lo + mg > hi - mg))
            raise InputError(f"joint {j + 1}: lower + margin exceeds upper - margin")
        return lo, hi, mg
