"""Numba kernels: signed distances and critical points between spheres, capsules, cylinders.

Every length is in metres, in world coordinates.

Packed primitive row (a contract with the other kernels), float64[8]::

    [kind, x0, y0, z0, x1, y1, z1, radius]

with ``kind`` = :data:`SPHERE` (0, ``p1`` stored equal to ``p0`` and ignored),
:data:`CAPSULE` (1, the segment ``p0-p1`` swept by a ball) or :data:`CYLINDER` (2, flat-ended,
axis from ``p0`` to ``p1``). A zero-length cylinder has no axis of its own: it is a flat disc
normal to world +z.

Result row, float64[10]::

    [d, pa_x, pa_y, pa_z, pb_x, pb_y, pb_z, n_x, n_y, n_z]

``d`` is the signed distance (negative when the primitives overlap), ``pa``/``pb`` the critical
points on ``a`` and ``b`` (closest points; when overlapping, the contact points once ``b`` is
moved by ``-d * n``), ``n`` the unit normal from ``a`` to ``b``. In every case
``pb - pa = d * n`` (to rounding), and moving ``b`` by ``-d * n`` when ``d < 0`` brings the
pair into contact.

Algorithms (details and measured accuracy in ``docs/geometry.md``; ``S`` is the pair size,
:func:`_pair_scale`):

* a sphere is a capsule with a zero-length segment and a zero-radius cylinder is a capsule of
  radius 0, so every pair without a (fat) cylinder is a pair of *swept segments*: the closest
  points of the two core segments (clamped parameters, parallel segments resolved to the middle
  of their overlap) give the exact distance ``|q - p| - ra - rb``; when the primitives overlap
  its magnitude is exactly the penetration depth (minimum translation distance);
* sphere-cylinder: the closest point of the solid cylinder to the centre, closed form, exact
  (also the penetration depth);
* capsule-cylinder and cylinder-cylinder, separated: exact shortcuts when the closest points of
  the axes' capsules fall on the cylinders' sides; then certified fast paths (a segment end by
  the closed form, a segment or side against a rim circle by Newton, a rim over an end face,
  rim against rim by Newton on the direction), each accepted only when it passes GJK's own
  duality-gap test (:func:`_certified`); otherwise GJK on the support functions of
  the cores (segment, cylinder), stopped when its duality gap (a certified error bound) is
  below ``GJK_TOL * S``; where GJK stalls (a segment or side nearly touching a rim) a 1-D
  convex search along the segment finishes exactly;
* overlapping: EPA on the cores (gap below ``EPA_TOL * S``, at most ``EPA_MAX_VERTS``), then a
  second GJK with ``b`` moved out along EPA's normal, which yields the translation ``tau`` that
  brings ``b`` exactly into contact with ``a``: ``d = -|tau|`` (>= the true depth, within about
  ``EPA_TOL * S`` of it), ``n = tau / |tau|``, and the contact points.

The kernels allocate nothing on the heap: vectors are tuples of scalars, and the GJK simplex and
EPA polytope live in fixed-size stack buffers (:func:`_stack_f64`, :func:`_stack_i64`).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

SPHERE = 0
CAPSULE = 1
CYLINDER = 2
ROW_SIZE = 8
OUT_SIZE = 10

#: GJK stops when (upper - lower bound of the distance) <= GJK_TOL * S, S the pair size (m).
GJK_TOL = 1e-10
GJK_MAX_ITER = 96
#: EPA stops when (upper - lower bound of the depth) <= EPA_TOL * S.
EPA_TOL = 1e-9
EPA_MAX_VERTS = 128
_EPA_MAX_FACES = 2 * EPA_MAX_VERTS
_EPA_MAX_EDGES = 3 * EPA_MAX_VERTS

# Supports treat |cos| <= 1e-12 as exactly perpendicular/parallel so that flat features
# (caps, side lines) return their middle: witness points then sit mid-contact.
_SUPPORT_EPS2 = 1e-24
# Nearly parallel segments (sin^2 of the angle below this) are treated as parallel.
_PARALLEL_EPS = 1e-12
# Relative size (squared) below which a difference vector is treated as zero.
_ZERO_EPS2 = 1e-28

_GJK_BUF = 28  # 4 simplex points (12) + 4 support points on a (12) + 4 weights
_EPA_VBUF = 3 * EPA_MAX_VERTS
_EPA_FBUF = 3 * _EPA_MAX_FACES
_EPA_EBUF = 2 * _EPA_MAX_EDGES

_INF = np.inf


# ---------------------------------------------------------------------------------------------
# stack buffers
# ---------------------------------------------------------------------------------------------


@intrinsic
def _stack_f64(typingctx, n):
    """Pointer to ``n`` float64 on the caller's stack (``n`` a compile-time constant)."""
    if not isinstance(n, types.IntegerLiteral):
        return None
    size = n.literal_value

    def codegen(context, builder, sig, args):
        return cgutils.alloca_once(builder, context.get_value_type(types.float64), size=size)

    return types.CPointer(types.float64)(n), codegen


@intrinsic
def _stack_i64(typingctx, n):
    """Pointer to ``n`` int64 on the caller's stack (``n`` a compile-time constant)."""
    if not isinstance(n, types.IntegerLiteral):
        return None
    size = n.literal_value

    def codegen(context, builder, sig, args):
        return cgutils.alloca_once(builder, context.get_value_type(types.int64), size=size)

    return types.CPointer(types.int64)(n), codegen


# ---------------------------------------------------------------------------------------------
# 3-vectors as tuples
# ---------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@numba.njit(cache=True)
def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@numba.njit(cache=True)
def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@numba.njit(cache=True)
def _mul(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


@numba.njit(cache=True)
def _div(a, s):
    return (a[0] / s, a[1] / s, a[2] / s)


@numba.njit(cache=True)
def _madd(a, s, b):
    """a + s * b."""
    return (a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2])


@numba.njit(cache=True)
def _neg(a):
    return (-a[0], -a[1], -a[2])


@numba.njit(cache=True)
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@numba.njit(cache=True)
def _clamp01(x):
    if x < 0.0:
        return 0.0
    if x > 1.0:
        return 1.0
    return x


@numba.njit(cache=True)
def _perp(u):
    """A unit vector perpendicular to the unit vector ``u`` (deterministic choice)."""
    ax = abs(u[0])
    ay = abs(u[1])
    az = abs(u[2])
    # cross with the world axis least aligned with u: best conditioned
    if ax <= ay and ax <= az:
        p = (0.0, u[2], -u[1])
    elif ay <= az:
        p = (-u[2], 0.0, u[0])
    else:
        p = (u[1], -u[0], 0.0)
    return _div(p, math.sqrt(_dot(p, p)))


@numba.njit(cache=True)
def _axis(p0, p1):
    """Unit axis and length (m) of segment p0-p1; a zero-length segment gets world +z."""
    e = _sub(p1, p0)
    ll = _dot(e, e)
    if ll > 0.0:
        length = math.sqrt(ll)
        return _div(e, length), length
    return (0.0, 0.0, 1.0), 0.0


# ---------------------------------------------------------------------------------------------
# closed forms: swept segments, point-cylinder
# ---------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def _seg_seg(p0, p1, q0, q1):
    """Parameters (s, t) in [0, 1] of the closest points p0 + s (p1-p0), q0 + t (q1-q0).

    Minimises the squared distance with the parameters clamped to the segments. Parallel
    segments have a continuum of closest pairs: we take the middle of the overlap of their
    projections, a deterministic and symmetric choice.
    """
    d1 = _sub(p1, p0)
    d2 = _sub(q1, q0)
    r = _sub(p0, q0)
    a = _dot(d1, d1)
    e = _dot(d2, d2)
    f = _dot(d2, r)
    if a == 0.0 and e == 0.0:
        return 0.0, 0.0
    if a == 0.0:
        return 0.0, _clamp01(f / e)
    c = _dot(d1, r)
    if e == 0.0:
        return _clamp01(-c / a), 0.0
    b = _dot(d1, d2)
    denom = a * e - b * b
    if denom > _PARALLEL_EPS * a * e:
        s = _clamp01((b * f - c * e) / denom)
    else:
        # projections of q0 and q1 on p's parameter
        s0 = -c / a
        s1 = (b - c) / a
        lo = min(s0, s1)
        hi = max(s0, s1)
        if hi < 0.0:
            s = 0.0
        elif lo > 1.0:
            s = 1.0
        else:
            s = 0.5 * (max(lo, 0.0) + min(hi, 1.0))
    t = (b * s + f) / e
    if t < 0.0:
        t = 0.0
        s = _clamp01(-c / a)
    elif t > 1.0:
        t = 1.0
        s = _clamp01((b - c) / a)
    return s, t


