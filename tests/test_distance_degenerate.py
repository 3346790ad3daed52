"""Degenerate configurations: parallel and crossing axes, zero lengths and radii, coincident
centres, containment, exact contact. Every result must be finite and deterministic, satisfy
pb - pa = d n with points on the surfaces, match the plain-numpy reference, and equal the
value the geometry of the configuration implies (derived here, in metres).
"""

from __future__ import annotations

import numpy as np
import pytest

import redundancy.compiled.distance as cd
import redundancy.reference.distance as rf
from redundancy.geometry import Capsule, Cylinder, Sphere, distance

X, Y, Z = np.eye(3)


def sdf(row, x) -> float:
    """Signed distance from point x to a packed solid primitive (a disc's normal is +z)."""
    kind, r = int(row[0]), row[7]
    p0, p1 = row[1:4], row[4:7]
    e = p1 - p0
    length = float(np.linalg.norm(e))
    u = e / length if length > 0 else Z
    if kind == 0:
        return float(np.linalg.norm(x - p0) - r)
    t = float((x - p0) @ u)
    if kind == 1:
        return float(np.linalg.norm(x - (p0 + min(max(t, 0.0), length) * u)) - r)
    rho = float(np.linalg.norm(np.cross(x - p0, u)))
    dx, dy = rho - r, abs(t - 0.5 * length) - 0.5 * length
    return min(max(dx, dy), 0.0) + float(np.hypot(max(dx, 0.0), max(dy, 0.0)))


def check(a, b, expect: float | None = None, normal=None, tol: float = 1e-12):
    """Common contract of one pair; returns the result row [d, pa, pb, n]."""
    ra, rb = a.packed(), b.packed()
    out = np.empty(10)
    d = cd.prim_distance(ra, rb, out)
    again = np.empty(10)
    cd.prim_distance(ra, rb, again)
    np.testing.assert_array_equal(out, again)  # deterministic, bit for bit
    assert np.all(np.isfinite(out))
    pa, pb, n = out[1:4], out[4:7], out[7:10]
    assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(pb - pa, d * n, atol=1e-12)
    assert abs(sdf(ra, pa)) <= 1e-9 and abs(sdf(rb, pb)) <= 1e-9, (sdf(ra, pa), sdf(rb, pb))
    dr, par, pbr, nr = rf.prim_distance(ra, rb)
    np.testing.assert_allclose(out, np.r_[dr, par, pbr, nr], atol=1e-12)
    res = distance(a, b)
    assert res.distance == d
    if expect is not None:
        assert d == pytest.approx(expect, abs=tol)
    if normal is not None:  # up to sign when the configuration is symmetric
        # overlapping pairs with a cylinder: EPA resolves the normal to ~sqrt(tolerance)
        ntol = 1e-8 if d <= 0 and 2 in (ra[0], rb[0]) else 1e-12
        assert abs(float(n @ normal)) == pytest.approx(1.0, abs=ntol)
    assert cd.bound_distance(ra, rb) <= d + 1e-12
    return out


# ----------------------------------------------------------------------------- parallel axes


