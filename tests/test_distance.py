"""Distances between spheres, capsules and flat cylinders against independent oracles.

Oracles (none shares code with the library):

* coal (hpp-fcl) GJK/EPA and closed forms, on thousands of seeded random poses;
* support functions h(n) written here: for any unit n, ``-(h_a(n) + h_b(-n))`` is a lower
  bound of the signed distance, tight at the optimum; it certifies separated results and
  checks that an overlap's depth is the support overlap along the returned normal;
* signed-distance functions of the solids written here: critical points must lie on the
  surfaces, and sphere-vs-anything distances are ``sdf(centre) - radius`` exactly.

Lengths in metres.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numba
import numpy as np
import pytest

import redundancy.compiled.distance as cd
import redundancy.reference.distance as rf
from redundancy.exceptions import InputError
from redundancy.geometry import (
    Capsule,
    Cylinder,
    DistanceResult,
    Obstacle,
    Sphere,
    distance,
    from_packed,
    pack,
)
from redundancy.reference.kinematics import z_to

coal = pytest.importorskip("coal")

KINDS = {0: "sphere", 1: "capsule", 2: "cylinder"}
PAIRS = [(ka, kb) for ka in KINDS for kb in KINDS]
N_POSES = 400  # per ordered pair type: 3600 random poses against coal in all


# ----------------------------------------------------------------------------- generators


def random_row(rng, kind: int, spread: float = 1.0) -> np.ndarray:
    """A random packed primitive: centre in a cube of half-side ``spread`` (m)."""
    p0 = rng.uniform(-spread, spread, 3)
    r = rng.uniform(0.05, 0.5)
    if kind == 0:
        return np.r_[0.0, p0, p0, r]
    p1 = p0 + rng.normal(size=3) * rng.uniform(0.1, 1.0)
    return np.r_[float(kind), p0, p1, r]


def random_rows(seed: int, ka: int, kb: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    a = np.array([random_row(rng, ka) for _ in range(n)])
    b = np.array([random_row(rng, kb) for _ in range(n)])
    return a, b


def run_batch(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    pairs = np.c_[np.arange(len(a)), np.arange(len(b))].astype(np.int64)
    out = np.empty((len(a), 10))
    cd.batch_distance(a, b, pairs, out)
    return out


# ----------------------------------------------------------------------------- oracles


def _axis(row):
    p0, p1 = row[1:4], row[4:7]
    e = p1 - p0
    length = float(np.linalg.norm(e))
    u = e / length if length > 0 else np.array([0.0, 0.0, 1.0])
    return p0, p1, u, length


def support(row, n: np.ndarray) -> np.ndarray:
    """Support function h(n) = max over the solid of n.x for unit directions n (k, 3)."""
    kind, r = int(row[0]), row[7]
    p0, p1, u, length = _axis(row)
    if kind == 0:
        return n @ p0 + r
    if kind == 1:
        return np.maximum(n @ p0, n @ p1) + r
    c = 0.5 * (p0 + p1)
    # |n x u| rather than sqrt(1 - (n.u)^2): no cancellation near the axis
    return n @ c + 0.5 * length * np.abs(n @ u) + r * np.linalg.norm(np.cross(n, u), axis=-1)


def overlap_along(a, b, n: np.ndarray) -> np.ndarray:
    """h_a(n) + h_b(-n): minus a lower bound of the signed distance, per direction."""
    return support(a, n) + support(b, -n)


def sdf(row, x: np.ndarray) -> float:
    """Signed distance from point x to the solid primitive (negative inside)."""
    kind, r = int(row[0]), row[7]
    p0, p1, u, length = _axis(row)
    if kind == 0:
        return float(np.linalg.norm(x - p0) - r)
    t = float((x - p0) @ u)
    if kind == 1:
        q = p0 + min(max(t, 0.0), length) * u
        return float(np.linalg.norm(x - q) - r)
    rho = float(np.linalg.norm(np.cross(x - p0, u)))
    dx, dy = rho - r, abs(t - 0.5 * length) - 0.5 * length
    return min(max(dx, dy), 0.0) + float(np.hypot(max(dx, 0.0), max(dy, 0.0)))


def fibonacci_sphere(k: int) -> np.ndarray:
    i = np.arange(k) + 0.5
    phi = np.arccos(1.0 - 2.0 * i / k)
    th = np.pi * (1.0 + 5.0**0.5) * i
    return np.c_[np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)]


DIRS = fibonacci_sphere(4000)


def min_overlap(a, b) -> float:
    """Global minimum over unit n of h_a(n) + h_b(-n) (= the depth when overlapping).

    Brute force: a dense grid, then a pattern search on the sphere from the 8 best points.
    """
    g = overlap_along(a, b, DIRS)
    best = float(g.min())
    rng = np.random.default_rng(0)
    for n in DIRS[np.argsort(g)[:8]]:
        val = float(overlap_along(a, b, n[None])[0])
        step = 0.05
        while step > 1e-11:
            # random tangent frame each round so kinks along great circles do not trap it
            t1 = np.cross(n, rng.normal(size=3))
            t1 /= np.linalg.norm(t1)
            t2 = np.cross(n, t1)
            ang = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
            cand = n + step * (np.outer(np.cos(ang), t1) + np.outer(np.sin(ang), t2))
            cand /= np.linalg.norm(cand, axis=1, keepdims=True)
            gv = overlap_along(a, b, cand)
            k = int(np.argmin(gv))
            if gv[k] < val:
                n, val = cand[k], float(gv[k])
            else:
                step *= 0.5
        best = min(best, val)
    return best


def to_coal(row):
    kind, r = int(row[0]), row[7]
    p0, p1, u, length = _axis(row)
    if kind == 0:
        return coal.Sphere(r), coal.Transform3s(np.eye(3), p0)
    geom = coal.Capsule(r, length) if kind == 1 else coal.Cylinder(r, length)
    return geom, coal.Transform3s(z_to(u), 0.5 * (p0 + p1))


def coal_distance(a, b, tight: bool = True) -> float:
    """coal's signed distance; ``tight`` GJK tolerance for separated pairs (EPA default)."""
    ga, ta = to_coal(a)
    gb, tb = to_coal(b)
    req = coal.DistanceRequest()
    if tight:
        req.gjk_tolerance = 1e-12
        req.gjk_max_iterations = 1000
    res = coal.DistanceResult()
    coal.distance(ga, ta, gb, tb, req, res)
    return float(res.min_distance)


