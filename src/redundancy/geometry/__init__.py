"""Collision geometry: primitives (sphere, capsule, flat cylinder) and exact distances.

All lengths in metres, world coordinates. ``distance(a, b)`` returns the signed distance,
the critical points on both primitives and the unit normal from ``a`` to ``b``; an
:class:`Obstacle` carries its Surface of Influence (``obstacle.soi``). The compiled kernels
behind it (for use inside other numba kernels) are in :mod:`redundancy.compiled.distance`.
"""

from .bodies import robot_bodies, self_distances
from .distance import DistanceResult, distance
from .primitives import (
    CAPSULE,
    CYLINDER,
    SPHERE,
    Capsule,
    Cylinder,
    Obstacle,
    Primitive,
    Sphere,
    from_packed,
    pack,
)

__all__ = [
    "CAPSULE",
    "CYLINDER",
    "SPHERE",
    "Capsule",
    "Cylinder",
    "DistanceResult",
    "Obstacle",
    "Primitive",
    "Sphere",
    "distance",
    "from_packed",
    "pack",
    "robot_bodies",
    "self_distances",
]