@numba.njit(cache=True, inline="always")
def _fallback_normal(d1, d2, dc):
    """Unit normal for swept segments whose cores touch (no closest-point direction).

    Perpendicular to both segments when they cross (the exact depth direction), otherwise
    perpendicular to the longer one, towards the other centre when possible; oriented so that
    it points from a's centre to b's centre (``dc``) when that is not ambiguous.
    """
    c = _cross(d1, d2)
    cc = _dot(c, c)
    if cc > 0.0 and cc > _ZERO_EPS2 * _dot(d1, d1) * _dot(d2, d2) * 1e4:
        n = _div(c, math.sqrt(cc))
    else:
        e = d1 if _dot(d1, d1) >= _dot(d2, d2) else d2
        ee = _dot(e, e)
        dd = _dot(dc, dc)
        if ee > 0.0:
            pr = _madd(dc, -_dot(dc, e) / ee, e)
            pp = _dot(pr, pr)
            if pp > 0.0 and pp > _ZERO_EPS2 * (dd + ee):
                n = _div(pr, math.sqrt(pp))
            else:
                n = _perp(_div(e, math.sqrt(ee)))
        elif dd > 0.0:
            n = _div(dc, math.sqrt(dd))
        else:
            n = (1.0, 0.0, 0.0)
    if _dot(n, dc) < 0.0:
        n = _neg(n)
    return n


@numba.njit(cache=True, inline="always")
def _swept_pair(p0, p1, ra, q0, q1, rb):
    """Segment p0-p1 swept by radius ra vs segment q0-q1 swept by rb: (d, pa, pb, n). Exact."""
    s, t = _seg_seg(p0, p1, q0, q1)
    d1 = _sub(p1, p0)
    d2 = _sub(q1, q0)
    p = _madd(p0, s, d1)
    q = _madd(q0, t, d2)
    diff = _sub(q, p)
    dd = _dot(diff, diff)
    r = _sub(p0, q0)
    scale2 = _dot(d1, d1) + _dot(d2, d2) + _dot(r, r)
    if dd > 0.0 and dd > _ZERO_EPS2 * scale2:
        dist = math.sqrt(dd)
        n = _div(diff, dist)
    else:
        # cores touch: the depth is ra + rb along any direction normal to both cores
        dist = 0.0
        dc = _sub(_madd(q0, 0.5, d2), _madd(p0, 0.5, d1))
        n = _fallback_normal(d1, d2, dc)
        p = _mul(_add(p, q), 0.5)
        q = p
    return dist - ra - rb, _madd(p, ra, n), _madd(q, -rb, n), n


@numba.njit(cache=True)
def _point_cylinder(c, p0, u, length, r):
    """Signed distance (m) from point c to the solid cylinder (p0, axis u, length, radius r).

    Returns (s, q, nu): q the closest surface point, nu the outward unit normal there, with
    c = q + s * nu (s > 0 outside, s < 0 inside: minus the depth to the nearest face).
    """
    w = _sub(c, p0)
    t = _dot(w, u)
    rad = _madd(w, -t, u)
    rad = _madd(rad, -_dot(rad, u), u)  # keep it exactly radial (see _cyl_support)
    rr = math.sqrt(_dot(rad, rad))
    er = _div(rad, rr) if rr > 0.0 else _perp(u)
    if t < 0.0 or t > length or rr > r:
        tc = min(max(t, 0.0), length)
        rc = min(rr, r)
        q = _madd(_madd(p0, tc, u), rc, er)
        diff = _sub(c, q)
        dd = _dot(diff, diff)
        if dd > 0.0 and dd > _ZERO_EPS2 * (_dot(w, w) + length * length + r * r):
            dist = math.sqrt(dd)
            return dist, q, _div(diff, dist)
    # inside or on the surface: the nearest of the three faces (ties: side, bottom, top)
    d_side = r - rr
    d_bot = t
    d_top = length - t
    if d_side <= d_bot and d_side <= d_top:
        return -d_side, _madd(_madd(p0, t, u), r, er), er
    if d_bot <= d_top:
        return -d_bot, _madd(c, -t, u), _neg(u)
    return -d_top, _madd(c, d_top, u), u


@numba.njit(cache=True, inline="always")
def _sphere_cylinder(c, rs, c0, c1, rc):
    """Sphere (centre c, radius rs) vs cylinder (c0, c1, rc): (d, pa, pb, n). Exact."""
    u, length = _axis(c0, c1)
    s, q, nu = _point_cylinder(c, c0, u, length, rc)
    n = _neg(nu)
    return s - rs, _madd(c, rs, n), q, n


# ---------------------------------------------------------------------------------------------
# GJK / EPA on core shapes: cylinders (c, unit axis u, half-length hh, radius r), r may be 0
# ---------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def _cyl_support(c, u, hh, r, d):
    """Support point (m) of the cylinder in direction d."""
    du = _dot(d, u)
    dd = _dot(d, d)
    s = c
    if du * du > _SUPPORT_EPS2 * dd:
        s = _madd(s, hh if du > 0.0 else -hh, u)
    if r > 0.0:
        rad = _madd(d, -du, u)
        # second pass: when d is nearly axial, rounding leaves rad a large relative axial part
        rad = _madd(rad, -_dot(rad, u), u)
        rr = _dot(rad, rad)
        if rr > _SUPPORT_EPS2 * dd:
            s = _madd(s, r / math.sqrt(rr), rad)
    return s


@numba.njit(cache=True)
def _closest_segment(a, b):
    """Closest point of segment ab to the origin: (mask, la, lb) with point la a + lb b."""
    ab = _sub(b, a)
    den = _dot(ab, ab)
    t = -_dot(a, ab)
    if t <= 0.0 or den <= 0.0:
        return 1, 1.0, 0.0
    if t >= den:
        return 2, 0.0, 1.0
    t = t / den
    return 3, 1.0 - t, t


@numba.njit(cache=True)
def _edge_candidate(best, mask, la, lb, lc, p, q, ip, iq):
    """Keep edge pq (vertex slots ip, iq of a triangle) if it is closer to the origin."""
    m, lp, lq = _closest_segment(p, q)
    x = _add(_mul(p, lp), _mul(q, lq))
    e = _dot(x, x)
    if e < best:
        la = lp if ip == 0 else 0.0
        lb = lp if ip == 1 else (lq if iq == 1 else 0.0)
        lc = lq if iq == 2 else 0.0
        mm = 0
        if m & 1:
            mm |= 1 << ip
        if m & 2:
            mm |= 1 << iq
        return e, mm, la, lb, lc
    return best, mask, la, lb, lc


@numba.njit(cache=True)
def _closest_triangle(a, b, c):
    """Closest point of triangle abc to the origin: (mask, la, lb, lc).

    Projects the origin on the plane, then reads barycentric coordinates as signed areas in
    the coordinate plane where the triangle's projection is largest (well conditioned even
    for slivers, unlike products of dot products). If the projection falls outside, the
    answer is on one of the edges it lies beyond. Flat triangles use their three edges.
    """
    ab = _sub(b, a)
    ac = _sub(c, a)
    n = _cross(ab, ac)
    nn = _dot(n, n)
    if nn > 0.0 and nn > 1e-20 * _dot(ab, ab) * _dot(ac, ac):
        p = _mul(n, _dot(a, n) / nn)
        # drop the axis k where |n_k| is largest; (i, j, k) cyclic so mu = n_k
        ax = abs(n[0])
        ay = abs(n[1])
        az = abs(n[2])
        if ax >= ay and ax >= az:
            i, j, k = 1, 2, 0
        elif ay >= az:
            i, j, k = 2, 0, 1
        else:
            i, j, k = 0, 1, 2
        ca = (b[i] - p[i]) * (c[j] - p[j]) - (b[j] - p[j]) * (c[i] - p[i])
        cb = (c[i] - p[i]) * (a[j] - p[j]) - (c[j] - p[j]) * (a[i] - p[i])
        cc = (a[i] - p[i]) * (b[j] - p[j]) - (a[j] - p[j]) * (b[i] - p[i])
        mu = n[k]
        oa = ca * mu >= 0.0
        ob = cb * mu >= 0.0
        oc = cc * mu >= 0.0
        if oa and ob and oc:
            tot = ca + cb + cc
            return 7, ca / tot, cb / tot, cc / tot
    else:
        oa = False
        ob = False
        oc = False
    best = _INF
    mask = 1
    la = 1.0
    lb = 0.0
    lc = 0.0
    if not oc:
        best, mask, la, lb, lc = _edge_candidate(best, mask, la, lb, lc, a, b, 0, 1)
    if not ob:
        best, mask, la, lb, lc = _edge_candidate(best, mask, la, lb, lc, a, c, 0, 2)
    if not oa:
        best, mask, la, lb, lc = _edge_candidate(best, mask, la, lb, lc, b, c, 1, 2)
    return mask, la, lb, lc


