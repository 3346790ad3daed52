"""Joint acceleration limit, a bound of the QP: |q_dot_i - q_dot_prev,i| <= a_i dt, with
q_dot_prev the last command (0 at start or after ``Controller.reset()``); rad/s^2."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import InputError
from ._vectors import joint_vector

#: URDF has no acceleration limits: a robot without them gets a_i = factor * v_i (1/s),
#: i.e. full speed in 0.2 s.
DEFAULT_ACCELERATION_FACTOR = 5.0


@dataclass(eq=False)
class JointAccelerationLimit:
    """|q_dot_i - q_dot_prev,i| <= acceleration_i dt (rad/s^2); None takes the robot's
    ``acceleration`` or, where it has none, DEFAULT_ACCELERATION_FACTOR * velocity."""

    acceleration: ArrayLike | None = None

    def resolve(self, robot) -> np.ndarray:
        a = self.acceleration
        if a is None:
            a = getattr(robot, "acceleration", None)
            if a is None or not np.size(a) or not np.all(np.isfinite(a)):
                a = DEFAULT_ACCELERATION_FACTOR * robot.velocity
        a = joint_vector(a, "acceleration", robot.n, positive=True)
        if not np.all(np.isfinite(a)):
            raise InputError("acceleration limits must be finite")
        return a
