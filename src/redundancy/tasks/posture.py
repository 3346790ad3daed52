"""Joint-space tasks: :class:`PostureTask` (every joint toward a reference) and
:class:`JointTask` (chosen joints toward values). Ours, as pink's and mink's posture task.

    J = I (the chosen rows),   q_r_dot = K (q_ref - q),   W = diag(w)

Weights 1/rad^2 (1/m^2 for a prismatic joint), gain 1/s. At a low priority a posture task
spends the redundancy on staying near the reference (default: the robot's home, a
mid-range, contact-free start) without disturbing the levels above.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._validate import as_array, as_scalar
from ..exceptions import InputError
from .base import Configuration, TaskTerms, weight_vector
from .frame import as_priority


def _joint_terms(config: Configuration, ref: np.ndarray, w: np.ndarray, gain: float):
    n = config.robot.n
    return TaskTerms(np.eye(n), gain * (ref - config.q), w)


@dataclass(eq=False)
class PostureTask:
    """Draw every joint toward ``reference`` (rad; None: ``robot.home``).

    Args:
        reference: (n,) joint values, or None for the robot's home.
        weight: scalar or (n,), >= 0, 1/rad^2 (default 1.0).
        gain: K (1/s), >= 0 (default 1.0).
        priority: level of the hierarchy (0 first). A posture task is meant for the lowest.
    """

    reference: ArrayLike | None = None
    weight: ArrayLike = 1.0
    gain: float = 1.0
    priority: int = 0

    def __post_init__(self) -> None:
        if self.reference is not None:
            self.reference = as_array(self.reference, "PostureTask.reference", (None,))
        self._w = self.weight
        self.gain = as_scalar(self.gain, "PostureTask.gain", minimum=0.0)
        self.priority = as_priority(self.priority, "PostureTask.priority")
        if not np.ndim(self.weight) == 0:
            self.weight = as_array(self.weight, "PostureTask.weight", (None,))
            if np.any(self.weight < 0):
                raise InputError("PostureTask.weight: must be >= 0")
        else:
            self.weight = as_scalar(self.weight, "PostureTask.weight", minimum=0.0)

    def resolve(self, robot) -> tuple[np.ndarray, np.ndarray]:
        """(reference (n,), weights (n,)) on ``robot``."""
        n = robot.n
        ref = robot.home if self.reference is None else self.reference
        if ref.shape != (n,):
            raise InputError(f"PostureTask.reference: must have shape ({n},), got {ref.shape}")
        return np.asarray(ref, float), weight_vector(self.weight, "PostureTask.weight", n)

    def error(self, config: Configuration, t: float = 0.0) -> np.ndarray:
        """q_ref - q (rad)."""
        return self.resolve(config.robot)[0] - config.q

    def terms(self, config: Configuration, t: float) -> TaskTerms:
        """I (n, n), K (q_ref - q) (rad/s), the weights."""
        ref, w = self.resolve(config.robot)
        return _joint_terms(config, ref, w, self.gain)


@dataclass(eq=False)
class JointTask:
    """Draw the chosen ``joints`` (indices or names) toward ``values`` (rad, or m).

    Args:
        joints: joint indices (0-based) or names (``robot.joint_names``).
        values: one value per joint (rad; m for prismatic joints).
        weight: scalar or one per joint, >= 0, 1/rad^2 (default 1e3).
        gain: K (1/s), >= 0 (default 10).
        priority: level of the hierarchy (0 first).
    """

    joints: object
    values: ArrayLike
    weight: ArrayLike = 1e3
    gain: float = 10.0
    priority: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.joints, str | int):
            self.joints = [self.joints]
        self.joints = list(self.joints)
        if not self.joints:
            raise InputError("JointTask.joints: must name at least one joint")
        self.values = as_array(self.values, "JointTask.values", (len(self.joints),))
        self.weight = weight_vector(self.weight, "JointTask.weight", len(self.joints))
        self.gain = as_scalar(self.gain, "JointTask.gain", minimum=0.0)
        self.priority = as_priority(self.priority, "JointTask.priority")

    def resolve(self, robot) -> tuple[np.ndarray, np.ndarray]:
        """(reference (n,), weights (n,), zero off the chosen joints) on ``robot``."""
        n = robot.n
        ref, w = np.zeros(n), np.zeros(n)
        for j, v, wj in zip(self.joints, self.values, self.weight, strict=True):
            i = _joint_index(robot, j)
            ref[i], w[i] = v, wj
        return ref, w

    def error(self, config: Configuration, t: float = 0.0) -> np.ndarray:
        """values - q of the chosen joints (rad)."""
        ref, w = self.resolve(config.robot)
        return (ref - config.q)[w > 0]

    def terms(self, config: Configuration, t: float) -> TaskTerms:
        """I (n, n), K (q_ref - q) on the chosen joints (weight 0 elsewhere)."""
        ref, w = self.resolve(config.robot)
        return _joint_terms(config, ref, w, self.gain)


def _joint_index(robot, j) -> int:
    if isinstance(j, str):
        if j not in robot.joint_names:
            raise InputError(
                f"JointTask.joints: {j!r} is not a joint of {robot.name} "
                f"(joints: {', '.join(robot.joint_names)})"
            )
        return robot.joint_names.index(j)
    if isinstance(j, bool) or not isinstance(j, int | np.integer) or not 0 <= j < robot.n:
        raise InputError(f"JointTask.joints: {j!r} is not a joint index in 0..{robot.n - 1}")
    return int(j)