@numba.njit(cache=True)
def _remap(m, i0, i1, i2):
    """Move bits 0, 1, 2 of mask m to bits i0, i1, i2."""
    out = 0
    if m & 1:
        out |= 1 << i0
    if m & 2:
        out |= 1 << i1
    if m & 4:
        out |= 1 << i2
    return out


@numba.njit(cache=True)
def _beyond(p, q, r, o):
    """Is the origin strictly on the far side of face pqr's plane from vertex o?"""
    nrm = _cross(_sub(q, p), _sub(r, p))
    return (-_dot(p, nrm)) * _dot(_sub(o, p), nrm) < 0.0


@numba.njit(cache=True)
def _face_point(p, q, r):
    m, lp, lq, lr = _closest_triangle(p, q, r)
    x = _add(_add(_mul(p, lp), _mul(q, lq)), _mul(r, lr))
    return m, lp, lq, lr, _dot(x, x)


@numba.njit(cache=True, inline="always")
def _closest_tetra(a, b, c, d, la, lb, lc, e_abc):
    """Closest point of tetrahedron abcd to the origin: (mask, la, lb, lc, ld).

    ``abc`` is GJK's previous simplex, whose closest point (weights la, lb, lc, squared
    distance e_abc) is known; d is the new support point. mask 15 means the origin is inside
    (never for a flat tetrahedron). Otherwise the best of the four faces: the plane-side
    tests are unreliable for slivers, the minimum over faces is not.
    """
    ab = _sub(b, a)
    ac = _sub(c, a)
    ad = _sub(d, a)
    vol = _dot(ab, _cross(ac, ad))
    lens = math.sqrt(_dot(ab, ab) * _dot(ac, ac) * _dot(ad, ad))
    if abs(vol) > 1e-12 * lens and not (
        _beyond(a, b, c, d) or _beyond(a, c, d, b) or _beyond(a, d, b, c) or _beyond(b, d, c, a)
    ):
        return 15, 0.25, 0.25, 0.25, 0.25
    best = e_abc
    mask = 7
    w = (la, lb, lc, 0.0)
    m, x, y, z, e = _face_point(a, c, d)
    if e < best:
        best = e
        mask = _remap(m, 0, 2, 3)
        w = (x, 0.0, y, z)
    m, x, y, z, e = _face_point(a, d, b)
    if e < best:
        best = e
        mask = _remap(m, 0, 3, 1)
        w = (x, z, 0.0, y)
    m, x, y, z, e = _face_point(b, d, c)
    if e < best:
        best = e
        mask = _remap(m, 1, 3, 2)
        w = (0.0, x, z, y)
    return mask, w[0], w[1], w[2], w[3]


@numba.njit(cache=True)
def _get3(buf, i):
    return (buf[i], buf[i + 1], buf[i + 2])


@numba.njit(cache=True)
def _set3(buf, i, v):
    buf[i] = v[0]
    buf[i + 1] = v[1]
    buf[i + 2] = v[2]


@numba.njit(cache=True)
def _pair_scale(ca, hha, ra, cb, hhb, rb):
    """Size S (m) of the pair: a bound on |x| over the Minkowski difference a - b."""
    dc = _sub(ca, cb)
    return math.sqrt(_dot(dc, dc)) + math.sqrt(hha * hha + ra * ra) + math.sqrt(hhb * hhb + rb * rb)


# GJK simplex buffer layout: points w_i of a - b at 3i, support points on a at 12 + 3i,
# barycentric weights at 24 + i.
@numba.njit(cache=True)
def _simplex_point(buf, n, off):
    x = 0.0
    y = 0.0
    z = 0.0
    for i in range(n):
        lam = buf[24 + i]
        x += lam * buf[off + 3 * i]
        y += lam * buf[off + 3 * i + 1]
        z += lam * buf[off + 3 * i + 2]
    return (x, y, z)


@numba.njit(cache=True, inline="always")
def _gjk_reduce(buf, n, vv):
    """Replace the simplex by the smallest sub-simplex holding its point closest to the origin.

    ``vv``: squared distance of the previous simplex (the first n - 1 points, weights still
    in the buffer). Writes the barycentric weights; returns the new size (4: origin inside).
    """
    w0 = _get3(buf, 0)
    if n == 1:
        buf[24] = 1.0
        return 1
    w1 = _get3(buf, 3)
    if n == 2:
        mask, l0, l1 = _closest_segment(w0, w1)
        l2 = 0.0
        l3 = 0.0
    elif n == 3:
        mask, l0, l1, l2 = _closest_triangle(w0, w1, _get3(buf, 6))
        l3 = 0.0
    else:
        mask, l0, l1, l2, l3 = _closest_tetra(
            w0, w1, _get3(buf, 6), _get3(buf, 9), buf[24], buf[25], buf[26], vv
        )
        if mask == 15:
            return 4
    lam = (l0, l1, l2, l3)
    m = 0
    for i in range(n):
        if mask & (1 << i):
            if m != i:
                for k in range(3):
                    buf[3 * m + k] = buf[3 * i + k]
                    buf[12 + 3 * m + k] = buf[12 + 3 * i + k]
            buf[24 + m] = lam[i]
            m += 1
    return m


@numba.njit(cache=True)
def _gjk(ca, ua, hha, ra, cb, ub, hhb, rb, seed_a, seed_b, buf, scale):
    """GJK distance between core cylinders a and b (radius 0 = segment), simplex in ``buf``.

    ``seed_a``/``seed_b`` are points inside a and b, a good first guess. Returns
    (overlap, n, v, pa): overlap (the simplex of size n holds the origin), else the closest
    point v of a - b to the origin and its witness pa on a (pb = pa - v).
    """
    tol = GJK_TOL * scale
    touch = 1e-13 * scale
    w = _sub(seed_a, seed_b)
    sa = seed_a
    if _dot(w, w) <= touch * touch:
        # the seed is the origin itself: start from a support point instead (a boundary point)
        dc = _sub(cb, ca)
        d0 = dc if _dot(dc, dc) > 0.0 else (1.0, 0.0, 0.0)
        sa = _cyl_support(ca, ua, hha, ra, d0)
        w = _sub(sa, _cyl_support(cb, ub, hhb, rb, _neg(d0)))
    _set3(buf, 0, w)
    _set3(buf, 12, sa)
    buf[24] = 1.0
    n = 1
    v = w
    for _ in range(GJK_MAX_ITER):
        vv = _dot(v, v)
        if vv <= touch * touch:
            return True, n, v, sa
        sa = _cyl_support(ca, ua, hha, ra, _neg(v))
        w = _sub(sa, _cyl_support(cb, ub, hhb, rb, v))
        # duality gap |v|^2 - v.w = |v| (upper - lower bound of the distance)
        if vv - _dot(v, w) <= tol * math.sqrt(vv):
            break
        _set3(buf, 3 * n, w)
        _set3(buf, 12 + 3 * n, sa)
        n = _gjk_reduce(buf, n + 1, vv)
        if n == 4:
            return True, n, v, sa
        v_new = _simplex_point(buf, n, 0)
        if not _dot(v_new, v_new) < vv:
            # rounding floor (the new simplex contains the old one, so it is no worse)
            return False, n, v_new, _simplex_point(buf, n, 12)
        v = v_new
    return False, n, v, _simplex_point(buf, n, 12)


