"""Tasks on any frame of the chain: :class:`FrameTask` (position and orientation) and the
shared pieces of every frame task (link, offset, target, priority).

A frame task acts on a frame rigidly fixed to a link: ``link`` k (an index into
``robot.frames(q)``, 0 the base, n the end effector, or a link name, see
:meth:`redundancy.Robot.link_frame`) and ``offset`` (a point (3,) in m, or a 4x4 pose) in
that link's frame. Its Jacobian (the geometric one of that frame, world axes)

    J_P column k = z_k x (p - p_k),  J_O column k = z_k     for joints k before the link
    (prismatic: J_P column k = z_k, J_O column k = 0; joints past the link: 0)

generalises the book's end-effector Jacobian (eqs. 3.3.3, 3.3.5) and its critical-point
Jacobian (eq. 3.3.14) to any frame. The target follows a :class:`~redundancy.Path` or is
set between steps (``task.set_target(T)``, as in pink and mink); the errors and reference
rates are the book's (eqs. 3.3.4, 3.3.6, 3.3.10, 3.3.11):

    e_P = p_d - p,  x_r,P = v_d + K e_P;   e_O = k sin(phi),  x_r,O = w_d + K e_O.

``priority`` (0 first) puts the task on a level of the strict hierarchy; weights act within a
level (:mod:`redundancy.compiled.stages.hierarchy`, docs/design.md "Priorities").
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .._validate import as_array, as_rotation, as_scalar, describe
from ..exceptions import InputError
from ..path import Path
from ..reference.pose import orientation_error
from .base import Configuration, TaskTerms, weight_vector

MAX_LEVELS = 4  # priority levels the compiled step solves (0 .. MAX_LEVELS - 1)
DEFAULT_GAIN = 100.0  # 1/s: K of a frame task given no gain (lowered to 1/dt, gain_at_period)
# m: an orientation weight given none is the position weight times this squared (1e8 for the
# default 1e7): 1 rad costs what 3.16 m do. Chosen on the seeded random scenes, where a hard
# limit forces the pose off and the weights decide where the error goes: with 1 m (1 rad ~
# 1 m, mink's cost ratio) the p90 final orientation error was 0.01-0.05 rad, with sqrt(10) m
# 0.001-0.005 rad at the same position errors, on seed 0 and on the held-out seed 1
# (docs/design.md "Choosing weights", docs/peers.md "Random scenes")
ORIENTATION_AREA = 10.0  # L^2 (m^2), exact: the weights multiply by it
ORIENTATION_LENGTH = ORIENTATION_AREA**0.5
FORMS = {"sin": 0, "angle": 1}


def as_priority(value, name: str = "priority") -> int:
    """A priority level: an integer in 0 .. MAX_LEVELS - 1 (0 is solved first)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InputError(
            f"{name}: must be an integer in 0..{MAX_LEVELS - 1}, got {describe(value)}"
        )
    if not 0 <= int(value) < MAX_LEVELS:
        raise InputError(f"{name}: must be an integer in 0..{MAX_LEVELS - 1}, got {int(value)}")
    return int(value)


def as_offset(value: ArrayLike | None, name: str = "offset") -> np.ndarray:
    """A 4x4 rigid offset from a point (3,) (m) or a 4x4 pose (rotation checked)."""
    if value is None:
        return np.eye(4)
    a = as_array(value, name)
    if a.shape == (3,):
        T = np.eye(4)
        T[:3, 3] = a
        return T
    if a.shape != (4, 4):
        raise InputError(f"{name}: must be a point (3,) or a 4x4 pose, got shape {a.shape}")
    if not np.allclose(a[3], [0.0, 0.0, 0.0, 1.0]):
        raise InputError(f"{name}: the last row of a 4x4 pose must be [0, 0, 0, 1]")
    T = np.eye(4)
    T[:3, :3] = as_rotation(a[:3, :3], name)
    T[:3, 3] = a[:3, 3]
    return T