def pair_scale(a, b) -> float:
    """Size of the pair (m): the scale of the documented relative tolerances."""

    def radius(row):
        h = 0.5 * np.linalg.norm(row[4:7] - row[1:4]) if row[0] else 0.0
        return float(np.hypot(h, row[7]))

    ca = 0.5 * (a[1:4] + (a[4:7] if a[0] else a[1:4]))
    cb = 0.5 * (b[1:4] + (b[4:7] if b[0] else b[1:4]))
    return float(np.linalg.norm(ca - cb)) + radius(a) + radius(b)


# ----------------------------------------------------------------------------- vs coal


@pytest.mark.parametrize(("ka", "kb"), PAIRS, ids=[f"{KINDS[a]}-{KINDS[b]}" for a, b in PAIRS])
def test_against_coal(ka, kb):
    """Signed distances agree with coal: 1e-9 m without cylinders; cylinders within coal's
    own accuracy (its GJK ~1e-6 on curved shapes, its EPA ~1e-6 with default settings)."""
    a, b = random_rows(100 + 3 * ka + kb, ka, kb, N_POSES)
    out = run_batch(a, b)
    has_cyl = 2 in (ka, kb)
    n_overlap = 0
    for i in range(N_POSES):
        d = out[i, 0]
        dc = coal_distance(a[i], b[i])
        if dc <= 1e-6:
            n_overlap += 1
            if ka == 0 or kb == 0:
                continue  # coal's sphere-cylinder depth is wrong (checked by sdf below)
            dc = coal_distance(a[i], b[i], tight=False)
        tol = (5e-6 if dc < 0 else 2e-6) if has_cyl else 1e-9
        assert abs(d - dc) <= tol, (i, d, dc, a[i], b[i])
    assert 0 < n_overlap < N_POSES  # both regimes exercised