def test_parallel_axes():
    # side by side: the distance is the axis gap minus the radii, normal across
    out = check(Capsule([0, 0, 0], [0, 0, 1], 0.1), Capsule([0.5, 0, 0.2], [0.5, 0, 1.5], 0.2),
                expect=0.2, normal=X)  # fmt: skip
    # the continuum of closest pairs resolves to the middle of the overlap z in [0.2, 1]
    assert out[3] == pytest.approx(0.6) and out[6] == pytest.approx(0.6)
    check(Cylinder([0, 0, 0], [0, 0, 1], 0.1), Cylinder([0, 0.5, 0.2], [0, 0.5, 1.5], 0.2),
          expect=0.2, normal=Y)  # fmt: skip
    check(Capsule([0, 0, 0], [0, 0, 1], 0.1), Cylinder([0.5, 0, -1], [0.5, 0, 2], 0.2),
          expect=0.2, normal=X)  # fmt: skip
    # overlapping parallel: depth = radii - axis gap, still across the axes
    check(Cylinder([0, 0, 0], [0, 0, 1], 0.3), Cylinder([0.4, 0, 0.2], [0.4, 0, 1.5], 0.2),
          expect=-0.1, normal=X, tol=1e-9)  # fmt: skip
    check(Capsule([0, 0, 0], [0, 0, 1], 0.3), Capsule([0.4, 0, 0.2], [0.4, 0, 1.5], 0.2),
          expect=-0.1, normal=X)  # fmt: skip
    # collinear, end to end: the caps face each other along the axis
    check(Cylinder([0, 0, 0], [0, 0, 1], 0.2), Cylinder([0, 0, 1.5], [0, 0, 2.5], 0.3),
          expect=0.5, normal=Z)  # fmt: skip
    check(Capsule([0, 0, 0], [0, 0, 1], 0.2), Capsule([0, 0, 1.5], [0, 0, 2.5], 0.1),
          expect=0.2, normal=Z)  # fmt: skip
    # anti-parallel axes, and nearly parallel (1e-9 rad): same distance to first order
    check(Cylinder([0, 0, 1], [0, 0, 0], 0.1), Cylinder([0.5, 0, 0.2], [0.5, 0, 1.5], 0.2),
          expect=0.2, normal=X)  # fmt: skip
    check(Cylinder([0, 0, 0], [0, 1e-9, 1], 0.1), Cylinder([0.5, 0, 0.2], [0.5, 0, 1.5], 0.2),
          expect=0.2, normal=X, tol=1e-9)  # fmt: skip


# ----------------------------------------------------------------------------- crossing axes


def test_intersecting_axes():
    # crossing capsules: depth ra + rb, normal across both axes
    check(Capsule([-1, 0, 0], [1, 0, 0], 0.1), Capsule([0, -1, 0], [0, 1, 0], 0.2),
          expect=-0.3, normal=Z)  # fmt: skip
    # long crossing cylinders: sliding sideways (ra + rb) beats clearing an end (h + r)
    check(Cylinder([-1, 0, 0], [1, 0, 0], 0.1), Cylinder([0, -1, 0], [0, 1, 0], 0.2),
          expect=-0.3, normal=Z, tol=1e-9)  # fmt: skip
    # short ones: clearing the end of the first (half-length 0.05 + 0.2) is cheaper
    check(Cylinder([-0.05, 0, 0], [0.05, 0, 0], 0.3), Cylinder([0, -1, 0], [0, 1, 0], 0.2),
          expect=-0.25, normal=X, tol=1e-9)  # fmt: skip
    # axes meeting at an angle, off the centres
    check(Capsule([0, 0, 0], [1, 1, 0], 0.1), Cylinder([0.5, 0.5, -1], [0.5, 0.5, 1], 0.25),
          expect=-0.35, tol=1e-9)  # fmt: skip
    # a sphere centred on a cylinder's axis, nearer the side than the caps
    check(Sphere([0, 0, 0.5], 0.05), Cylinder([0, 0, 0], [0, 0, 1], 0.2), expect=-0.25)


# ----------------------------------------------------------------------------- zero lengths


@pytest.mark.parametrize(
    "other",
    [Sphere([0.3, 0.4, 0], 0.1), Capsule([1, 0, 0], [1, 1, 1], 0.2),
     Cylinder([0, 1, 0], [0, 1, 1], 0.3), Cylinder([0.1, 0, 0], [0.1, 0, 0.5], 0.3)],
    ids=["sphere", "capsule", "cylinder", "cylinder-overlapping"],
)  # fmt: skip
def test_zero_length_segment(other):
    """A zero-length capsule is exactly the sphere; a zero-length cylinder is a flat disc."""
    ball = check(Sphere([0, 0, 0.1], 0.15), other)
    pill = check(Capsule([0, 0, 0.1], [0, 0, 0.1], 0.15), other)
    np.testing.assert_allclose(pill, ball, atol=1e-12)
    check(Cylinder([0.5, 0.5, 0.5], [0.5, 0.5, 0.5], 0.2), other)
    check(other, Cylinder([0.5, 0.5, 0.5], [0.5, 0.5, 0.5], 0.2))