@numba.njit(cache=True)
def _gjk_epa(ca, ua, hha, ra, cb, ub, hhb, rb, seed_a, seed_b):
    """Signed distance between core cylinders a and b (radius 0 = segment).

    Returns (d, pa, pb, n, gap), gap the certified bound on the error of a separated d (m).
    GJK when separated; EPA for the depth when they overlap. EPA pins the depth down much
    better than the contact position, so an overlap is finished by a second GJK run with b
    moved out along n by the depth (plus a small gap): its closest points give the translation
    tau that brings b exactly into contact, and the result is d = -|tau|, n = tau / |tau|,
    with the contact points (|tau| >= the true depth, and <= EPA's to first order).
    """
    buf = numba.carray(_stack_f64(_GJK_BUF), (_GJK_BUF,))
    scale = _pair_scale(ca, hha, ra, cb, hhb, rb)
    overlap, n, v, pa = _gjk(ca, ua, hha, ra, cb, ub, hhb, rb, seed_a, seed_b, buf, scale)
    if not overlap:
        dist = math.sqrt(_dot(v, v))
        n = _div(_neg(v), dist)
        low = _dot(
            n, _sub(_cyl_support(cb, ub, hhb, rb, _neg(n)), _cyl_support(ca, ua, hha, ra, n))
        )
        return dist, pa, _sub(pa, v), n, dist - low
    d, pa, pb, nrm, in_a, in_b = _epa(ca, ua, hha, ra, cb, ub, hhb, rb, buf, n, scale, _sub(cb, ca))
    if d < 0.0:
        # move b out by the depth plus a clearance small next to it (the clearance times
        # EPA's normal error is what |tau| may overshoot by); seeded with EPA's contact (points
        # inside a and b), the second GJK starts close to its answer
        clear = min(1e-5 * scale, max(1e-9 * scale, -0.01 * d))
        t = _mul(nrm, clear - d)
        apart, _, v2, pa2 = _gjk(
            ca, ua, hha, ra, _add(cb, t), ub, hhb, rb, in_a, _add(in_b, t), buf, scale
        )
        # b moved by tau = t - (their remaining gap) exactly touches a at pa2
        tau = _add(t, v2)
        ln = math.sqrt(_dot(tau, tau))
        if not apart:
            if ln > 1e-8 * scale:
                return -ln, pa2, _sub(pa2, tau), _div(tau, ln), 0.0
            # (all but) touching: tau is rounding noise, the contact normal is the direction
            m = _div(_neg(v2), math.sqrt(_dot(v2, v2)))
            return -ln, pa2, _madd(pa2, -ln, m), m, 0.0
    return d, pa, pb, nrm, 0.0


@numba.njit(cache=True)
def _epa_face(vw, fn, fd, fi, alive, slot, i, j, k):
    a = (vw[i, 0], vw[i, 1], vw[i, 2])
    b = (vw[j, 0], vw[j, 1], vw[j, 2])
    c = (vw[k, 0], vw[k, 1], vw[k, 2])
    nrm = _cross(_sub(b, a), _sub(c, a))
    ln = math.sqrt(_dot(nrm, nrm))
    fi[slot, 0] = i
    fi[slot, 1] = j
    fi[slot, 2] = k
    alive[slot] = 1
    if ln > 0.0:
        nrm = _div(nrm, ln)
        fd[slot] = _dot(nrm, a)
    else:
        fd[slot] = _INF  # zero-area face: never expanded
    fn[slot, 0] = nrm[0]
    fn[slot, 1] = nrm[1]
    fn[slot, 2] = nrm[2]


@numba.njit(cache=True)
def _orient(n, dc):
    return _neg(n) if _dot(n, dc) < 0.0 else n


