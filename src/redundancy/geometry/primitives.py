"""Collision primitives: spheres, capsules and flat-ended cylinders (metres, world frame).

Each primitive is a frozen dataclass of float64 arrays, validated on construction, with a
packed row for the compiled kernels (:mod:`redundancy.compiled.distance`)::

    [kind, x0, y0, z0, x1, y1, z1, radius]      kind: 0 sphere, 1 capsule, 2 cylinder

A sphere stores its centre twice. A zero-length capsule is a sphere; a zero-length cylinder is
a flat disc, which has no axis of its own: the kernels give it world +z (and a transform cannot
rotate it). An :class:`Obstacle` pairs a primitive with its Surface of Influence (SOI): the
avoidance distance is measured to the SOI, collisions to the obstacle itself.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from .._validate import as_array, as_rotation, as_scalar
from ..compiled.distance import CAPSULE, CYLINDER, ROW_SIZE, SPHERE
from ..exceptions import InputError

__all__ = [
    "CAPSULE",
    "CYLINDER",
    "SPHERE",
    "Capsule",
    "Cylinder",
    "Obstacle",
    "Primitive",
    "Sphere",
    "from_packed",
    "pack",
]


def _point(value: ArrayLike, name: str) -> np.ndarray:
    p = np.array(as_array(value, name, (3,)), dtype=np.float64)  # own copy
    p.flags.writeable = False
    return p


def _rigid(T: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Rotation and translation (m) of a 4x4 homogeneous rigid transform."""
    T = as_array(T, "T", (4, 4))
    if np.max(np.abs(T[3] - (0.0, 0.0, 0.0, 1.0))) > 1e-9:
        raise InputError("T: must be homogeneous (last row [0, 0, 0, 1])")
    return as_rotation(T[:3, :3], "T[:3, :3]"), T[:3, 3].copy()


class _Shape:
    """Behaviour shared by the primitives (value semantics on the packed row)."""

    kind: ClassVar[int]
    _row: np.ndarray

    def packed(self) -> np.ndarray:
        """The packed row, float64 (8,): ``[kind, x0, y0, z0, x1, y1, z1, radius]`` (m)."""
        return self._row.copy()

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and bool(np.array_equal(self._row, other._row))

    def __hash__(self) -> int:
        return hash((type(self).__name__, self._row.tobytes()))

    def _set_row(self, p0: np.ndarray, p1: np.ndarray, r: float) -> None:
        row = np.empty(ROW_SIZE)
        row[0] = self.kind
        row[1:4] = p0
        row[4:7] = p1
        row[7] = r
        row.flags.writeable = False
        object.__setattr__(self, "_row", row)


# init=False: the __init__ written out takes array-likes (a generated one would be typed by
# the fields, which hold the converted float64 arrays); it does what the generated one did
@dataclass(frozen=True, eq=False, init=False)
class Sphere(_Shape):
    """Ball of centre ``center`` (m, world) and radius ``radius`` (m, >= 0)."""

    center: np.ndarray
    radius: float
    _row: np.ndarray = field(init=False, repr=False)
    kind: ClassVar[int] = SPHERE

    def __init__(self, center: ArrayLike, radius: float) -> None:
        object.__setattr__(self, "center", center)
        object.__setattr__(self, "radius", radius)
        self.__post_init__()

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _point(self.center, "Sphere.center"))
        object.__setattr__(self, "radius", as_scalar(self.radius, "Sphere.radius", minimum=0.0))
        self._set_row(self.center, self.center, self.radius)

    def transformed(self, T: ArrayLike) -> Sphere:
        """This sphere moved by the 4x4 rigid transform ``T`` (translation in m)."""
        R, t = _rigid(T)
        return Sphere(R @ self.center + t, self.radius)

    def inflated(self, margin: float) -> Sphere:
        """The sphere grown by ``margin`` (m, >= 0)."""
        m = as_scalar(margin, "margin", minimum=0.0)
        return Sphere(self.center, self.radius + m)