@pytest.mark.parametrize("kb", list(KINDS), ids=list(KINDS.values()))
def test_sphere_exact_by_sdf(kb):
    """Sphere (centre c, radius r) vs any solid B: d = sdf_B(c) - r exactly, both signs."""
    a, b = random_rows(200 + kb, 0, kb, N_POSES)
    out = run_batch(a, b)
    out_rev = run_batch(b, a)
    for i in range(N_POSES):
        expect = sdf(b[i], a[i, 1:4]) - a[i, 7]
        assert abs(out[i, 0] - expect) <= 1e-12 * (1 + abs(expect)) + 1e-15, (i, out[i, 0])
        assert out_rev[i, 0] == pytest.approx(out[i, 0], abs=1e-15)


# ----------------------------------------------------------------------------- certificates


@pytest.mark.parametrize(("ka", "kb"), PAIRS, ids=[f"{KINDS[a]}-{KINDS[b]}" for a, b in PAIRS])
def test_critical_points_and_normal(ka, kb):
    """Points on the surfaces, |n| = 1, pb - pa = d n, and d certified by the supports."""
    a, b = random_rows(300 + 3 * ka + kb, ka, kb, N_POSES)
    out = run_batch(a, b)
    for i in range(N_POSES):
        d, pa, pb, n = out[i, 0], out[i, 1:4], out[i, 4:7], out[i, 7:10]
        s = pair_scale(a[i], b[i])
        assert np.all(np.isfinite(out[i]))
        assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(pb - pa, d * n, atol=1e-12 * s)
        surf = 1e-12 * s if 2 not in (ka, kb) else 1e-8 * s
        assert abs(sdf(a[i], pa)) <= surf, (i, sdf(a[i], pa))
        assert abs(sdf(b[i], pb)) <= surf, (i, sdf(b[i], pb))
        # any direction gives a lower bound of d; at the returned normal it is (nearly) tight
        lower = -float(overlap_along(a[i], b[i], n[None])[0])
        if d >= 0:  # |pb - pa| = d is achieved, so d is also an upper bound: certified
            assert -1e-12 * s <= d - lower <= 1e-9 * s, (i, d, lower)
        elif 2 not in (ka, kb) or 0 in (ka, kb):  # closed forms: the exact support overlap
            assert lower == pytest.approx(d, abs=1e-12 * s)
        else:  # moving b by -d n brings it into contact: never less than the support overlap
            assert -1e-12 * s <= d - lower <= 1e-8 * s, (i, d, lower)


@pytest.mark.parametrize(("ka", "kb"), [(1, 2), (2, 1), (2, 2)])
def test_cylinder_depth_is_global_minimum(ka, kb):
    """EPA finds the smallest support overlap: no direction (brute-force search) beats it."""
    a, b = random_rows(400 + 3 * ka + kb, ka, kb, 500)
    out = run_batch(a, b)
    idx = np.flatnonzero(out[:, 0] < 0)[:25]
    assert len(idx) >= 20
    for i in idx:
        depth = -out[i, 0]
        brute = min_overlap(a[i], b[i])
        assert depth <= brute + 1e-9 * pair_scale(a[i], b[i]), (i, depth, brute)


# ----------------------------------------------------------------------------- compiled twins