def test_zero_length_cylinder_is_a_disc_normal_to_z():
    disc = Cylinder([0, 0, 0], [0, 0, 0], 0.5)
    check(disc, Sphere([0.1, 0.2, 0.7], 0.2), expect=0.5, normal=Z)  # above the face
    check(disc, Sphere([1.0, 0, 0], 0.1), expect=0.4, normal=X)  # beside the rim
    check(disc, Sphere([0.1, 0, 0], 0.1), expect=-0.1, normal=Z)  # through it
    # a capsule lying on it, a thin cylinder standing on it
    check(disc, Capsule([-1, 0, 0.3], [1, 0, 0.3], 0.1), expect=0.2, normal=Z, tol=1e-9)
    check(disc, Cylinder([0.2, 0, 0.25], [0.2, 0, 1], 0.1), expect=0.25, normal=Z, tol=1e-9)
    # and a point on its face (zero radius, zero length): touching
    check(disc, Sphere([0.1, 0.1, 0], 0.0), expect=0.0)


# ----------------------------------------------------------------------------- coincident


def test_coincident_centres():
    check(Sphere([1, 2, 3], 0.2), Sphere([1, 2, 3], 0.3), expect=-0.5)
    check(Capsule([0, 0, 0], [0, 0, 1], 0.2), Capsule([0, 0, 0], [0, 0, 1], 0.2), expect=-0.4)
    # identical cylinders: slide apart sideways (2r = 0.4) rather than along (L = 1)
    check(Cylinder([0, 0, 0], [0, 0, 1], 0.2), Cylinder([0, 0, 0], [0, 0, 1], 0.2),
          expect=-0.4, tol=1e-9)  # fmt: skip
    # flat and wide: along the axis (L = 0.2) wins over sideways (2r = 1)
    check(Cylinder([0, 0, 0], [0, 0, 0.2], 0.5), Cylinder([0, 0, 0], [0, 0, 0.2], 0.5),
          expect=-0.2, normal=Z, tol=1e-9)  # fmt: skip
    # a sphere at a cylinder's centre: the nearest face is the side (r = 0.2 < L/2 = 0.5)
    check(Sphere([0, 0, 0.5], 0.1), Cylinder([0, 0, 0], [0, 0, 1], 0.2), expect=-0.3)
    check(Cylinder([0, 0, 0], [0, 0, 1], 0.2), Sphere([0, 0, 0.5], 0.1), expect=-0.3)
    # a capsule and a cylinder sharing their centre, crossed
    check(Capsule([-1, 0, 0.5], [1, 0, 0.5], 0.1), Cylinder([0, 0, 0], [0, 0, 1], 0.2),
          expect=-0.3, normal=Y, tol=1e-9)  # fmt: skip


# ----------------------------------------------------------------------------- containment


def test_one_inside_the_other():
    check(Sphere([0.1, 0, 0], 0.1), Sphere([0, 0, 0], 1.0), expect=0.1 - 1.1)
    # sphere inside a cylinder: depth to the nearest face plus the radius
    check(Sphere([0, 0.1, 0.9], 0.05), Cylinder([0, 0, 0], [0, 0, 1], 0.5), expect=-0.15)
    check(Cylinder([0, 0, 0], [0, 0, 1], 0.5), Sphere([0, 0.1, 0.9], 0.05), expect=-0.15)
    # capsule whose axis passes through a big sphere's centre
    check(Capsule([-0.1, 0, 0], [0.1, 0, 0], 0.05), Sphere([0, 0, 0], 1.0), expect=-1.05)
    # small coaxial cylinder inside a big one: out sideways (R + r = 0.6) or along the axis
    # (the shorter way, 0.5 + 0.1 = 0.6 too, or 1.4 upward): depth 0.6
    check(Cylinder([0, 0, 0.4], [0, 0, 0.6], 0.1), Cylinder([0, 0, 0], [0, 0, 2], 0.5),
          expect=-0.6, tol=1e-9)  # fmt: skip
    # capsule fully inside a cylinder, off centre: coal-free value via the support overlap
    a, b = Capsule([0.1, 0, 0.3], [0.1, 0, 0.7], 0.05), Cylinder([0, 0, 0], [0, 0, 1], 0.5)
    out = check(a, b)
    assert out[0] < -0.3


