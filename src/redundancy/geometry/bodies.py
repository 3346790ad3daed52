"""The arm's collision bodies as geometry primitives, in the world frame."""

from __future__ import annotations

import numpy as np

from .primitives import Primitive, from_packed


def robot_bodies(robot, q) -> list[Primitive]:
    """World-frame primitives (m) of ``robot``'s bodies at joint angles ``q`` (rad), in the
    order of ``robot.bodies``; each moves with its link (``robot.frames(q)[link]``)."""
    return [from_packed(row) for row in robot.bodies_world(np.asarray(q, dtype=float))]


def self_distances(robot, q) -> np.ndarray:
    """Signed distances (m) of ``robot.self_pairs`` at ``q``, one per pair."""
    from .distance import distance

    shapes = robot_bodies(robot, q)
    return np.array([distance(shapes[a], shapes[b]).distance for a, b in robot.self_pairs])