@pytest.mark.parametrize(("ka", "kb"), PAIRS, ids=[f"{KINDS[a]}-{KINDS[b]}" for a, b in PAIRS])
def test_compiled_matches_reference(ka, kb):
    """The numba kernel and the plain-numpy reference compute the same numbers."""
    n = 60 if 2 in (ka, kb) else 200
    a, b = random_rows(500 + 3 * ka + kb, ka, kb, n)
    out = run_batch(a, b)
    for i in range(n):
        d, pa, pb, nr = rf.prim_distance(a[i], b[i])
        np.testing.assert_allclose(out[i], np.r_[d, pa, pb, nr], rtol=0, atol=1e-12)
        assert rf.bound_distance(a[i], b[i]) == pytest.approx(
            cd.bound_distance(a[i], b[i]), abs=1e-12
        )
    np.testing.assert_allclose(rf.batch_distance(a, b, np.c_[np.arange(n), np.arange(n)]), out,
                               atol=1e-12)  # fmt: skip


def test_prim_distance_matches_batch_and_public_api():
    rng = np.random.default_rng(7)
    rows = np.array([random_row(rng, k % 3) for k in range(30)])
    pairs = np.array([(i, j) for i in range(30) for j in range(30)], dtype=np.int64)
    out = np.empty((len(pairs), 10))
    cd.batch_distance(rows, rows, pairs, out)
    one = np.empty(10)
    for k, (i, j) in enumerate(pairs):
        assert cd.prim_distance(rows[i], rows[j], one) == out[k, 0]
        np.testing.assert_array_equal(one, out[k])
        res = distance(from_packed(rows[i]), from_packed(rows[j]))
        assert isinstance(res, DistanceResult)
        np.testing.assert_array_equal(np.r_[res.distance, res.point_a, res.point_b, res.normal],
                                      out[k])  # fmt: skip


def test_kernels_callable_from_njit_with_row_views():
    @numba.njit
    def nearest(prims, obstacle, scratch):
        best = np.inf
        for i in range(prims.shape[0]):
            if cd.bound_distance(prims[i], obstacle) < best:
                d = cd.prim_distance(prims[i], obstacle, scratch[i])
                best = min(best, d)
        return best

    rng = np.random.default_rng(8)
    prims = np.array([random_row(rng, 2) for _ in range(12)])
    obst = random_row(rng, 0)
    scratch = np.zeros((12, 10))
    expect = min(rf.prim_distance(p, obst)[0] for p in prims)
    assert nearest(prims, obst, scratch) == pytest.approx(expect, abs=1e-12)


def test_kernels_allocate_nothing_per_pair():
    """Heap allocations per batch call do not grow with the number of pairs (only the
    argument boxing at the Python boundary allocates), cylinders and EPA included."""
    code = """
import numpy as np
from numba.core.runtime import rtsys
import redundancy.compiled.distance as cd
rng = np.random.default_rng(3)
rows = np.array([np.r_[float(k % 3), rng.uniform(-0.5, 0.5, 6), 0.3] for k in range(40)])
rows[rows[:, 0] == 0, 4:7] = rows[rows[:, 0] == 0, 1:4]
pairs = np.array([(i, j) for i in range(40) for j in range(40)], dtype=np.int64)
out = np.empty((len(pairs), 10))
counts = []
for n in (1, len(pairs)):
    cd.batch_distance(rows, rows, pairs[:n], out)
    before = rtsys.get_allocation_stats().alloc
    cd.batch_distance(rows, rows, pairs[:n], out)
    counts.append(rtsys.get_allocation_stats().alloc - before)
assert (out[:, 0] < 0).sum() > 100, "exercise the overlap (EPA) paths too"
print(counts[0], counts[1])
"""
    env = dict(os.environ, NUMBA_NRT_STATS="1")
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         timeout=300)  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    one, many = map(int, res.stdout.split())
    assert one == many, (one, many)


def test_bound_is_a_lower_bound():
    for ka, kb in PAIRS:
        a, b = random_rows(600 + 3 * ka + kb, ka, kb, 300)
        out = run_batch(a, b)
        for i in range(300):
            lb = cd.bound_distance(a[i], b[i])
            assert lb <= out[i, 0] + 1e-12, (ka, kb, i)
            assert lb == pytest.approx(cd.bound_distance(b[i], a[i]), abs=1e-15)