def as_pose(value: ArrayLike, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(p (3,), R (3, 3)) from a 4x4 pose."""
    if np.shape(value) != (4, 4):
        raise InputError(f"{name}: must be a 4x4 pose, got shape {np.shape(value)}")
    T = as_offset(value, name)
    return T[:3, 3].copy(), T[:3, :3].copy()


def gain_at_period(task, dt: float) -> float:
    """K (1/s) a frame task runs with at control period ``dt`` (s): its gain if given,
    else min(DEFAULT_GAIN, 1/dt) (dead-beat at 10 ms, never unstable)."""
    return task.gain if task.gain_given else min(task.gain, 1.0 / dt)


class Bindings:
    """The controllers a task runs in, so that ``set_target`` between steps reaches their
    packed rows without repacking (no allocation). Held weakly: a task does not keep a
    controller alive."""

    def __init__(self) -> None:
        self.writers: list = []  # (weak reference to a controller, its method's name, key)

    def add(self, owner, method: str, key) -> None:
        import weakref

        self.writers = [w for w in self.writers if w[0]() is not None]
        self.writers.append((weakref.ref(owner), method, key))

    def notify(self, task) -> None:
        for ref, method, key in self.writers:
            owner = ref()
            if owner is not None:
                getattr(owner, method)(key, task)


@dataclass(eq=False)
class FrameTarget:
    """What every frame task shares: the frame (``link``, ``offset``), the target (``path``
    or a fixed ``target``), ``gain`` and ``priority``. Not a task by itself."""

    def _init_frame(self, kind: str, gain_name: str | None = None) -> None:
        self.offset = as_offset(self.offset, f"{kind}.offset")
        if not isinstance(self.link, str):
            if self.link is not None and (
                isinstance(self.link, bool) or not isinstance(self.link, int | np.integer)
            ):
                raise InputError(
                    f"{kind}.link: must be a link index or name, got {describe(self.link)}"
                )
        self.priority = as_priority(self.priority, f"{kind}.priority")
        self.gain_given = self.gain is not None
        self.gain = as_scalar(
            DEFAULT_GAIN if self.gain is None else self.gain,
            gain_name or f"{kind}.gain",
            minimum=0.0,
        )
        if self.path is not None and not isinstance(self.path, Path):
            raise InputError(
                f"{kind}.path: must be a redundancy.Path, got {type(self.path).__name__}"
            )
        if self.path is not None and self.target is not None:
            raise InputError(f"{kind}: give a path or a target, not both")
        if self.target is not None:
            self._set(self.target, kind)
        self._bindings = Bindings()

    def _set(self, target: ArrayLike, kind: str) -> None:
        T = as_array(target, f"{kind}.target")
        if T.shape == (3,):
            p, R = T, np.eye(3)
            if not getattr(self, "_takes_point", False):
                raise InputError(f"{kind}.target: must be a 4x4 pose, got shape (3,)")
        else:
            p, R = as_pose(T, f"{kind}.target")
        self._p, self._R = np.array(p, dtype=float), R
        self.target = T.copy()

    def set_target(self, target: ArrayLike) -> None:
        """Hold ``target`` from the next step on: a 4x4 pose (m), or a point (3,) for a
        :class:`PositionTask`. Replaces the path, if any; allocation-free in a controller."""
        self._set(target, type(self).__name__)
        self.path = None
        self._bindings.notify(self)

    def desired(self, t: float):
        """(p_d (m), R_d, v_d (m/s), w_d (rad/s)) at time t (s)."""
        if self.path is not None:
            return self.path(t)
        if self.target is None:
            raise InputError(f"{type(self).__name__}: has neither a path nor a target")
        return self._p, self._R, np.zeros(3), np.zeros(3)

    def link_index(self, robot) -> tuple[int, np.ndarray]:
        """(frame index k into ``robot.frames(q)``, 4x4 offset on it) of the task's frame."""
        if self.link is None:
            return robot.n, self.offset
        k, T = robot.link_frame(self.link, f"{type(self).__name__}.link")
        return k, T @ self.offset

    def frame(self, config: Configuration) -> np.ndarray:
        """World pose (4x4, m) of the task's frame."""
        k, T = self.link_index(config.robot)
        return config.frames[k] @ T

    def frame_jacobian(self, config: Configuration) -> np.ndarray:
        """Geometric Jacobian (6, n) of the task's frame: linear (m/s) then angular (rad/s)."""
        return frame_jacobian(config, *self.link_index(config.robot))


def frame_jacobian(config: Configuration, k: int, offset: np.ndarray) -> np.ndarray:
    """Geometric Jacobian (6, n) of the frame ``frames[k] @ offset`` (plain numpy)."""
    robot = config.robot
    p = (config.frames[k] @ offset)[:3, 3]
    J = np.zeros((6, robot.n))
    J[:3] = config.point_jacobian(k, p)
    for j in range(k):
        if robot.jtype[j] != 1.0:
            J[3:, j] = config.axes[j]
    return J


@dataclass(eq=False)
class FrameTask(FrameTarget):
    """Track the pose of a frame fixed to a link: position and orientation.

    Args:
        path: desired poses over time, or None with ``target``.
        target: a fixed 4x4 pose (m); ``set_target(T)`` changes it between steps.
        link: the link (index into ``robot.frames(q)``, or a name); None: the end effector.
        offset: a point (3,) (m) or 4x4 pose fixed to the link.
        position_weight: scalar or (3,), >= 0, 1/m^2 (default 1e7, the book's 10 per mm^2).
        orientation_weight: scalar or (3,), >= 0, 1/rad^2. Not given: the position weight
            times L^2, L = ``ORIENTATION_LENGTH`` = sqrt(10) m (1e8 with the default position
            weight): 1 rad of orientation error costs what 3.16 m of position error do
            (docs/design.md "Choosing weights").
        gain: K (1/s); not given: 100, lowered to 1/dt in a Controller of longer period.
        priority: level of the hierarchy (0 first).
        form: orientation error "sin" (the book's k sin(phi)) or "angle" (k phi).
    """

    path: Path | None = None
    target: ArrayLike | None = None
    link: int | str | None = None
    offset: ArrayLike | None = None
    position_weight: ArrayLike = 1e7
    orientation_weight: ArrayLike | None = None
    gain: float | None = None
    priority: int = 0
    form: str = "sin"
    gain_given: bool = field(init=False, repr=False, default=True)

    def __post_init__(self) -> None:
        self._init_frame("FrameTask")
        self.position_weight = weight_vector(self.position_weight, "FrameTask.position_weight", 3)
        self.orientation_weight_given = self.orientation_weight is not None
        if self.orientation_weight is not None:
            self.orientation_weight = weight_vector(
                self.orientation_weight, "FrameTask.orientation_weight", 3
            )
        if not isinstance(self.form, str) or self.form not in FORMS:
            raise InputError(f"FrameTask.form: must be one of {tuple(FORMS)}, got {self.form!r}")

    def weights(self) -> np.ndarray:
        """The six row weights (1/m^2, then 1/rad^2)."""
        wo = self.orientation_weight
        if wo is None:
            wo = self.position_weight * ORIENTATION_AREA
        return np.concatenate([self.position_weight, wo])

    def error(self, config: Configuration, t: float) -> np.ndarray:
        """[e_P (m); e_O (rad)], world frame."""
        pd, Rd, _, _ = self.desired(t)
        T = self.frame(config)
        return np.concatenate([pd - T[:3, 3], orientation_error(T[:3, :3], Rd, FORMS[self.form])])

    def terms(self, config: Configuration, t: float) -> TaskTerms:
        """The frame Jacobian (6, n), [v_d + K e_P; w_d + K e_O], the six weights."""
        _, _, vd, wd = self.desired(t)
        e = self.error(config, t)
        rate = np.concatenate([vd, wd]) + self.gain * e
        return TaskTerms(self.frame_jacobian(config), rate, self.weights())
