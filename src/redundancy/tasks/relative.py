"""Relative pose task: frame a's pose in frame b (ours; pink's RelativeFrameTask).

With T_a, T_b the world poses of the two frames and T_r the target pose of a in b, the
desired world pose of a is T_b T_r, and (world axes)

    e_P = p_b + R_b p_r - p_a,           e_O = orientation error of R_a toward R_b R_r
    J_P = J_P,a - J_P,b(p_d),            J_O = J_O,a - J_O,b
    x_r = K [e_P; e_O]

where J_P,b(p_d) is the linear Jacobian of the desired point p_d = p_b + R_b p_r carried
rigidly by frame b's link (eq. 3.3.14), so that d e_P / dt = -J_P q_dot exactly: the rows
measure a's velocity relative to its target on b, and moving both frames together costs
nothing. Weights 1/m^2 and 1/rad^2, gain 1/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._validate import as_scalar, describe
from ..exceptions import InputError
from ..reference.pose import orientation_error
from .base import Configuration, TaskTerms, weight_vector
from .frame import FORMS, Bindings, as_offset, as_priority, frame_jacobian


@dataclass(eq=False)
class RelativeFrameTask:
    """Hold frame ``a``'s pose in frame ``b`` at ``target`` (4x4, m).

    Args:
        link_a, link_b: the links (index into ``robot.frames(q)`` or a name).
        target: pose of frame a in frame b (4x4); ``set_target`` changes it.
        offset_a, offset_b: points (3,) or 4x4 poses fixed to the links (m).
        position_weight, orientation_weight: scalar or (3,), 1/m^2 and 1/rad^2.
        gain: K (1/s). priority: level of the hierarchy (0 first).
    """

    link_a: int | str
    link_b: int | str
    target: ArrayLike | None = None
    offset_a: ArrayLike | None = None
    offset_b: ArrayLike | None = None
    position_weight: ArrayLike = 1e7
    orientation_weight: ArrayLike = 1e5
    gain: float = 10.0
    priority: int = 0

    def __post_init__(self) -> None:
        for nm in ("link_a", "link_b"):
            v = getattr(self, nm)
            if isinstance(v, bool) or not isinstance(v, int | np.integer | str):
                raise InputError(f"RelativeFrameTask.{nm}: must be a link index or name, got "
                                 f"{describe(v)}")  # fmt: skip
        self.offset_a = as_offset(self.offset_a, "RelativeFrameTask.offset_a")
        self.offset_b = as_offset(self.offset_b, "RelativeFrameTask.offset_b")
        self.target = as_offset(self.target, "RelativeFrameTask.target")
        self.position_weight = weight_vector(
            self.position_weight, "RelativeFrameTask.position_weight", 3
        )
        self.orientation_weight = weight_vector(
            self.orientation_weight, "RelativeFrameTask.orientation_weight", 3
        )
        self.gain = as_scalar(self.gain, "RelativeFrameTask.gain", minimum=0.0)
        self.priority = as_priority(self.priority, "RelativeFrameTask.priority")
        self._bindings = Bindings()

    def set_target(self, target: ArrayLike) -> None:
        """Hold pose ``target`` (4x4) of frame a in frame b from the next step on."""
        self.target = as_offset(target, "RelativeFrameTask.target")
        self._bindings.notify(self)

    def frames(self, robot) -> tuple[int, np.ndarray, int, np.ndarray]:
        """(k_a, offset_a, k_b, offset_b): frame indices and 4x4 offsets on them."""
        ka, Ta = robot.link_frame(self.link_a, "RelativeFrameTask.link_a")
        kb, Tb = robot.link_frame(self.link_b, "RelativeFrameTask.link_b")
        return ka, Ta @ self.offset_a, kb, Tb @ self.offset_b

    def error(self, config: Configuration, t: float = 0.0) -> np.ndarray:
        """[e_P (m); e_O (rad)], world axes."""
        ka, Ta, kb, Tb = self.frames(config.robot)
        A = config.frames[ka] @ Ta
        B = config.frames[kb] @ Tb
        D = B @ self.target
        return np.concatenate(
            [D[:3, 3] - A[:3, 3], orientation_error(A[:3, :3], D[:3, :3], FORMS["sin"])]
        )

    def jacobian(self, config: Configuration) -> np.ndarray:
        """(6, n): a's velocity relative to its target on frame b, world axes."""
        ka, Ta, kb, Tb = self.frames(config.robot)
        pd = (config.frames[kb] @ Tb @ self.target)[:3, 3]
        Ja = frame_jacobian(config, ka, Ta)
        Jb = frame_jacobian(config, kb, Tb)
        Jb[:3] = config.point_jacobian(kb, pd)
        return Ja - Jb

    def terms(self, config: Configuration, t: float) -> TaskTerms:
        """J (6, n), K e, the six weights."""
        w = np.concatenate([self.position_weight, self.orientation_weight])
        return TaskTerms(self.jacobian(config), self.gain * self.error(config, t), w)