def test_swapping_arguments():
    """d(a, b) = d(b, a); points swap and the normal flips (generic poses: unique optimum)."""
    for ka, kb in PAIRS:
        a, b = random_rows(700 + 3 * ka + kb, ka, kb, 150)
        ab, ba = run_batch(a, b), run_batch(b, a)
        s = 1e-8 if 2 in (ka, kb) else 1e-12
        np.testing.assert_allclose(ab[:, 0], ba[:, 0], atol=s)
        sep = ab[:, 0] > 1e-3  # separated: the closest points are unique
        np.testing.assert_allclose(ab[sep, 1:4], ba[sep, 4:7], atol=1e3 * s)
        np.testing.assert_allclose(ab[sep, 7:10], -ba[sep, 7:10], atol=1e3 * s)


# ----------------------------------------------------------------------------- primitives API


def test_packed_round_trip_and_values():
    shapes = [Sphere([1, 2, 3], 0.5), Capsule([0, 0, 0], [1, 0, 0], 0.1),
              Cylinder([0, 0, 1], [0, 1, 1], 0.2)]  # fmt: skip
    rows = pack(shapes)
    assert rows.shape == (3, 8) and rows.dtype == np.float64
    np.testing.assert_array_equal(rows[0], [0, 1, 2, 3, 1, 2, 3, 0.5])
    np.testing.assert_array_equal(rows[1], [1, 0, 0, 0, 1, 0, 0, 0.1])
    np.testing.assert_array_equal(rows[2], [2, 0, 0, 1, 0, 1, 1, 0.2])
    for s, r in zip(shapes, rows, strict=True):
        assert from_packed(r) == s
        assert hash(from_packed(s.packed())) == hash(s)
        p = s.packed()
        p[7] = 9.0  # a copy: the primitive is immutable
        assert s.packed()[7] != 9.0
    assert cd.SPHERE == 0 and cd.CAPSULE == 1 and cd.CYLINDER == 2


def test_transformed_moves_points_rigidly():
    c, s = np.cos(0.3), np.sin(0.3)
    T = np.array([[c, -s, 0, 1.0], [s, c, 0, -2.0], [0, 0, 1, 0.5], [0, 0, 0, 1]])
    cyl = Cylinder([0.1, 0.2, 0.3], [0.4, -0.5, 0.6], 0.2)
    moved = cyl.transformed(T)
    np.testing.assert_allclose(moved.p0, T[:3, :3] @ cyl.p0 + T[:3, 3])
    np.testing.assert_allclose(moved.p1, T[:3, :3] @ cyl.p1 + T[:3, 3])
    assert moved.radius == cyl.radius and type(moved) is Cylinder
    sph = Sphere([1, 1, 1], 0.3)
    # distances are invariant under a rigid motion of both
    d0 = distance(cyl, sph).distance
    assert distance(moved, sph.transformed(T)).distance == pytest.approx(d0, abs=1e-12)
    assert Capsule([0, 0, 0], [1, 0, 0], 0.1).transformed(T).p1 == pytest.approx(
        T[:3, :3] @ [1, 0, 0] + T[:3, 3]
    )


def test_inflated_encloses_the_margin():
    cyl = Cylinder([0, 0, 0], [0, 0, 2], 0.5)
    big = cyl.inflated(0.1)
    np.testing.assert_allclose(big.p0, [0, 0, -0.1])
    np.testing.assert_allclose(big.p1, [0, 0, 2.1])
    assert big.radius == pytest.approx(0.6)
    assert Capsule([0, 0, 0], [1, 0, 0], 0.2).inflated(0.3).radius == pytest.approx(0.5)
    assert Sphere([0, 0, 0], 0.2).inflated(0.0) == Sphere([0, 0, 0], 0.2)
    # every point within the margin of the cylinder is inside the inflated one
    rng = np.random.default_rng(9)
    for shape in (cyl, Capsule([0, 0, 0], [1, 1, 0], 0.2), Sphere([0, 0, 1], 0.4)):
        soi = shape.inflated(0.1).packed()
        for _ in range(200):
            x = rng.uniform(-1.5, 2.5, 3)
            if sdf(shape.packed(), x) <= 0.1:
                assert sdf(soi, x) <= 1e-12


