"""The arm's collision bodies as geometry primitives, in the world frame."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .primitives import Primitive, from_packed

if TYPE_CHECKING:
    from ..robot import Robot


def robot_bodies(robot: Robot, q: ArrayLike) -> list[Primitive]:
    """World-frame primitives (m) of ``robot``'s bodies at joint angles ``q`` (rad), in the
    order of ``robot.bodies``; each moves with its link (``robot.frames(q)[link]``)."""
    return [from_packed(row) for row in robot.bodies_world(np.asarray(q, dtype=float))]


def self_distances(robot: Robot, q: ArrayLike) -> np.ndarray:
    """Signed distances (m) of ``robot.self_pairs`` at ``q``, one per pair."""
    from .distance import distance

    shapes = robot_bodies(robot, q)
    return np.array([distance(shapes[a], shapes[b]).distance for a, b in robot.self_pairs])