@dataclass(frozen=True, eq=False, init=False)  # __init__ below, as Sphere's
class Capsule(_Shape):
    """Segment ``p0``-``p1`` (m, world) swept by a ball of radius ``radius`` (m, >= 0)."""

    p0: np.ndarray
    p1: np.ndarray
    radius: float
    _row: np.ndarray = field(init=False, repr=False)
    kind: ClassVar[int] = CAPSULE

    def __init__(self, p0: ArrayLike, p1: ArrayLike, radius: float) -> None:
        object.__setattr__(self, "p0", p0)
        object.__setattr__(self, "p1", p1)
        object.__setattr__(self, "radius", radius)
        self.__post_init__()

    def __post_init__(self) -> None:
        object.__setattr__(self, "p0", _point(self.p0, "Capsule.p0"))
        object.__setattr__(self, "p1", _point(self.p1, "Capsule.p1"))
        object.__setattr__(self, "radius", as_scalar(self.radius, "Capsule.radius", minimum=0.0))
        self._set_row(self.p0, self.p1, self.radius)

    def transformed(self, T: ArrayLike) -> Capsule:
        """This capsule moved by the 4x4 rigid transform ``T`` (translation in m)."""
        R, t = _rigid(T)
        return Capsule(R @ self.p0 + t, R @ self.p1 + t, self.radius)

    def inflated(self, margin: float) -> Capsule:
        """The capsule grown by ``margin`` (m, >= 0): exactly its Minkowski sum with a ball."""
        m = as_scalar(margin, "margin", minimum=0.0)
        return Capsule(self.p0, self.p1, self.radius + m)


@dataclass(frozen=True, eq=False, init=False)  # __init__ below, as Sphere's
class Cylinder(_Shape):
    """Solid flat-ended cylinder, axis ``p0`` -> ``p1`` (m, world), radius ``radius`` (m).

    ``p0 == p1`` is a flat disc normal to world +z (a zero-length axis has no direction).
    """

    p0: np.ndarray
    p1: np.ndarray
    radius: float
    _row: np.ndarray = field(init=False, repr=False)
    kind: ClassVar[int] = CYLINDER

    def __init__(self, p0: ArrayLike, p1: ArrayLike, radius: float) -> None:
        object.__setattr__(self, "p0", p0)
        object.__setattr__(self, "p1", p1)
        object.__setattr__(self, "radius", radius)
        self.__post_init__()

    def __post_init__(self) -> None:
        object.__setattr__(self, "p0", _point(self.p0, "Cylinder.p0"))
        object.__setattr__(self, "p1", _point(self.p1, "Cylinder.p1"))
        object.__setattr__(self, "radius", as_scalar(self.radius, "Cylinder.radius", minimum=0.0))
        self._set_row(self.p0, self.p1, self.radius)

    @property
    def axis(self) -> np.ndarray:
        """Unit axis direction (world +z for a zero-length cylinder)."""
        e = self.p1 - self.p0
        n = float(np.sqrt(e @ e))
        return e / n if n > 0.0 else np.array([0.0, 0.0, 1.0])

    def transformed(self, T: ArrayLike) -> Cylinder:
        """This cylinder moved by the 4x4 rigid transform ``T`` (translation in m).

        A zero-length cylinder (disc) keeps its world +z normal: it has no axis to rotate.
        """
        R, t = _rigid(T)
        return Cylinder(R @ self.p0 + t, R @ self.p1 + t, self.radius)

    def inflated(self, margin: float) -> Cylinder:
        """The enclosing cylinder grown by ``margin`` (m, >= 0): radius + margin, and both
        flat ends pushed out by ``margin`` along the axis (it contains every point within
        ``margin`` of this cylinder)."""
        m = as_scalar(margin, "margin", minimum=0.0)
        u = self.axis
        return Cylinder(self.p0 - m * u, self.p1 + m * u, self.radius + m)


Primitive = Sphere | Capsule | Cylinder


def _surface_points(s: _Shape) -> np.ndarray:
    """Points (m) on the surface of ``s``: the extreme points along 14 directions around each
    end for spheres and capsules, 16 points on each rim for cylinders."""
    if isinstance(s, Cylinder):
        u = s.axis
        a = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
        a /= np.linalg.norm(a)
        b = np.cross(u, a)
        th = np.linspace(0.0, 2 * np.pi, 16, endpoint=False)
        rim = s.radius * (np.cos(th)[:, None] * a + np.sin(th)[:, None] * b)
        return np.vstack([s.p0 + rim, s.p1 + rim])
    dirs = np.vstack([np.eye(3), -np.eye(3), np.array(np.meshgrid(*[[-1, 1]] * 3)).T.reshape(-1, 3)
                      / np.sqrt(3)])  # fmt: skip
    ends = [s.center] if isinstance(s, Sphere) else [s.p0, s.p1]
    return np.vstack([e + s.radius * dirs for e in ends])