@numba.njit(cache=True, inline="always")
def _epa(ca, ua, hha, ra, cb, ub, hhb, rb, sbuf, ns, scale, dc):
    """Penetration depth of overlapping core cylinders, from the GJK simplex holding 0.

    Expands a polytope inside a - b towards its boundary point nearest the origin. Returns
    (d, pa, pb, n, in_a, in_b): d <= 0 minus the overlap of the supports along n (an upper
    bound of the depth, within EPA_TOL * S of it when converged), witnesses on the support
    planes, and the contact as points inside a and b (in_a - in_b = the face's closest point).
    """
    vw = numba.carray(_stack_f64(_EPA_VBUF), (EPA_MAX_VERTS, 3))
    va = numba.carray(_stack_f64(_EPA_VBUF), (EPA_MAX_VERTS, 3))
    fn = numba.carray(_stack_f64(_EPA_FBUF), (_EPA_MAX_FACES, 3))
    fd = numba.carray(_stack_f64(_EPA_MAX_FACES), (_EPA_MAX_FACES,))
    fi = numba.carray(_stack_i64(_EPA_FBUF), (_EPA_MAX_FACES, 3))
    alive = numba.carray(_stack_i64(_EPA_MAX_FACES), (_EPA_MAX_FACES,))
    ed = numba.carray(_stack_i64(_EPA_EBUF), (_EPA_MAX_EDGES, 2))
    eps = 1e-12 * scale
    for i in range(ns):
        for k in range(3):
            vw[i, k] = sbuf[3 * i + k]
            va[i, k] = sbuf[12 + 3 * i + k]
    nv = ns
    # witnesses if a - b turns out flat (touching without depth)
    pa_flat = _simplex_point(sbuf, ns, 12) if ns < 4 else ca
    flat_n = (1.0, 0.0, 0.0)

    # -- blow the simplex up to a tetrahedron holding the origin
    if nv == 1:
        w0 = (vw[0, 0], vw[0, 1], vw[0, 2])
        for k in range(6):
            d = (0.0, 0.0, 0.0)
            if k == 0:
                d = (1.0, 0.0, 0.0)
            elif k == 1:
                d = (-1.0, 0.0, 0.0)
            elif k == 2:
                d = (0.0, 1.0, 0.0)
            elif k == 3:
                d = (0.0, -1.0, 0.0)
            elif k == 4:
                d = (0.0, 0.0, 1.0)
            else:
                d = (0.0, 0.0, -1.0)
            sa = _cyl_support(ca, ua, hha, ra, d)
            w = _sub(sa, _cyl_support(cb, ub, hhb, rb, _neg(d)))
            e = _sub(w, w0)
            if _dot(e, e) > eps * eps:
                _set3(vw[1], 0, w)
                _set3(va[1], 0, sa)
                nv = 2
                break
    if nv == 2:
        w0 = (vw[0, 0], vw[0, 1], vw[0, 2])
        e = _sub((vw[1, 0], vw[1, 1], vw[1, 2]), w0)
        e = _div(e, math.sqrt(_dot(e, e)))
        p1 = _perp(e)
        p2 = _cross(e, p1)
        flat_n = p1
        for k in range(4):
            d = p1 if k == 0 else (_neg(p1) if k == 1 else (p2 if k == 2 else _neg(p2)))
            sa = _cyl_support(ca, ua, hha, ra, d)
            w = _sub(sa, _cyl_support(cb, ub, hhb, rb, _neg(d)))
            x = _sub(w, w0)
            x = _madd(x, -_dot(x, e), e)
            if _dot(x, x) > eps * eps:
                _set3(vw[2], 0, w)
                _set3(va[2], 0, sa)
                nv = 3
                break
    if nv == 3:
        w0 = (vw[0, 0], vw[0, 1], vw[0, 2])
        nrm = _cross(
            _sub((vw[1, 0], vw[1, 1], vw[1, 2]), w0), _sub((vw[2, 0], vw[2, 1], vw[2, 2]), w0)
        )
        ln = math.sqrt(_dot(nrm, nrm))
        if ln > 0.0:
            nrm = _div(nrm, ln)
            flat_n = nrm
            sp = _cyl_support(ca, ua, hha, ra, nrm)
            wp = _sub(sp, _cyl_support(cb, ub, hhb, rb, _neg(nrm)))
            sm = _cyl_support(ca, ua, hha, ra, _neg(nrm))
            wm = _sub(sm, _cyl_support(cb, ub, hhb, rb, nrm))
            hp = _dot(nrm, _sub(wp, w0))
            hm = -_dot(nrm, _sub(wm, w0))
            if hp > eps or hm > eps:
                if hp >= hm:
                    _set3(vw[3], 0, wp)
                    _set3(va[3], 0, sp)
                else:
                    _set3(vw[3], 0, wm)
                    _set3(va[3], 0, sm)
                nv = 4
    if nv < 4:
        # a - b is flat (or thinner): the origin lies on it, touching with zero depth
        n = _orient(flat_n, dc)
        return 0.0, pa_flat, pa_flat, n, pa_flat, pa_flat

    # -- initial faces, oriented outwards (away from the opposite vertex)
    for f in range(4):
        if f == 0:
            i, j, k, o = 0, 1, 2, 3
        elif f == 1:
            i, j, k, o = 0, 3, 1, 2
        elif f == 2:
            i, j, k, o = 0, 2, 3, 1
        else:
            i, j, k, o = 1, 3, 2, 0
        a = (vw[i, 0], vw[i, 1], vw[i, 2])
        nrm = _cross(
            _sub((vw[j, 0], vw[j, 1], vw[j, 2]), a), _sub((vw[k, 0], vw[k, 1], vw[k, 2]), a)
        )
        if _dot(nrm, _sub((vw[o, 0], vw[o, 1], vw[o, 2]), a)) > 0.0:
            j, k = k, j
        _epa_face(vw, fn, fd, fi, alive, f, i, j, k)
    nf = 4

    tol = EPA_TOL * scale
    best_up = _INF
    bi = 0
    bj = 0
    bk = 0
    bn = (1.0, 0.0, 0.0)
    bha = 0.0
    bhb = 0.0
    for _ in range(EPA_MAX_VERTS):
        f = -1
        fmin = _INF
        for q in range(nf):
            if alive[q] == 1 and fd[q] < fmin:
                fmin = fd[q]
                f = q
        if f < 0:
            break
        nrm = (fn[f, 0], fn[f, 1], fn[f, 2])
        sa = _cyl_support(ca, ua, hha, ra, nrm)
        sb = _cyl_support(cb, ub, hhb, rb, _neg(nrm))
        w = _sub(sa, sb)
        up = _dot(nrm, w)
        if up < best_up:
            best_up = up
            bi = fi[f, 0]
            bj = fi[f, 1]
            bk = fi[f, 2]
            bn = nrm
            bha = _dot(nrm, sa)
            bhb = _dot(nrm, sb)
        if up - fmin <= tol or nv >= EPA_MAX_VERTS:
            break
        new = nv
        _set3(vw[new], 0, w)
        _set3(va[new], 0, sa)
        nv += 1
        # remove the faces seen from w; their boundary (the horizon) is kept in ed
        ne = 0
        overflow = False
        for q in range(nf):
            if alive[q] == 1:
                p = (vw[fi[q, 0], 0], vw[fi[q, 0], 1], vw[fi[q, 0], 2])
                if (
                    fn[q, 0] * (w[0] - p[0]) + fn[q, 1] * (w[1] - p[1]) + fn[q, 2] * (w[2] - p[2])
                    > eps
                ):
                    alive[q] = 0
                    for m in range(3):
                        ea = fi[q, m]
                        eb = fi[q, (m + 1) % 3]
                        found = -1
                        for x in range(ne):
                            if ed[x, 0] == eb and ed[x, 1] == ea:
                                found = x
                                break
                        if found >= 0:
                            ne -= 1
                            ed[found, 0] = ed[ne, 0]
                            ed[found, 1] = ed[ne, 1]
                        elif ne < _EPA_MAX_EDGES:
                            ed[ne, 0] = ea
                            ed[ne, 1] = eb
                            ne += 1
                        else:
                            overflow = True
        if ne == 0 or overflow:
            break
        slot = 0
        for x in range(ne):
            while slot < nf and alive[slot] == 1:
                slot += 1
            if slot >= _EPA_MAX_FACES:
                overflow = True
                break
            _epa_face(vw, fn, fd, fi, alive, slot, ed[x, 0], ed[x, 1], new)
            if slot == nf:
                nf += 1
        if overflow:
            break

    if best_up == _INF:
        n = _orient(flat_n, dc)
        return 0.0, pa_flat, pa_flat, n, pa_flat, pa_flat
    # witnesses from the origin's projection on the best face
    a = (vw[bi, 0], vw[bi, 1], vw[bi, 2])
    b = (vw[bj, 0], vw[bj, 1], vw[bj, 2])
    c = (vw[bk, 0], vw[bk, 1], vw[bk, 2])
    _, l0, l1, l2 = _closest_triangle(a, b, c)
    pa = _add(
        _add(
            _mul((va[bi, 0], va[bi, 1], va[bi, 2]), l0), _mul((va[bj, 0], va[bj, 1], va[bj, 2]), l1)
        ),
        _mul((va[bk, 0], va[bk, 1], va[bk, 2]), l2),
    )
    z = _add(_add(_mul(a, l0), _mul(b, l1)), _mul(c, l2))
    # both witnesses share the tangential position of the contact (so pb - pa = d n even if
    # the projection fell on the face's edge) and sit on their body's support plane along n
    m = _madd(pa, -0.5, z)
    m = _madd(m, -_dot(bn, m), bn)
    return -best_up, _madd(m, bha, bn), _madd(m, bhb, bn), bn, pa, _sub(pa, z)


# ---------------------------------------------------------------------------------------------
# pair types
# ---------------------------------------------------------------------------------------------


_GOLDEN = 0.6180339887498949


@numba.njit(cache=True)
def _segment_cylinder(s0, s1, c0, u, length, r):
    """Closest approach of segment s0-s1 to the solid cylinder (c0, axis u, length, r).

    The signed distance to a convex solid is convex, so along the segment it is a convex
    function of the parameter: golden-section search (60 steps: 3e-13 of the segment) finds
    its minimum robustly where GJK crawls (a segment nearly touching a rim). Returns
    (s, t, p, n): signed distance (m), parameter, point of the segment, unit normal towards
    the cylinder (exactly normal to the segment when the minimum is inside it).
    """
    e = _sub(s1, s0)
    lo = 0.0
    hi = 1.0
    x1 = hi - _GOLDEN
    x2 = lo + _GOLDEN
    f1 = _point_cylinder(_madd(s0, x1, e), c0, u, length, r)[0]
    f2 = _point_cylinder(_madd(s0, x2, e), c0, u, length, r)[0]
    for _ in range(60):
        if f1 <= f2:
            hi = x2
            x2 = x1
            f2 = f1
            x1 = hi - _GOLDEN * (hi - lo)
            f1 = _point_cylinder(_madd(s0, x1, e), c0, u, length, r)[0]
        else:
            lo = x1
            x1 = x2
            f1 = f2
            x2 = lo + _GOLDEN * (hi - lo)
            f2 = _point_cylinder(_madd(s0, x2, e), c0, u, length, r)[0]
    t = x1 if f1 <= f2 else x2
    for te in (0.0, 1.0):  # a convex minimum may sit at an end
        if _point_cylinder(_madd(s0, te, e), c0, u, length, r)[0] < min(f1, f2):
            t = te
    p = _madd(s0, t, e)
    f, q, nu = _point_cylinder(p, c0, u, length, r)
    n = _neg(nu)
    if 0.0 < t < 1.0:
        n = _madd(n, -_dot(n, e) / _dot(e, e), e)
        n = _div(n, math.sqrt(_dot(n, n)))
    return f, t, p, n


# ---------------------------------------------------------------------------------------------
# certified fast paths (separated pairs): closed forms / Newton, accepted by the GJK criterion
# ---------------------------------------------------------------------------------------------

#: the fast paths only answer distances above FAST_MIN * S (smaller ones go to GJK)
FAST_MIN = 1e-6
_FAST_NEWTON = 12  # Newton iteration cap (quadratic convergence: typically 3-5)
_FAST_STEP = 1e-8  # Newton stops after an update below this (the next would be ~1e-16)


@numba.njit(cache=True)
def _certified(ca, ua, hha, ra, cb, ub, hhb, rb, pa, pb, scale):
    """Is (pa on a, pb on b) a closest pair? (ok, d, n), by GJK's stopping rule.

    ``d = |pb - pa|`` is an upper bound of the distance (two points of the solids) and
    ``n . (h_b(-n) - h_a(n))`` at ``n = (pb - pa) / d`` a lower bound (supports): accepted
    when they agree to ``GJK_TOL * S``, exactly the certificate GJK stops on.
    """
    diff = _sub(pb, pa)
    dd = _dot(diff, diff)
    lim = FAST_MIN * scale
    if not dd > lim * lim:
        return False, 0.0, diff
    d = math.sqrt(dd)
    n = _div(diff, d)
    low = _dot(n, _sub(_cyl_support(cb, ub, hhb, rb, _neg(n)), _cyl_support(ca, ua, hha, ra, n)))
    return d - low <= GJK_TOL * scale, d, n


