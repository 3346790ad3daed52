"""The task protocol and the :class:`Configuration` that caches one step's kinematics."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike

from .._validate import as_array
from ..compiled import warmup as _warmup
from ..reference import kinematics as rk
from ..robot import Robot


def row_distance(a: np.ndarray, b: np.ndarray):
    """(h, p_a, p_b, u) of two packed primitive rows (m): signed distance, critical points
    and unit direction from a to b. The tasks use the geometry layer's distance kernel
    (itself held to its plain-numpy twin and to coal by tests/test_distance*.py), so that
    holding the compiled step to these tasks tests the step's own math."""
    _warmup.distance_ready()
    out = np.empty(10)
    h = _warmup.call("distance", "prim_distance", a, b, out)
    return h, out[1:4], out[4:7], out[7:10]


# init=False: the __init__ written out takes an array-like q (a generated one would be typed
# by the field, which holds the checked float64 array); it does what the generated one did
@dataclass(init=False)
class Configuration:
    """A robot at joint angles ``q`` (rad), with frames, axes, origins and the
    end-effector Jacobian computed once (the numpy reference path).

    The frames come from the robot's (compiled) forward kinematics and the world bodies are
    formed with the kernel's own order of operations, so that the distance queries of the
    tasks see bit-identical primitives: closest points between flat cylinders can jump under
    a 1e-16 change where the set of closest points is not a single pair (parallel faces).
    The Jacobian is the plain-numpy one (:mod:`redundancy.reference.kinematics`).
    """

    robot: Robot
    q: np.ndarray
    frames: np.ndarray = field(init=False)
    axes: np.ndarray = field(init=False)  # world joint axes z_i (n, 3)
    origins: np.ndarray = field(init=False)  # joint origins p_i (n, 3), m
    jacobian: np.ndarray = field(init=False)  # [J_P; J_O] (6, n)

    def __init__(self, robot: Robot, q: ArrayLike) -> None:
        self.robot = r = robot
        self.q = as_array(q, "q", (r.n,))
        self.frames = r.frames(self.q)
        self.axes = np.einsum("nij,nj->ni", self.frames[:-1, :3, :3], r.axes)
        self.origins = self.frames[:-1, :3, 3].copy()
        self.jacobian = rk.jacobian(r.P, r.axes, self.q, r.jtype)

    def point_jacobian(self, link: int, p: ArrayLike) -> np.ndarray:
        """Linear Jacobian (3, n) of world point ``p`` (m) fixed to ``link`` (eq. 3.3.14)."""
        # the tasks' reference path calls this per critical point: convert, do not check
        # (a float64 array passes through as it is)
        p = np.asarray(p, dtype=np.float64)
        J = np.zeros((3, self.robot.n))
        for k in range(link):
            if self.robot.jtype[k] == 1.0:  # prismatic: the point moves along the axis
                J[:, k] = self.axes[k]
            else:
                J[:, k] = np.cross(self.axes[k], p - self.origins[k])
        return J

    def bodies_world(self) -> np.ndarray:
        """World-frame packed primitives (m, 8) of the robot's bodies."""
        b = self.robot.bodies
        T = self.frames[b[:, 0].astype(int)]
        out = np.empty((b.shape[0], 8))
        out[:, 0] = b[:, 1]
        for c, k in ((1, 2), (4, 5)):  # p0, p1: R p + t, summed in the kernel's order
            out[:, c : c + 3] = (
                T[:, :3, 0] * b[:, k, None]
                + T[:, :3, 1] * b[:, k + 1, None]
                + T[:, :3, 2] * b[:, k + 2, None]
                + T[:, :3, 3]
            )
        out[:, 7] = b[:, 8]
        return out


@dataclass
class TaskTerms:
    """One task's contribution: rows ``J`` (r, n), reference rates ``rate`` (r,), and the
    diagonal of its weight ``weight`` (r,); it adds J^T W J to A and J^T W rate to b."""

    J: np.ndarray
    rate: np.ndarray
    weight: np.ndarray
    info: list = field(default_factory=list)


class Task(Protocol):
    """Anything with ``terms(config, t) -> TaskTerms``."""

    def terms(self, config: Configuration, t: float) -> TaskTerms: ...


def weight_vector(value: ArrayLike, name: str, size: int) -> np.ndarray:
    """A scalar or per-row weight as a non-negative vector of ``size``."""
    from .._validate import as_array, describe
    from ..exceptions import InputError

    w = as_array(value, name)
    w = np.full(size, float(w)) if w.ndim == 0 else w
    if w.shape != (size,):
        raise InputError(f"{name}: must be a scalar or have shape ({size},), got {w.shape}")
    if np.any(w < 0):
        raise InputError(f"{name}: must be >= 0, got {describe(w.tolist())}")
    return w