def _encloses(soi: _Shape, shape: _Shape) -> bool:
    """A necessary test that ``soi`` strictly encloses ``shape``: every sampled surface point
    of ``shape`` lies inside ``soi`` by more than a rounding margin (an SOI equal to or
    smaller than its obstacle fails)."""
    from ..compiled import warmup

    warmup.distance_ready()
    prim_distance = warmup.kernel("distance", "prim_distance")[0]
    pts = _surface_points(shape)
    tol = 1e-9 * (1.0 + float(np.max(np.abs(pts))))
    out = np.empty(10)
    soi_row = soi.packed()
    for p in pts:
        if prim_distance(np.r_[SPHERE, p, p, 0.0], soi_row, out) >= -tol:
            return False
    return True


_BY_KIND = {SPHERE: Sphere, CAPSULE: Capsule, CYLINDER: Cylinder}


def from_packed(row: ArrayLike) -> Primitive:
    """The primitive of a packed row ``[kind, x0, y0, z0, x1, y1, z1, radius]`` (m).

    Inverse of ``.packed()``; a sphere's second point is ignored.
    """
    r = as_array(row, "row", (ROW_SIZE,))
    kind = r[0]
    if kind not in _BY_KIND:
        raise InputError(f"row[0] (kind): must be 0 sphere, 1 capsule or 2 cylinder, got {kind}")
    if kind == SPHERE:
        return Sphere(r[1:4], r[7])
    return _BY_KIND[int(kind)](r[1:4], r[4:7], r[7])


def pack(shapes: Iterable[Primitive]) -> np.ndarray:
    """Packed rows, float64 (m, 8), of a sequence of primitives (for the batch kernels)."""
    if isinstance(shapes, str | _Shape) or not hasattr(shapes, "__iter__"):
        raise InputError(f"shapes: must be a sequence of primitives, got {type(shapes).__name__}")
    rows = []
    for i, s in enumerate(shapes):
        if not isinstance(s, _Shape):
            raise InputError(f"shapes[{i}]: must be a Sphere, Capsule or Cylinder, got "
                             f"{type(s).__name__}")  # fmt: skip
        rows.append(s._row)
    return np.array(rows, dtype=np.float64).reshape(-1, ROW_SIZE)


@dataclass(frozen=True, eq=False)
class Obstacle:
    """An obstacle primitive and its Surface of Influence (SOI).

    The SOI is ``soi_shape`` when given (a larger primitive enclosing ``shape``; enclosure is
    the caller's responsibility), else ``shape`` inflated by ``soi_margin`` (m, >= 0). In the
    book avoidance distances are measured to the SOI, collisions to the obstacle itself.
    """

    shape: Primitive
    soi_margin: float = 0.0
    soi_shape: Primitive | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.shape, _Shape):
            raise InputError(f"Obstacle.shape: must be a Sphere, Capsule or Cylinder, got "
                             f"{type(self.shape).__name__}")  # fmt: skip
        m = as_scalar(self.soi_margin, "Obstacle.soi_margin", minimum=0.0)
        object.__setattr__(self, "soi_margin", m)
        if self.soi_shape is not None:
            if not isinstance(self.soi_shape, _Shape):
                raise InputError(f"Obstacle.soi_shape: must be a Sphere, Capsule or Cylinder, "
                                 f"got {type(self.soi_shape).__name__}")  # fmt: skip
            if m != 0.0:
                raise InputError("Obstacle.soi_shape: give soi_margin or soi_shape, not both")
            if not _encloses(self.soi_shape, self.shape):
                raise InputError(
                    "Obstacle.soi_shape: must enclose the obstacle with room to spare (a "
                    "point of the obstacle's surface is not strictly inside its SOI)"
                )

    @property
    def soi(self) -> Primitive:
        """The Surface of Influence primitive (m)."""
        if self.soi_shape is not None:
            return self.soi_shape
        return self.shape.inflated(self.soi_margin)

    def transformed(self, T: ArrayLike) -> Obstacle:
        """The obstacle (and an explicit SOI) moved by the 4x4 rigid transform ``T``."""
        soi = None if self.soi_shape is None else self.soi_shape.transformed(T)
        return Obstacle(self.shape.transformed(T), self.soi_margin, soi)