@numba.njit(cache=True)
def _seg_rim(s0, e, s, cr, u, r):
    """Closest approach of the segment s0 + s e (s in [0, 1]) to the circle (centre cr,
    unit normal u, radius r): Newton on the squared distance from the guess s, clamped to
    [0, 1]. Returns (s, p, q): parameter, point of the segment, nearest point of the circle.
    """
    w0 = _sub(s0, cr)
    z0 = _dot(w0, u)
    ez = _dot(e, u)
    pw = _madd(w0, -z0, u)
    pe = _madd(e, -ez, u)
    aa = _dot(pe, pe)
    for _ in range(_FAST_NEWTON):
        rad = _madd(pw, s, pe)
        rho = math.sqrt(_dot(rad, rad))
        if not rho > 0.0:
            break
        z = z0 + s * ez
        drho = _dot(rad, pe) / rho
        g1 = z * ez + (rho - r) * drho
        g2 = ez * ez + drho * drho + (rho - r) * (aa - drho * drho) / rho
        if not g2 > 0.0:
            break
        s_new = _clamp01(s - g1 / g2)
        step = abs(s_new - s)
        s = s_new
        if step <= _FAST_STEP:
            break
    p = _madd(s0, s, e)
    w = _sub(p, cr)
    rad = _madd(w, -_dot(w, u), u)
    rr = math.sqrt(_dot(rad, rad))
    er = _div(rad, rr) if rr > 0.0 else _perp(u)
    return s, p, _madd(cr, r, er)


@numba.njit(cache=True, inline="always")
def _rim_rim(ca, ua, hha, ra, cb, ub, hhb, rb, n):
    """Rim against rim: Newton on the direction n for w(n) = h'_b(-n) - h'_a(n) parallel to n
    (support points; the maximiser of the concave dual), from the guess n. Returns the last
    support points (xa, xb). Each step solves (d I + sum r/rho t t^T) delta = w - (w.n) n,
    t the rim tangents (the supports' Jacobians), by two Sherman-Morrison updates.
    """
    xa = _cyl_support(ca, ua, hha, ra, n)
    xb = _cyl_support(cb, ub, hhb, rb, _neg(n))
    for _ in range(_FAST_NEWTON):
        w = _sub(xb, xa)
        d = _dot(w, n)
        if not d > 0.0:
            break
        res = _madd(w, -d, n)
        ta = _cross(ua, n)
        tb = _cross(ub, n)
        rha = math.sqrt(_dot(ta, ta))
        rhb = math.sqrt(_dot(tb, tb))
        if not (rha > 1e-9 and rhb > 1e-9):
            break
        ta = _div(ta, rha)
        tb = _div(tb, rhb)
        al = ra / rha
        be = rb / rhb
        # M0 = d I + al ta ta^T:  M0^-1 v = (v - al / (d + al) (ta.v) ta) / d
        k = al / (d + al)
        x = _div(_madd(res, -k * _dot(ta, res), ta), d)
        y = _div(_madd(tb, -k * _dot(ta, tb), ta), d)
        delta = _madd(x, -be * _dot(tb, x) / (1.0 + be * _dot(tb, y)), y)
        # backtracking: the dual (the lower bound d) must not decrease
        for _ in range(4):
            m = _add(n, delta)
            m = _div(m, math.sqrt(_dot(m, m)))
            ya = _cyl_support(ca, ua, hha, ra, m)
            yb = _cyl_support(cb, ub, hhb, rb, _neg(m))
            if _dot(_sub(yb, ya), m) >= d:
                break
            delta = _mul(delta, 0.25)
        else:
            break  # no ascent: a kink (side or face contact), not rim to rim
        n = m
        xa = ya
        xb = yb
        if _dot(delta, delta) <= _FAST_STEP * _FAST_STEP:
            break
    return xa, xb


@numba.njit(cache=True)
def _rim_face(ca, ua, hha, ra, cb, ub, hhb, rb, sb):
    """a's lowest point over b's end face (sb = +1 top, -1 bottom): (ok, xa, q), q its foot on
    the face plane; ok when the foot is inside the face and a is above it."""
    nf = _mul(ub, sb)
    cf = _madd(cb, hhb, nf)
    xa = _cyl_support(ca, ua, hha, ra, _neg(nf))
    h = _dot(nf, _sub(xa, cf))
    q = _madd(xa, -h, nf)
    rq = _sub(q, cf)
    lim = rb * (1.0 - 1e-9)
    return h > 0.0 and _dot(rq, rq) < lim * lim, xa, q


@numba.njit(cache=True, inline="always")
def _end_candidate(pe, sign, e, la, c0, ub, lb, rc):
    """Segment end pe vs the cylinder, closed form: (ok, q). The distance along the segment
    is convex, so the end is the minimum when the segment leaves its closest point q
    (sign = +1 for the s = 0 end, -1 for s = 1; strictly, so flat ties go to GJK)."""
    f, qc, _ = _point_cylinder(pe, c0, ub, lb, rc)
    return sign * _dot(e, _sub(qc, pe)) < -1e-9 * la * f, qc


@numba.njit(cache=True, inline="always")
def _swept_cylinder_fast(s0, s1, s, p, c0, c1, rc):
    """Certified segment (s0, s1) vs cylinder (c0, c1, rc) when not side to side:
    (ok, d, pa, pb, n) for the cores (the caller adds the capsule radius).

    An end of the segment against the cylinder (closed form), else the segment's inside
    against the nearer rim (Newton from the axes' closest parameter s); certified by the
    supports, else not ok.
    """
    ua, la = _axis(s0, s1)
    ub, lb = _axis(c0, c1)
    if not (la > 0.0 and lb > 0.0):
        return False, 0.0, p, p, ua
    ca = _mul(_add(s0, s1), 0.5)
    cb = _mul(_add(c0, c1), 0.5)
    hha = 0.5 * la
    hhb = 0.5 * lb
    scale = _pair_scale(ca, hha, 0.0, cb, hhb, rc)
    e = _sub(s1, s0)
    # the end nearer the axes' closest point first
    first = s1 if s > 0.5 else s0
    second = s0 if s > 0.5 else s1
    for k in range(2):
        pe = first if k == 0 else second
        sign = -1.0 if (s > 0.5) == (k == 0) else 1.0
        hit, qc = _end_candidate(pe, sign, e, la, c0, ub, lb, rc)
        if hit:
            ok, d, n = _certified(ca, ua, hha, 0.0, cb, ub, hhb, rc, pe, qc, scale)
            if ok:
                return True, d, pe, qc, n
            break
    cr = c1 if _dot(_sub(p, cb), ub) >= 0.0 else c0
    ss, ps, qr = _seg_rim(s0, e, s, cr, ub, rc)
    if 0.0 < ss < 1.0:
        ok, d, n = _certified(ca, ua, hha, 0.0, cb, ub, hhb, rc, ps, qr, scale)
        if ok:
            return True, d, ps, qr, n
    return False, 0.0, p, p, ua


@numba.njit(cache=True)
def _side_rim(a0, a1, ra, ua, ca, b0, b1, rb, t, q):
    """b's side against a's rim (the one on q's side of a's centre): b's axis segment vs the
    rim circle by Newton from parameter t (q its point). (ok, pa, pb): ok when the segment's
    closest point is strictly inside it and clear of b's radius."""
    cr = a1 if _dot(_sub(q, ca), ua) >= 0.0 else a0
    tt, pt, qr = _seg_rim(b0, _sub(b1, b0), t, cr, ua, ra)
    m = _sub(pt, qr)
    mm = math.sqrt(_dot(m, m))
    ok = 1e-9 < tt < 1.0 - 1e-9 and mm > rb
    return ok, qr, (_madd(pt, -rb / mm, m) if ok else pt)