# ----------------------------------------------------------------------------- zero radius


def test_zero_radius():
    check(Sphere([0, 0, 0], 0.0), Sphere([3, 4, 0], 1.0), expect=4.0, normal=[0.6, 0.8, 0])
    check(Sphere([0, 0, 0], 0.0), Sphere([0, 0, 0], 0.0), expect=0.0)  # coincident points
    check(Capsule([0, 0, 0], [1, 0, 0], 0.0), Capsule([0.5, 1, 0], [0.5, 2, 0], 0.0),
          expect=1.0, normal=Y)  # fmt: skip
    # crossing segments touch: zero depth, normal across both
    check(Capsule([-1, 0, 0], [1, 0, 0], 0.0), Capsule([0, -1, 0], [0, 1, 0], 0.0),
          expect=0.0, normal=Z)  # fmt: skip
    # a zero-radius cylinder is its axis segment
    seg = check(Cylinder([0, 0, 0], [0, 0, 1], 0.0), Sphere([0.5, 0, 0.5], 0.1))
    cap = check(Capsule([0, 0, 0], [0, 0, 1], 0.0), Sphere([0.5, 0, 0.5], 0.1))
    np.testing.assert_allclose(seg, cap, atol=1e-12)
    assert seg[0] == pytest.approx(0.4)
    # a point inside a cylinder, and a segment through one (out sideways: r = 0.2 < L/2)
    check(Sphere([0, 0.05, 0.5], 0.0), Cylinder([0, 0, 0], [0, 0, 1], 0.2), expect=-0.15)
    check(Capsule([-1, 0, 0.5], [1, 0, 0.5], 0.0), Cylinder([0, 0, 0], [0, 0, 1], 0.2),
          expect=-0.2, normal=Y, tol=1e-9)  # fmt: skip
    check(Cylinder([-1, 0, 0.5], [1, 0, 0.5], 0.0), Cylinder([0, 0, 0], [0, 0, 1], 0.2),
          expect=-0.2, normal=Y, tol=1e-9)  # fmt: skip


# ----------------------------------------------------------------------------- exact contact


def test_exact_contact():
    check(Sphere([0, 0, 0], 0.5), Sphere([1, 0, 0], 0.5), expect=0.0, normal=X)
    check(Cylinder([0, 0, 0], [0, 0, 1], 0.5), Cylinder([0, 0, 1], [0, 0, 2], 0.3),
          expect=0.0, normal=Z, tol=1e-9)  # fmt: skip
    check(Cylinder([0, 0, 0], [0, 0, 1], 0.25), Cylinder([0.5, 0, 0], [0.5, 0, 1], 0.25),
          expect=0.0, normal=X, tol=1e-9)  # fmt: skip
    check(Capsule([0, 0, 0], [1, 0, 0], 0.5), Cylinder([0.5, 0, 0.5], [0.5, 0, 1.5], 0.2),
          expect=0.0, normal=Z, tol=1e-9)  # fmt: skip


def test_mirror_symmetric_pairs_are_deterministic():
    """Ties (equal faces, equal directions) break the same way every time, both kernels."""
    pairs = [
        (Cylinder([0, 0, -1], [0, 0, 1], 0.5), Cylinder([0, 0, -1], [0, 0, 1], 0.5)),
        (Cylinder([-1, 0, 0], [1, 0, 0], 0.5), Cylinder([0, -1, 0], [0, 1, 0], 0.5)),
        (Sphere([0, 0, 0], 0.5), Cylinder([0, 0, -0.5], [0, 0, 0.5], 0.5)),
        (Capsule([-1, 0, 0], [1, 0, 0], 0.3), Capsule([1, 0, 0], [-1, 0, 0], 0.3)),
    ]
    for a, b in pairs:
        first = check(a, b)
        for _ in range(3):
            np.testing.assert_array_equal(check(a, b), first)
