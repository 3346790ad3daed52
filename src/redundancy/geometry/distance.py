"""Signed distance between two primitives, with critical points and normal (metres).

:func:`distance` is a thin wrapper over the compiled kernel
:func:`redundancy.compiled.distance.prim_distance`; see ``docs/geometry.md`` for the
algorithms and tolerances.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..compiled import warmup as _warmup
from ..compiled.distance import OUT_SIZE
from ..exceptions import InputError
from .primitives import Primitive, _Shape

__all__ = ["DistanceResult", "distance"]


@dataclass(frozen=True, eq=False)
class DistanceResult:
    """Critical distance between primitives ``a`` and ``b`` (world frame, metres).

    Attributes:
        distance: signed distance (m), negative when ``a`` and ``b`` overlap. Separated: the
            Euclidean distance (exact for sphere and capsule pairs and sphere-cylinder; for
            pairs of a capsule or cylinder with a cylinder certified within 1e-10 of the pair
            size). Overlapping: minus the length of the translation of ``b`` along ``normal``
            that brings the pair into contact. For sphere and capsule pairs and
            sphere-cylinder pairs that is exactly the penetration depth (the minimum
            translation distance); for a capsule or cylinder with a cylinder it is never less
            than the depth and exceeds it by at most ~1e-9 of the pair size (EPA tolerance).
        point_a: critical point on ``a``'s surface (m). Separated: the point of ``a`` closest
            to ``b``; overlapping: the point of ``a`` that ``point_b`` meets once ``b`` is moved
            by ``-distance * normal`` (the deepest point of ``a`` inside ``b``).
        point_b: critical point on ``b``'s surface (m), likewise; in every case
            ``point_b - point_a == distance * normal`` (to rounding).
        normal: unit vector from ``a`` to ``b``: the direction in which ``b`` should move to
            increase the distance (to separate them when they overlap).
    """

    distance: float
    point_a: np.ndarray
    point_b: np.ndarray
    normal: np.ndarray


def distance(a: Primitive, b: Primitive) -> DistanceResult:
    """Signed distance (m) and critical points between primitives ``a`` and ``b``.

    Works for every pair of :class:`Sphere`, :class:`Capsule` and :class:`Cylinder`
    (positions in metres, world frame) and is deterministic and finite in every case
    (parallel or crossing axes, zero lengths and radii, coincident centres, containment).
    For an :class:`Obstacle` pass ``obstacle.soi`` (avoidance) or ``obstacle.shape``
    (collision).
    """
    if not isinstance(a, _Shape):
        raise InputError(f"distance: a must be a Sphere, Capsule or Cylinder, got "
                         f"{type(a).__name__}")  # fmt: skip
    if not isinstance(b, _Shape):
        raise InputError(f"distance: b must be a Sphere, Capsule or Cylinder, got "
                         f"{type(b).__name__}")  # fmt: skip
    _warmup.distance_ready()
    out = np.empty(OUT_SIZE)
    d = _warmup.call("distance", "prim_distance", a._row, b._row, out)
    out.flags.writeable = False
    return DistanceResult(float(d), out[1:4], out[4:7], out[7:10])