@numba.njit(cache=True)
def _cc_candidate(c, a0, a1, ra, b0, b1, rb, s, t, p, q, ua, ub, ca, cb, scale):
    """Candidate c of :func:`_cylinder_cylinder_fast`, certified: (ok, d, pa, pb, n).
    0: b's side vs a's rim, 1: a's side vs b's rim, 2: rim vs rim, 3: a's rim over b's
    nearer end face, 4: b's rim over a's."""
    hha = 0.5 * math.sqrt(_dot(_sub(a1, a0), _sub(a1, a0)))
    hhb = 0.5 * math.sqrt(_dot(_sub(b1, b0), _sub(b1, b0)))
    if c == 0:
        ok, xa, xb = _side_rim(a0, a1, ra, ua, ca, b0, b1, rb, t, q)
    elif c == 1:
        ok, xb, xa = _side_rim(b0, b1, rb, ub, cb, a0, a1, ra, s, p)
    elif c == 2:
        diff = _sub(q, p)
        dd = _dot(diff, diff)
        ok = dd > 0.0
        xa = p
        xb = q
        if ok:
            xa, xb = _rim_rim(ca, ua, hha, ra, cb, ub, hhb, rb, _div(diff, math.sqrt(dd)))
    elif c == 3:
        ok, xa, xb = _rim_face(ca, ua, hha, ra, cb, ub, hhb, rb, 1.0 if t > 0.5 else -1.0)
    else:
        ok, xb, xa = _rim_face(cb, ub, hhb, rb, ca, ua, hha, ra, 1.0 if s > 0.5 else -1.0)
    if ok:
        return _certified5(ca, ua, hha, ra, cb, ub, hhb, rb, xa, xb, scale)
    return False, 0.0, xa, xb, ua


@numba.njit(cache=True, inline="always")
def _certified5(ca, ua, hha, ra, cb, ub, hhb, rb, xa, xb, scale):
    """:func:`_certified` returning the points too: (ok, d, xa, xb, n)."""
    ok, d, n = _certified(ca, ua, hha, ra, cb, ub, hhb, rb, xa, xb, scale)
    return ok, d, xa, xb, n


@numba.njit(cache=True, inline="always")
def _cylinder_cylinder_fast(a0, a1, ra, b0, b1, rb, s, t, p, q):
    """Certified cylinder vs cylinder when the axes' capsules do not touch side to side:
    (ok, d, pa, pb, n). s, t, p, q: the axes' closest parameters and points.

    Candidates, each certified by the supports, the likely ones first: a side against the
    other's rim (axis segment vs rim circle, Newton) or a rim over the other's end face
    (closed form), then rim against rim (Newton on the direction).
    """
    ua, la = _axis(a0, a1)
    ub, lb = _axis(b0, b1)
    if not (la > 0.0 and lb > 0.0):
        return False, 0.0, p, q, ua
    ca = _mul(_add(a0, a1), 0.5)
    cb = _mul(_add(b0, b1), 0.5)
    hha = 0.5 * la
    hhb = 0.5 * lb
    scale = _pair_scale(ca, hha, ra, cb, hhb, rb)
    t_in = 0.0 < t < 1.0
    s_in = 0.0 < s < 1.0
    one_in = t_in or s_in
    # sides first when their axis is inside, else the faces; then rim-rim
    c0 = 0 if t_in else (1 if s_in else 3)
    c1 = 1 if t_in else (0 if s_in else 4)
    c3 = 3 if one_in else 0
    c4 = 4 if one_in else 1
    ok, d, xa, xb, n = _cc_candidate(c0, a0, a1, ra, b0, b1, rb, s, t, p, q, ua, ub, ca, cb, scale)
    if ok:
        return True, d, xa, xb, n
    ok, d, xa, xb, n = _cc_candidate(c1, a0, a1, ra, b0, b1, rb, s, t, p, q, ua, ub, ca, cb, scale)
    if ok:
        return True, d, xa, xb, n
    ok, d, xa, xb, n = _cc_candidate(2, a0, a1, ra, b0, b1, rb, s, t, p, q, ua, ub, ca, cb, scale)
    if ok:
        return True, d, xa, xb, n
    ok, d, xa, xb, n = _cc_candidate(c3, a0, a1, ra, b0, b1, rb, s, t, p, q, ua, ub, ca, cb, scale)
    if ok:
        return True, d, xa, xb, n
    ok, d, xa, xb, n = _cc_candidate(c4, a0, a1, ra, b0, b1, rb, s, t, p, q, ua, ub, ca, cb, scale)
    if ok:
        return True, d, xa, xb, n
    return False, 0.0, p, q, ua


@numba.njit(cache=True)
def _swept_cylinder(s0, s1, rs, c0, c1, rc):
    """Swept segment (s0, s1, rs) vs cylinder (c0, c1, rc > 0): (d, pa, pb, n)."""
    if s0[0] == s1[0] and s0[1] == s1[1] and s0[2] == s1[2]:
        return _sphere_cylinder(s0, rs, c0, c1, rc)
    s, t = _seg_seg(s0, s1, c0, c1)
    p = _madd(s0, s, _sub(s1, s0))
    q = _madd(c0, t, _sub(c1, c0))
    if 0.0 < t < 1.0:
        # the capsule around the cylinder's axis touches first on the cylinder's side: exact
        diff = _sub(q, p)
        dist = math.sqrt(_dot(diff, diff))
        if dist > rs + rc:
            n = _div(diff, dist)
            return dist - rs - rc, _madd(p, rs, n), _madd(q, -rc, n), n
    else:
        ok, d, pa, pb, n = _swept_cylinder_fast(s0, s1, s, p, c0, c1, rc)
        if ok:
            return d - rs, _madd(pa, rs, n), pb, n
    ua, la = _axis(s0, s1)
    ub, lb = _axis(c0, c1)
    ca = _mul(_add(s0, s1), 0.5)
    cb = _mul(_add(c0, c1), 0.5)
    d, pa, pb, n, gap = _gjk_epa(ca, ua, 0.5 * la, 0.0, cb, ub, 0.5 * lb, rc, p, q)
    tol = GJK_TOL * _pair_scale(ca, 0.5 * la, 0.0, cb, 0.5 * lb, rc)
    if d > 0.0 and gap > tol:
        # GJK stalled near a segment-to-rim contact: the 1-D convex search is exact there
        f, _, p, m = _segment_cylinder(s0, s1, c0, ub, lb, rc)
        if f > 0.0 and f <= d + tol:
            d = f
            pa = p
            pb = _madd(p, f, m)
            n = m
    return d - rs, _madd(pa, rs, n), pb, n


@numba.njit(cache=True)
def _side_as_capsule(p0, p1, r, c0, c1, rc):
    """Cylinder (p0, p1, r) nearly touching cylinder (c0, c1, rc) with its side.

    The capsule of its axis contains it and shares its side, so when the capsule's closest
    point is inside the axis range both distances are equal; that one is exact by the 1-D
    search of :func:`_segment_cylinder`, where side-to-rim GJK crawls.
    Returns (ok, d, p_here, p_there, n).
    """
    uc, lc = _axis(c0, c1)
    f, t, p, m = _segment_cylinder(p0, p1, c0, uc, lc, rc)
    ok = f > r and 1e-9 < t < 1.0 - 1e-9
    here = _madd(p, r, m)
    return ok, f - r, here, _madd(here, f - r, m), m


@numba.njit(cache=True)
def _axis_capsule(p0, p1, r, c0, c1, rc):
    """Cylinder (p0, p1, r) vs cylinder (c0, c1, rc) through the capsule of the first's axis.

    Exact when the capsule's closest point is inside the axis range (then it is on the
    cylinder's side); GJK on segment vs cylinder is ~4x cheaper than cylinder vs cylinder.
    Returns (ok, d, p_here, p_there, n); ok: separated, certified and inside.
    """
    u, length = _axis(p0, p1)
    uc, lc = _axis(c0, c1)
    s, t = _seg_seg(p0, p1, c0, c1)
    cc = _mul(_add(c0, c1), 0.5)
    d, ps, pc, m, gap = _gjk_epa(
        _mul(_add(p0, p1), 0.5), u, 0.5 * length, 0.0, cc, uc, 0.5 * lc, rc,
        _madd(p0, s, _sub(p1, p0)), _madd(c0, t, _sub(c1, c0)),
    )  # fmt: skip
    along = _dot(_sub(ps, p0), u)
    scale = _pair_scale(_mul(_add(p0, p1), 0.5), 0.5 * length, 0.0, cc, 0.5 * lc, rc)
    ok = d > r and gap <= GJK_TOL * scale and 1e-9 * length < along < (1.0 - 1e-9) * length
    return ok, d - r, _madd(ps, r, m), pc, m


