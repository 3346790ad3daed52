"""Joint speed limit, a bound of the QP: |q_dot_i| <= v_i (rad/s, m/s if prismatic)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import InputError
from ._vectors import joint_vector


@dataclass(eq=False)
class JointVelocityLimit:
    """|q_dot_i| <= velocity_i (rad/s, or m/s if prismatic); None takes ``robot.velocity``."""

    velocity: ArrayLike | None = None

    def resolve(self, robot) -> np.ndarray:
        v = robot.velocity if self.velocity is None else self.velocity
        v = joint_vector(v, "velocity", robot.n, positive=True)
        if not np.all(np.isfinite(v)):
            raise InputError("velocity limits must be finite (the robot has none on some joint)")
        return v