def test_obstacle_soi():
    ob = Obstacle(Cylinder([0, 0, 0], [0, 0, 1], 0.2), soi_margin=0.05)
    assert ob.soi == ob.shape.inflated(0.05)
    arm = Sphere([0.3, 0, 0.5], 0.06)
    # the arm is clear of the obstacle but inside its SOI
    assert distance(arm, ob.shape).distance > 0 > distance(arm, ob.soi).distance
    explicit = Obstacle(Sphere([0, 0, 0], 0.1), soi_shape=Sphere([0, 0, 0], 0.3))
    assert explicit.soi.radius == 0.3
    T = np.eye(4)
    T[:3, 3] = [1, 2, 3]
    moved = explicit.transformed(T)
    np.testing.assert_allclose(moved.soi.center, [1, 2, 3])
    np.testing.assert_allclose(moved.shape.center, [1, 2, 3])


# ----------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    ("build", "name"),
    [
        (lambda: Cylinder([0, 0, 0], [0, 0, 1], -1.0), "Cylinder.radius"),
        (lambda: Capsule([0, 0, 0], [0, 0, 1], float("nan")), "Capsule.radius"),
        (lambda: Sphere([0, 0], 1.0), "Sphere.center"),
        (lambda: Sphere([0, 0, np.inf], 1.0), "Sphere.center"),
        (lambda: Capsule([0, 0, 0], [[0, 0, 1]], 0.1), "Capsule.p1"),
        (lambda: Cylinder("abc", [0, 0, 1], 0.1), "Cylinder.p0"),
        (lambda: Sphere([0, 0, 0], "big"), "Sphere.radius"),
        (lambda: Sphere([0, 0, 0], 1.0).inflated(-0.1), "margin"),
        (lambda: Sphere([0, 0, 0], 1.0).transformed(np.eye(3)), "T"),
        (lambda: Sphere([0, 0, 0], 1.0).transformed(2 * np.eye(4)), "T"),
        (lambda: Sphere([0, 0, 0], 1.0).transformed(np.diag([2.0, 1, 1, 1])), "T[:3, :3]"),
        (lambda: from_packed([3, 0, 0, 0, 0, 0, 0, 1]), "kind"),
        (lambda: from_packed([0, 0, 0, 0]), "row"),
        (lambda: from_packed([2, 0, 0, 0, 0, 0, 1, -1]), "Cylinder.radius"),
        (lambda: Obstacle(Sphere([0, 0, 0], 1.0), soi_margin=-1.0), "soi_margin"),
        (lambda: Obstacle("sphere"), "Obstacle.shape"),
        (lambda: distance(Sphere([0, 0, 0], 1.0), [0, 0, 0]), "b must be"),
        (lambda: pack([Sphere([0, 0, 0], 1.0), 3]), "shapes[1]"),
    ],
)
def test_input_errors_are_one_line_and_name_the_argument(build, name):
    with pytest.raises(InputError) as err:
        build()
    msg = str(err.value)
    assert name in msg and "\n" not in msg


def test_results_are_immutable_values():
    res = distance(Sphere([0, 0, 0], 1.0), Sphere([3, 0, 0], 1.0))
    assert res.distance == pytest.approx(1.0)
    with pytest.raises(ValueError):
        res.point_a[0] = 5.0
    s = Sphere([0, 0, 0], 1.0)
    with pytest.raises(ValueError):
        s.center[0] = 1.0
