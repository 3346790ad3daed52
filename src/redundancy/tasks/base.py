"""The task protocol and the :class:`Configuration` that caches one step's kinematics."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..reference import kinematics as rk
from ..robot import Robot


@dataclass
class Configuration:
    """A robot at joint angles ``q`` (rad), with frames, axes, origins and the
    end-effector Jacobian computed once (plain numpy, the reference path)."""

    robot: Robot
    q: np.ndarray
    frames: np.ndarray = field(init=False)
    axes: np.ndarray = field(init=False)  # world joint axes z_i (n, 3)
    origins: np.ndarray = field(init=False)  # joint origins p_i (n, 3), m
    jacobian: np.ndarray = field(init=False)  # [J_P; J_O] (6, n)

    def __post_init__(self) -> None:
        r = self.robot
        self.q = np.asarray(self.q, dtype=float)
        self.frames = rk.frames(r.P, r.axes, self.q)
        self.axes = np.einsum("nij,nj->ni", self.frames[:-1, :3, :3], r.axes)
        self.origins = self.frames[:-1, :3, 3].copy()
        self.jacobian = rk.jacobian(r.P, r.axes, self.q)

    def point_jacobian(self, link: int, p: np.ndarray) -> np.ndarray:
        """Linear Jacobian (3, n) of world point ``p`` (m) fixed to ``link`` (eq. 3.3.14)."""
        J = np.zeros((3, self.robot.n))
        for k in range(link):
            J[:, k] = np.cross(self.axes[k], p - self.origins[k])
        return J

    def bodies_world(self) -> np.ndarray:
        """World-frame packed primitives (m, 8) of the robot's bodies."""
        b = self.robot.bodies
        out = np.empty((b.shape[0], 8))
        for j, row in enumerate(b):
            T = self.frames[int(row[0])]
            out[j] = [
                row[1],
                *(T[:3, :3] @ row[2:5] + T[:3, 3]),
                *(T[:3, :3] @ row[5:8] + T[:3, 3]),
                row[8],
            ]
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


def weight_vector(value, name: str, size: int) -> np.ndarray:
    """A scalar or per-row weight as a non-negative vector of ``size``."""
    from .._validate import as_array
    from ..exceptions import InputError

    w = as_array(value, name)
    w = np.full(size, float(w)) if w.ndim == 0 else w
    if w.shape != (size,):
        raise InputError(f"{name} must be a scalar or have shape ({size},), got {w.shape}")
    if np.any(w < 0):
        raise InputError(f"{name} must be >= 0, got {w.tolist()}")
    return w