@numba.njit(cache=True, inline="always")
def _cylinder_cylinder(a0, a1, ra, b0, b1, rb):
    """Cylinder (a0, a1, ra > 0) vs cylinder (b0, b1, rb > 0): (d, pa, pb, n)."""
    s, t = _seg_seg(a0, a1, b0, b1)
    p = _madd(a0, s, _sub(a1, a0))
    q = _madd(b0, t, _sub(b1, b0))
    if 0.0 < s < 1.0 and 0.0 < t < 1.0:
        # the capsules around the axes (which contain the cylinders) touch side to side, at
        # points of both cylinders: their distance is the cylinders' (separated pairs only)
        diff = _sub(q, p)
        dist = math.sqrt(_dot(diff, diff))
        if dist > ra + rb:
            n = _div(diff, dist)
            return dist - ra - rb, _madd(p, ra, n), _madd(q, -rb, n), n
    else:
        ok, d2, p2, q2, m2 = _cylinder_cylinder_fast(a0, a1, ra, b0, b1, rb, s, t, p, q)
        if ok:
            return d2, p2, q2, m2
        if 0.0 < t < 1.0:  # b likely touches by its side: try a vs the capsule of b's axis
            ok, d2, p2, q2, m2 = _axis_capsule(b0, b1, rb, a0, a1, ra)
            if ok:
                return d2, q2, p2, _neg(m2)
        elif 0.0 < s < 1.0:
            ok, d2, p2, q2, m2 = _axis_capsule(a0, a1, ra, b0, b1, rb)
            if ok:
                return d2, p2, q2, m2
    ua, la = _axis(a0, a1)
    ub, lb = _axis(b0, b1)
    ca = _mul(_add(a0, a1), 0.5)
    cb = _mul(_add(b0, b1), 0.5)
    d, pa, pb, n, gap = _gjk_epa(ca, ua, 0.5 * la, ra, cb, ub, 0.5 * lb, rb, p, q)
    scale = _pair_scale(ca, 0.5 * la, ra, cb, 0.5 * lb, rb)
    if d > 0.0 and gap > GJK_TOL * scale:
        # GJK stalled near a side-to-rim contact: redo it as the side's capsule vs cylinder
        if abs(_dot(n, ua)) < 0.05:
            ok, d2, p2, q2, m2 = _side_as_capsule(a0, a1, ra, b0, b1, rb)
            if ok and d2 <= d + GJK_TOL * scale:  # certified, and as close
                return d2, p2, q2, m2
        if abs(_dot(n, ub)) < 0.05:
            ok, d2, p2, q2, m2 = _side_as_capsule(b0, b1, rb, a0, a1, ra)
            if ok and d2 <= d + GJK_TOL * scale:  # certified, and as close
                return d2, q2, p2, _neg(m2)
    return d, pa, pb, n


# ---------------------------------------------------------------------------------------------
# public kernels
# ---------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def _pair_distance(ka, a0, a1, ra, kb, b0, b1, rb):
    """Dispatch on the kinds of two unpacked primitives: (d, pa, pb, n)."""
    if ka == SPHERE:
        a1 = a0
    elif ka != CAPSULE and ka != CYLINDER:
        raise ValueError("unknown primitive kind (expected 0 sphere, 1 capsule, 2 cylinder)")
    if kb == SPHERE:
        b1 = b0
    elif kb != CAPSULE and kb != CYLINDER:
        raise ValueError("unknown primitive kind (expected 0 sphere, 1 capsule, 2 cylinder)")
    # a cylinder of radius 0 is its axis segment: a swept segment of radius 0
    cyl_a = ka == CYLINDER and ra > 0.0
    cyl_b = kb == CYLINDER and rb > 0.0
    if cyl_a and cyl_b:
        return _cylinder_cylinder(a0, a1, ra, b0, b1, rb)
    if cyl_b:
        return _swept_cylinder(a0, a1, ra, b0, b1, rb)
    if cyl_a:
        d, pb, pa, n = _swept_cylinder(b0, b1, rb, a0, a1, ra)
        return d, pa, pb, _neg(n)
    return _swept_pair(a0, a1, ra, b0, b1, rb)


# The array-facing kernels are inlined into their njit callers: passing array views across a
# call boundary costs more (reference counting) than a sphere-sphere distance itself.
@numba.njit(cache=True, inline="always")
def prim_distance(a, b, out):
    """Signed distance (m) between packed primitives ``a`` and ``b``; fills ``out[:10]``.

    ``a``, ``b``: float64 rows ``[kind, x0, y0, z0, x1, y1, z1, radius]`` (metres).
    ``out`` receives ``[d, pa(3), pb(3), n(3)]``: the signed distance, the critical points on
    ``a`` and ``b`` and the unit normal from ``a`` to ``b``, with ``pb - pa = d n``. Returns d.
    Allocation-free; callable from other njit code with row views (``prims[i]``, ``out[k]``).
    """
    d, pa, pb, n = _pair_distance(
        a[0], (a[1], a[2], a[3]), (a[4], a[5], a[6]), a[7],
        b[0], (b[1], b[2], b[3]), (b[4], b[5], b[6]), b[7],
    )  # fmt: skip
    out[0] = d
    out[1] = pa[0]
    out[2] = pa[1]
    out[3] = pa[2]
    out[4] = pb[0]
    out[5] = pb[1]
    out[6] = pb[2]
    out[7] = n[0]
    out[8] = n[1]
    out[9] = n[2]
    return d


@numba.njit(cache=True)
def _bound(ka, a0, a1, ra, kb, b0, b1, rb):
    if ka == SPHERE:
        a1 = a0
    if kb == SPHERE:
        b1 = b0
    ha = _sub(a1, a0)
    hb = _sub(b1, b0)
    half_a = 0.5 * math.sqrt(_dot(ha, ha))
    half_b = 0.5 * math.sqrt(_dot(hb, hb))
    # bounding-sphere radii: a cylinder's corner is sqrt(half^2 + r^2) from its centre
    rra = math.sqrt(half_a * half_a + ra * ra) if ka == CYLINDER else half_a + ra
    rrb = math.sqrt(half_b * half_b + rb * rb) if kb == CYLINDER else half_b + rb
    dc = _sub(_madd(b0, 0.5, hb), _madd(a0, 0.5, ha))
    return math.sqrt(_dot(dc, dc)) - rra - rrb


@numba.njit(cache=True, inline="always")
def bound_distance(a, b):
    """Cheap lower bound (m) of the signed distance of packed rows a, b (bounding spheres).

    ``prim_distance(a, b) >= bound_distance(a, b)`` whenever the bound is >= 0, so a pair
    whose bound exceeds a threshold can be skipped.
    """
    return _bound(
        a[0], (a[1], a[2], a[3]), (a[4], a[5], a[6]), a[7],
        b[0], (b[1], b[2], b[3]), (b[4], b[5], b[6]), b[7],
    )  # fmt: skip


@numba.njit(cache=True)
def batch_distance(prims_a, prims_b, pairs, out):
    """All pairs of one configuration: ``out[k] = prim_distance(prims_a[i], prims_b[j])``.

    ``prims_a`` (m, 8), ``prims_b`` (k, 8) packed rows (m); ``pairs`` int64 (p, 2) with
    ``(i, j)`` per row; ``out`` float64 (p, 10) receives the result rows.
    """
    for k in range(pairs.shape[0]):
        i = pairs[k, 0]
        j = pairs[k, 1]
        # element reads, not row views: views cost reference counting in a hot loop
        d, pa, pb, n = _pair_distance(
            prims_a[i, 0], (prims_a[i, 1], prims_a[i, 2], prims_a[i, 3]),
            (prims_a[i, 4], prims_a[i, 5], prims_a[i, 6]), prims_a[i, 7],
            prims_b[j, 0], (prims_b[j, 1], prims_b[j, 2], prims_b[j, 3]),
            (prims_b[j, 4], prims_b[j, 5], prims_b[j, 6]), prims_b[j, 7],
        )  # fmt: skip
        out[k, 0] = d
        for c in range(3):
            out[k, 1 + c] = pa[c]
            out[k, 4 + c] = pb[c]
            out[k, 7 + c] = n[c]
