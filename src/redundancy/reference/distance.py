"""Plain-numpy reference of :mod:`redundancy.compiled.distance` (same algorithms, same math).

Signed distances and critical points between spheres, capsules and flat-ended cylinders, in
metres and world coordinates. Every function here mirrors its compiled twin operation for
operation (same branches, same order of floating-point operations), so the two agree to
rounding; it is slow (pure Python loops) and meant as the readable definition of the math.

Rows are the packed format ``[kind, x0, y0, z0, x1, y1, z1, radius]`` (kind 0 sphere,
1 capsule, 2 cylinder); results are ``(d, pa, pb, n)``: signed distance (m, negative when
overlapping), critical points on a and b (m), unit normal from a to b, with ``pb - pa = d n``.
See the compiled module and ``docs/geometry.md`` for the algorithms and tolerances.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled.distance import (
    CAPSULE,
    CYLINDER,
    EPA_MAX_VERTS,
    EPA_TOL,
    GJK_MAX_ITER,
    GJK_TOL,
    SPHERE,
)

_SUPPORT_EPS2 = 1e-24
_PARALLEL_EPS = 1e-12
_ZERO_EPS2 = 1e-28
_EPA_MAX_FACES = 2 * EPA_MAX_VERTS
_EPA_MAX_EDGES = 3 * EPA_MAX_VERTS

Result = tuple[float, np.ndarray, np.ndarray, np.ndarray]


# -- 3-vectors (numpy arrays); dot and cross spelled out to keep the compiled rounding


def _vec(x, y, z) -> np.ndarray:
    return np.array([x, y, z], dtype=np.float64)


def _dot(a, b) -> float:
    return float(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])


def _cross(a, b) -> np.ndarray:
    return _vec(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _clamp01(x: float) -> float:
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


def _perp(u: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to unit ``u``: cross with the least aligned world axis."""
    ax, ay, az = abs(u[0]), abs(u[1]), abs(u[2])
    if ax <= ay and ax <= az:
        p = _vec(0.0, u[2], -u[1])
    elif ay <= az:
        p = _vec(-u[2], 0.0, u[0])
    else:
        p = _vec(u[1], -u[0], 0.0)
    return p / math.sqrt(_dot(p, p))


def _axis(p0: np.ndarray, p1: np.ndarray) -> tuple[np.ndarray, float]:
    """Unit axis and length (m); a zero-length segment gets world +z."""
    e = p1 - p0
    ll = _dot(e, e)
    if ll > 0.0:
        length = math.sqrt(ll)
        return e / length, length
    return _vec(0.0, 0.0, 1.0), 0.0


def _row_parts(row) -> tuple[int, np.ndarray, np.ndarray, float]:
    kind = row[0]
    p0 = _vec(row[1], row[2], row[3])
    if kind == SPHERE:
        return SPHERE, p0, p0, float(row[7])
    if kind in (CAPSULE, CYLINDER):
        return int(kind), p0, _vec(row[4], row[5], row[6]), float(row[7])
    raise ValueError("unknown primitive kind (expected 0 sphere, 1 capsule, 2 cylinder)")


# -- closed forms


def _seg_seg(p0, p1, q0, q1) -> tuple[float, float]:
    """Clamped parameters of the closest points of two segments (parallel: mid-overlap)."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, e, f = _dot(d1, d1), _dot(d2, d2), _dot(d2, r)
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
        s0, s1 = -c / a, (b - c) / a
        lo, hi = min(s0, s1), max(s0, s1)
        if hi < 0.0:
            s = 0.0
        elif lo > 1.0:
            s = 1.0
        else:
            s = 0.5 * (max(lo, 0.0) + min(hi, 1.0))
    t = (b * s + f) / e
    if t < 0.0:
        t, s = 0.0, _clamp01(-c / a)
    elif t > 1.0:
        t, s = 1.0, _clamp01((b - c) / a)
    return s, t


def _fallback_normal(d1, d2, dc) -> np.ndarray:
    """Normal for touching cores: across both segments, else across the longer one."""
    c = _cross(d1, d2)
    cc = _dot(c, c)
    if cc > 0.0 and cc > _ZERO_EPS2 * _dot(d1, d1) * _dot(d2, d2) * 1e4:
        n = c / math.sqrt(cc)
    else:
        e = d1 if _dot(d1, d1) >= _dot(d2, d2) else d2
        ee, dd = _dot(e, e), _dot(dc, dc)
        if ee > 0.0:
            pr = dc + (-_dot(dc, e) / ee) * e
            pp = _dot(pr, pr)
            if pp > 0.0 and pp > _ZERO_EPS2 * (dd + ee):
                n = pr / math.sqrt(pp)
            else:
                n = _perp(e / math.sqrt(ee))
        elif dd > 0.0:
            n = dc / math.sqrt(dd)
        else:
            n = _vec(1.0, 0.0, 0.0)
    return -n if _dot(n, dc) < 0.0 else n


def _swept_pair(p0, p1, ra, q0, q1, rb) -> Result:
    """Two sphere-swept segments: exact distance / depth |q - p| - ra - rb."""
    s, t = _seg_seg(p0, p1, q0, q1)
    d1, d2 = p1 - p0, q1 - q0
    p, q = p0 + s * d1, q0 + t * d2
    diff = q - p
    dd = _dot(diff, diff)
    r = p0 - q0
    scale2 = _dot(d1, d1) + _dot(d2, d2) + _dot(r, r)
    if dd > 0.0 and dd > _ZERO_EPS2 * scale2:
        dist = math.sqrt(dd)
        n = diff / dist
    else:
        dist = 0.0
        n = _fallback_normal(d1, d2, (q0 + 0.5 * d2) - (p0 + 0.5 * d1))
        p = (p + q) * 0.5
        q = p
    return dist - ra - rb, p + ra * n, q + (-rb) * n, n


def _point_cylinder(c, p0, u, length, r) -> tuple[float, np.ndarray, np.ndarray]:
    """(s, q, nu): closest surface point q, outward normal nu there, c = q + s nu (m)."""
    w = c - p0
    t = _dot(w, u)
    rad = w + (-t) * u
    rad = rad + (-_dot(rad, u)) * u
    rr = math.sqrt(_dot(rad, rad))
    er = rad / rr if rr > 0.0 else _perp(u)
    if t < 0.0 or t > length or rr > r:
        tc = min(max(t, 0.0), length)
        rc = min(rr, r)
        q = (p0 + tc * u) + rc * er
        diff = c - q
        dd = _dot(diff, diff)
        if dd > 0.0 and dd > _ZERO_EPS2 * (_dot(w, w) + length * length + r * r):
            dist = math.sqrt(dd)
            return dist, q, diff / dist
    d_side, d_bot, d_top = r - rr, t, length - t
    if d_side <= d_bot and d_side <= d_top:
        return -d_side, (p0 + t * u) + r * er, er
    if d_bot <= d_top:
        return -d_bot, c + (-t) * u, -u
    return -d_top, c + d_top * u, u


def _sphere_cylinder(c, rs, c0, c1, rc) -> Result:
    u, length = _axis(c0, c1)
    s, q, nu = _point_cylinder(c, c0, u, length, rc)
    n = -nu
    return s - rs, c + rs * n, q, n


# -- GJK / EPA on core cylinders (c, unit axis u, half-length hh, radius r >= 0)


def _cyl_support(c, u, hh, r, d) -> np.ndarray:
    du = _dot(d, u)
    dd = _dot(d, d)
    s = c
    if du * du > _SUPPORT_EPS2 * dd:
        s = s + (hh if du > 0.0 else -hh) * u
    if r > 0.0:
        rad = d + (-du) * u
        rad = rad + (-_dot(rad, u)) * u
        rr = _dot(rad, rad)
        if rr > _SUPPORT_EPS2 * dd:
            s = s + (r / math.sqrt(rr)) * rad
    return s


def _closest_segment(a, b) -> tuple[int, float, float]:
    ab = b - a
    den = _dot(ab, ab)
    t = -_dot(a, ab)
    if t <= 0.0 or den <= 0.0:
        return 1, 1.0, 0.0
    if t >= den:
        return 2, 0.0, 1.0
    t = t / den
    return 3, 1.0 - t, t


def _remap(m: int, i0: int, i1: int, i2: int) -> int:
    return ((1 << i0) if m & 1 else 0) | ((1 << i1) if m & 2 else 0) | ((1 << i2) if m & 4 else 0)


def _closest_triangle(a, b, c) -> tuple[int, float, float, float]:
    """Closest point of triangle abc to the origin: (mask, la, lb, lc).

    Origin projected on the plane; barycentric coordinates as signed areas in the coordinate
    plane of largest projection (well conditioned for slivers); outside: the best edge among
    those the projection lies beyond. Flat triangles use their three edges.
    """
    ab, ac = b - a, c - a
    n = _cross(ab, ac)
    nn = _dot(n, n)
    outside = [True, True, True]  # beyond the edge opposite a, b, c
    if nn > 0.0 and nn > 1e-20 * _dot(ab, ab) * _dot(ac, ac):
        p = n * (_dot(a, n) / nn)
        ax, ay, az = abs(n[0]), abs(n[1]), abs(n[2])
        if ax >= ay and ax >= az:
            i, j, k = 1, 2, 0
        elif ay >= az:
            i, j, k = 2, 0, 1
        else:
            i, j, k = 0, 1, 2

        def area(u, v):  # twice the signed area of (p, u, v) in the (i, j) plane
            return (u[i] - p[i]) * (v[j] - p[j]) - (u[j] - p[j]) * (v[i] - p[i])

        cabc = (area(b, c), area(c, a), area(a, b))
        outside = [not (x * n[k] >= 0.0) for x in cabc]
        if not any(outside):
            tot = (cabc[0] + cabc[1]) + cabc[2]
            return 7, cabc[0] / tot, cabc[1] / tot, cabc[2] / tot
    best, mask, lam = math.inf, 1, [1.0, 0.0, 0.0]
    verts = (a, b, c)
    for (ip, iq), beyond in (((0, 1), outside[2]), ((0, 2), outside[1]), ((1, 2), outside[0])):
        if not beyond:
            continue
        m, lp, lq = _closest_segment(verts[ip], verts[iq])
        x = verts[ip] * lp + verts[iq] * lq
        e = _dot(x, x)
        if e < best:
            best, mask = e, ((1 << ip) if m & 1 else 0) | ((1 << iq) if m & 2 else 0)
            lam = [0.0, 0.0, 0.0]
            lam[ip], lam[iq] = lp, lq
    return mask, lam[0], lam[1], lam[2]


def _closest_tetra(a, b, c, d, lam_abc, e_abc) -> tuple[int, float, float, float, float]:
    """Closest point of tetrahedron abcd to the origin; mask 15 = origin inside.

    abc is GJK's previous simplex (closest point weights lam_abc, squared distance e_abc).
    Outside (or flat): the best of the four faces, robust for slivers.
    """
    ab, ac, ad = b - a, c - a, d - a
    vol = _dot(ab, _cross(ac, ad))
    lens = math.sqrt(_dot(ab, ab) * _dot(ac, ac) * _dot(ad, ad))
    verts = (a, b, c, d)
    faces = (((0, 1, 2), 3), ((0, 2, 3), 1), ((0, 3, 1), 2), ((1, 3, 2), 0))

    def beyond(ip, iq, ir, io):  # origin strictly across the face plane from vertex io
        p, q, r, o = verts[ip], verts[iq], verts[ir], verts[io]
        nrm = _cross(q - p, r - p)
        return (-_dot(p, nrm)) * _dot(o - p, nrm) < 0.0

    if abs(vol) > 1e-12 * lens and not any(beyond(*f, o) for f, o in faces):
        return 15, 0.25, 0.25, 0.25, 0.25
    best, mask, w = e_abc, 7, [*lam_abc, 0.0]
    for (ip, iq, ir), _ in faces[1:]:  # the faces through the new point d
        p, q, r = verts[ip], verts[iq], verts[ir]
        m, lp, lq, lr = _closest_triangle(p, q, r)
        x = (p * lp + q * lq) + r * lr
        e = _dot(x, x)
        if e < best:
            best, mask = e, _remap(m, ip, iq, ir)
            w = [0.0, 0.0, 0.0, 0.0]
            w[ip], w[iq], w[ir] = lp, lq, lr
    return mask, w[0], w[1], w[2], w[3]


def _pair_scale(ca, hha, ra, cb, hhb, rb) -> float:
    """Size S (m) of the pair: a bound on |x| over the Minkowski difference a - b."""
    dc = ca - cb
    return math.sqrt(_dot(dc, dc)) + math.sqrt(hha * hha + ra * ra) + math.sqrt(hhb * hhb + rb * rb)


def _combo(lam, pts) -> np.ndarray:
    x = y = z = 0.0
    for lk, p in zip(lam, pts, strict=True):
        x += lk * p[0]
        y += lk * p[1]
        z += lk * p[2]
    return _vec(x, y, z)


def _gjk_reduce(W: list, A: list, lam: list, vv: float) -> tuple[list, list, list, bool]:
    """Smallest sub-simplex holding the point closest to the origin: (W, A, weights, inside).

    lam, vv: weights and squared distance of the previous simplex (all but the last point).
    """
    n = len(W)
    if n == 1:
        return W, A, [1.0], False
    if n == 2:
        mask, *lam = _closest_segment(W[0], W[1])
    elif n == 3:
        mask, *lam = _closest_triangle(W[0], W[1], W[2])
    else:
        mask, *lam = _closest_tetra(W[0], W[1], W[2], W[3], lam, vv)
        if mask == 15:
            return W, A, [], True
    keep = [i for i in range(n) if mask & (1 << i)]
    return [W[i] for i in keep], [A[i] for i in keep], [lam[i] for i in keep], False


def _gjk(ca, ua, hha, ra, cb, ub, hhb, rb, seed_a, seed_b, scale):
    """GJK: (overlap, W, A, lam, v, pa); separated: closest point v of a - b, witness pa."""
    tol = GJK_TOL * scale
    touch = 1e-13 * scale
    w = seed_a - seed_b
    sa = seed_a
    if _dot(w, w) <= touch * touch:  # the seed is the origin: start from a support point
        dc = cb - ca
        d0 = dc if _dot(dc, dc) > 0.0 else _vec(1.0, 0.0, 0.0)
        sa = _cyl_support(ca, ua, hha, ra, d0)
        w = sa - _cyl_support(cb, ub, hhb, rb, -d0)
    W, A, lam = [w], [sa], [1.0]
    v = w
    for _ in range(GJK_MAX_ITER):
        vv = _dot(v, v)
        if vv <= touch * touch:
            return True, W, A, lam, v, sa
        sa = _cyl_support(ca, ua, hha, ra, -v)
        w = sa - _cyl_support(cb, ub, hhb, rb, v)
        if vv - _dot(v, w) <= tol * math.sqrt(vv):  # duality gap: |v| (upper - lower)
            break
        W, A, lam, inside = _gjk_reduce(W + [w], A + [sa], lam, vv)
        if inside:
            return True, W, A, lam, v, sa
        v_new = _combo(lam, W)
        if not _dot(v_new, v_new) < vv:  # rounding floor (the new simplex is no worse)
            return False, W, A, lam, v_new, _combo(lam, A)
        v = v_new
    return False, W, A, lam, v, _combo(lam, A)


def _gjk_epa(ca, ua, hha, ra, cb, ub, hhb, rb, seed_a, seed_b) -> tuple:
    """GJK distance between core cylinders; EPA depth when they overlap: (d, pa, pb, n, gap).

    gap: certified bound on the error of a separated d (m).

    Overlap: b moved out along n by the depth + a small gap, GJK again; the translation tau that
    brings it exactly into contact gives d = -|tau|, n = tau / |tau| and the contact points.
    """
    scale = _pair_scale(ca, hha, ra, cb, hhb, rb)
    overlap, W, A, lam, v, pa = _gjk(ca, ua, hha, ra, cb, ub, hhb, rb, seed_a, seed_b, scale)
    if not overlap:
        dist = math.sqrt(_dot(v, v))
        n = (-v) / dist
        low = _dot(n, _cyl_support(cb, ub, hhb, rb, -n) - _cyl_support(ca, ua, hha, ra, n))
        return dist, pa, pa - v, n, dist - low
    d, pa, pb, n, in_a, in_b = _epa(ca, ua, hha, ra, cb, ub, hhb, rb, W, A, lam, scale, cb - ca)
    if d < 0.0:  # second GJK, seeded with EPA's contact (points inside a and b)
        clear = min(1e-5 * scale, max(1e-9 * scale, -0.01 * d))  # small next to the depth
        t = n * (clear - d)
        apart, *_, v2, pa2 = _gjk(ca, ua, hha, ra, cb + t, ub, hhb, rb, in_a, in_b + t, scale)
        tau = t + v2  # b moved by tau exactly touches a at pa2
        ln = math.sqrt(_dot(tau, tau))
        if not apart:
            if ln > 1e-8 * scale:
                return -ln, pa2, pa2 - tau, tau / ln, 0.0
            m = (-v2) / math.sqrt(_dot(v2, v2))  # touching: tau is noise, use the contact normal
            return -ln, pa2, pa2 + (-ln) * m, m, 0.0
    return d, pa, pb, n, 0.0


def _face(vw: np.ndarray, i: int, j: int, k: int) -> tuple[np.ndarray, float]:
    """Unit normal and offset of face ijk (offset inf for a zero-area face)."""
    a = vw[i]
    nrm = _cross(vw[j] - a, vw[k] - a)
    ln = math.sqrt(_dot(nrm, nrm))
    if ln > 0.0:
        nrm = nrm / ln
        return nrm, _dot(nrm, a)
    return nrm, math.inf


def _orient(n, dc) -> np.ndarray:
    return -n if _dot(n, dc) < 0.0 else n


def _epa(ca, ua, hha, ra, cb, ub, hhb, rb, W, A, lam, scale, dc):
    """Expanding polytope: depth of overlapping cores (upper bound, EPA_TOL * S when converged).

    Returns (d, pa, pb, n, in_a, in_b): witnesses on the support planes and the contact as
    points inside a and b.
    """
    eps = 1e-12 * scale

    def support(d):
        s = _cyl_support(ca, ua, hha, ra, d)
        return s, s - _cyl_support(cb, ub, hhb, rb, -d)

    vw = np.zeros((EPA_MAX_VERTS, 3))
    va = np.zeros((EPA_MAX_VERTS, 3))
    ns = len(W)
    for i in range(ns):
        vw[i], va[i] = W[i], A[i]
    nv = ns
    pa_flat = _combo(lam, A) if ns < 4 else ca
    flat_n = _vec(1.0, 0.0, 0.0)

    # blow the simplex up to a tetrahedron holding the origin
    if nv == 1:
        for k in range(6):
            d = np.zeros(3)
            d[k // 2] = 1.0 if k % 2 == 0 else -1.0
            sa, w = support(d)
            e = w - vw[0]
            if _dot(e, e) > eps * eps:
                vw[1], va[1], nv = w, sa, 2
                break
    if nv == 2:
        e = vw[1] - vw[0]
        e = e / math.sqrt(_dot(e, e))
        p1 = _perp(e)
        p2 = _cross(e, p1)
        flat_n = p1
        for d in (p1, -p1, p2, -p2):
            sa, w = support(d)
            x = w - vw[0]
            x = x + (-_dot(x, e)) * e
            if _dot(x, x) > eps * eps:
                vw[2], va[2], nv = w, sa, 3
                break
    if nv == 3:
        nrm = _cross(vw[1] - vw[0], vw[2] - vw[0])
        ln = math.sqrt(_dot(nrm, nrm))
        if ln > 0.0:
            nrm = nrm / ln
            flat_n = nrm
            sp, wp = support(nrm)
            sm, wm = support(-nrm)
            hp = _dot(nrm, wp - vw[0])
            hm = -_dot(nrm, wm - vw[0])
            if hp > eps or hm > eps:
                if hp >= hm:
                    vw[3], va[3] = wp, sp
                else:
                    vw[3], va[3] = wm, sm
                nv = 4
    if nv < 4:  # a - b is flat: the origin lies on it, touching with zero depth
        return 0.0, pa_flat, pa_flat, _orient(flat_n, dc), pa_flat, pa_flat

    # faces: vertex indices (outward order), unit normal, offset, alive flag
    fi = np.zeros((_EPA_MAX_FACES, 3), dtype=np.int64)
    fn = np.zeros((_EPA_MAX_FACES, 3))
    fd = np.full(_EPA_MAX_FACES, math.inf)
    alive = np.zeros(_EPA_MAX_FACES, dtype=bool)

    def make_face(slot, i, j, k):
        fi[slot] = (i, j, k)
        fn[slot], fd[slot] = _face(vw, i, j, k)
        alive[slot] = True

    for f, (i, j, k, o) in enumerate(((0, 1, 2, 3), (0, 3, 1, 2), (0, 2, 3, 1), (1, 3, 2, 0))):
        nrm = _cross(vw[j] - vw[i], vw[k] - vw[i])
        if _dot(nrm, vw[o] - vw[i]) > 0.0:
            j, k = k, j
        make_face(f, i, j, k)
    nf = 4

    tol = EPA_TOL * scale
    best_up = math.inf
    best = (0, 0, 0)
    bn, bha, bhb = _vec(1.0, 0.0, 0.0), 0.0, 0.0
    for _ in range(EPA_MAX_VERTS):
        cand = np.where(alive[:nf], fd[:nf], math.inf)
        f = int(np.argmin(cand))
        if not cand[f] < math.inf:
            break
        fmin = float(cand[f])
        nrm = fn[f].copy()
        sa = _cyl_support(ca, ua, hha, ra, nrm)
        sb = _cyl_support(cb, ub, hhb, rb, -nrm)
        w = sa - sb
        up = _dot(nrm, w)
        if up < best_up:
            best_up, best, bn = up, tuple(int(x) for x in fi[f]), nrm
            bha, bhb = _dot(nrm, sa), _dot(nrm, sb)
        if up - fmin <= tol or nv >= EPA_MAX_VERTS:
            break
        new = nv
        vw[new], va[new] = w, sa
        nv += 1
        # faces seen from w go; the boundary of their union (the horizon) stays in `edges`
        p = vw[fi[:nf, 0]]
        seen = alive[:nf] & (
            fn[:nf, 0] * (w[0] - p[:, 0])
            + fn[:nf, 1] * (w[1] - p[:, 1])
            + fn[:nf, 2] * (w[2] - p[:, 2])
            > eps
        )
        edges: list[tuple[int, int]] = []
        overflow = False
        for q in np.flatnonzero(seen):
            alive[q] = False
            for m in range(3):
                ea, eb = int(fi[q, m]), int(fi[q, (m + 1) % 3])
                if (eb, ea) in edges:
                    x = edges.index((eb, ea))
                    edges[x] = edges[-1]
                    edges.pop()
                elif len(edges) < _EPA_MAX_EDGES:
                    edges.append((ea, eb))
                else:
                    overflow = True
        if not edges or overflow:
            break
        slot = 0
        for ea, eb in edges:
            while slot < nf and alive[slot]:
                slot += 1
            if slot >= _EPA_MAX_FACES:
                overflow = True
                break
            make_face(slot, ea, eb, new)
            if slot == nf:
                nf += 1
        if overflow:
            break

    if best_up == math.inf:
        return 0.0, pa_flat, pa_flat, _orient(flat_n, dc), pa_flat, pa_flat
    # witnesses from the origin's projection on the best face
    i, j, k = best
    _, l0, l1, l2 = _closest_triangle(vw[i], vw[j], vw[k])
    pa = (va[i] * l0 + va[j] * l1) + va[k] * l2
    z = (vw[i] * l0 + vw[j] * l1) + vw[k] * l2
    # shared tangential position (the middle of pa and pb = pa - z), each on its support plane
    m = pa + (-0.5) * z
    m = m + (-_dot(bn, m)) * bn
    return -best_up, m + bha * bn, m + bhb * bn, bn, pa, pa - z


# -- pair types and public functions


_GOLDEN = 0.6180339887498949


def _segment_cylinder(s0, s1, c0, u, length, r):
    """Golden-section minimum of the (convex) signed distance along segment s0-s1 to the
    solid cylinder: (s, t, p, n), n exactly normal to the segment for an inside minimum."""
    e = s1 - s0

    def f(t):
        return _point_cylinder(s0 + t * e, c0, u, length, r)[0]

    lo, hi = 0.0, 1.0
    x1, x2 = hi - _GOLDEN, lo + _GOLDEN
    f1, f2 = f(x1), f(x2)
    for _ in range(60):
        if f1 <= f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - _GOLDEN * (hi - lo)
            f1 = f(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + _GOLDEN * (hi - lo)
            f2 = f(x2)
    t = x1 if f1 <= f2 else x2
    for te in (0.0, 1.0):
        if f(te) < min(f1, f2):
            t = te
    p = s0 + t * e
    s, _, nu = _point_cylinder(p, c0, u, length, r)
    n = -nu
    if 0.0 < t < 1.0:
        n = n + (-_dot(n, e) / _dot(e, e)) * e
        n = n / math.sqrt(_dot(n, n))
    return s, t, p, n


# -- certified fast paths (separated pairs): closed forms / Newton, accepted by GJK's criterion

FAST_MIN = 1e-6
_FAST_NEWTON = 12
_FAST_STEP = 1e-8


def _certified(ca, ua, hha, ra, cb, ub, hhb, rb, pa, pb, scale):
    """(ok, d, n): is (pa on a, pb on b) a closest pair, by GJK's support-gap rule?"""
    diff = pb - pa
    dd = _dot(diff, diff)
    lim = FAST_MIN * scale
    if not dd > lim * lim:
        return False, 0.0, diff
    d = math.sqrt(dd)
    n = diff / d
    low = _dot(n, _cyl_support(cb, ub, hhb, rb, -n) - _cyl_support(ca, ua, hha, ra, n))
    return d - low <= GJK_TOL * scale, d, n


def _seg_rim(s0, e, s, cr, u, r):
    """Segment s0 + s e vs the circle (cr, normal u, radius r): Newton on the squared
    distance from s, clamped to [0, 1]. (s, p, q), q the circle's nearest point."""
    w0 = s0 - cr
    z0 = _dot(w0, u)
    ez = _dot(e, u)
    pw = w0 + (-z0) * u
    pe = e + (-ez) * u
    aa = _dot(pe, pe)
    for _ in range(_FAST_NEWTON):
        rad = pw + s * pe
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
    p = s0 + s * e
    w = p - cr
    rad = w + (-_dot(w, u)) * u
    rr = math.sqrt(_dot(rad, rad))
    er = rad / rr if rr > 0.0 else _perp(u)
    return s, p, cr + r * er


def _rim_rim(ca, ua, hha, ra, cb, ub, hhb, rb, n):
    """Rim vs rim: damped Newton on the direction n (dual maximiser). Last supports (xa, xb)."""
    xa = _cyl_support(ca, ua, hha, ra, n)
    xb = _cyl_support(cb, ub, hhb, rb, -n)
    for _ in range(_FAST_NEWTON):
        w = xb - xa
        d = _dot(w, n)
        if not d > 0.0:
            break
        res = w + (-d) * n
        ta = _cross(ua, n)
        tb = _cross(ub, n)
        rha = math.sqrt(_dot(ta, ta))
        rhb = math.sqrt(_dot(tb, tb))
        if not (rha > 1e-9 and rhb > 1e-9):
            break
        ta = ta / rha
        tb = tb / rhb
        al = ra / rha
        be = rb / rhb
        k = al / (d + al)
        x = (res + (-k * _dot(ta, res)) * ta) / d
        y = (tb + (-k * _dot(ta, tb)) * ta) / d
        delta = x + (-be * _dot(tb, x) / (1.0 + be * _dot(tb, y))) * y
        for _ in range(4):
            m = n + delta
            m = m / math.sqrt(_dot(m, m))
            ya = _cyl_support(ca, ua, hha, ra, m)
            yb = _cyl_support(cb, ub, hhb, rb, -m)
            if _dot(yb - ya, m) >= d:
                break
            delta = delta * 0.25
        else:
            break  # no ascent: a kink (side or face contact), not rim to rim
        n, xa, xb = m, ya, yb
        if _dot(delta, delta) <= _FAST_STEP * _FAST_STEP:
            break
    return xa, xb


def _rim_face(ca, ua, hha, ra, cb, ub, hhb, rb, sb):
    """a's lowest point over b's end face sb (+1 top, -1 bottom): (ok, xa, foot)."""
    nf = ub * sb
    cf = cb + hhb * nf
    xa = _cyl_support(ca, ua, hha, ra, -nf)
    h = _dot(nf, xa - cf)
    q = xa + (-h) * nf
    rq = q - cf
    lim = rb * (1.0 - 1e-9)
    return h > 0.0 and _dot(rq, rq) < lim * lim, xa, q


def _end_candidate(pe, sign, e, la, c0, ub, lb, rc):
    """Segment end vs the cylinder (closed form): (ok, q); ok when the segment leaves q."""
    f, qc, _ = _point_cylinder(pe, c0, ub, lb, rc)
    return sign * _dot(e, qc - pe) < -1e-9 * la * f, qc


def _swept_cylinder_fast(s0, s1, s, p, c0, c1, rc):
    """Certified segment vs cylinder (not side to side): (ok, d, pa, pb, n) of the cores."""
    ua, la = _axis(s0, s1)
    ub, lb = _axis(c0, c1)
    if not (la > 0.0 and lb > 0.0):
        return False, 0.0, p, p, ua
    ca, cb = (s0 + s1) * 0.5, (c0 + c1) * 0.5
    hha, hhb = 0.5 * la, 0.5 * lb
    scale = _pair_scale(ca, hha, 0.0, cb, hhb, rc)
    e = s1 - s0
    first, second = (s1, s0) if s > 0.5 else (s0, s1)
    for k in range(2):
        pe = first if k == 0 else second
        sign = -1.0 if (s > 0.5) == (k == 0) else 1.0
        hit, qc = _end_candidate(pe, sign, e, la, c0, ub, lb, rc)
        if hit:
            ok, d, n = _certified(ca, ua, hha, 0.0, cb, ub, hhb, rc, pe, qc, scale)
            if ok:
                return True, d, pe, qc, n
            break
    cr = c1 if _dot(p - cb, ub) >= 0.0 else c0
    ss, ps, qr = _seg_rim(s0, e, s, cr, ub, rc)
    if 0.0 < ss < 1.0:
        ok, d, n = _certified(ca, ua, hha, 0.0, cb, ub, hhb, rc, ps, qr, scale)
        if ok:
            return True, d, ps, qr, n
    return False, 0.0, p, p, ua


def _side_rim(a0, a1, ra, ua, ca, b0, b1, rb, t, q):
    """b's side vs a's rim (b's axis segment vs the rim circle, Newton): (ok, pa, pb)."""
    cr = a1 if _dot(q - ca, ua) >= 0.0 else a0
    tt, pt, qr = _seg_rim(b0, b1 - b0, t, cr, ua, ra)
    m = pt - qr
    mm = math.sqrt(_dot(m, m))
    ok = 1e-9 < tt < 1.0 - 1e-9 and mm > rb
    return ok, qr, (pt + (-rb / mm) * m if ok else pt)


def _cylinder_cylinder_fast(a0, a1, ra, b0, b1, rb, s, t, p, q):
    """Certified cylinder vs cylinder (not side to side): (ok, d, pa, pb, n)."""
    ua, la = _axis(a0, a1)
    ub, lb = _axis(b0, b1)
    if not (la > 0.0 and lb > 0.0):
        return False, 0.0, p, q, ua
    ca, cb = (a0 + a1) * 0.5, (b0 + b1) * 0.5
    hha, hhb = 0.5 * la, 0.5 * lb
    scale = _pair_scale(ca, hha, ra, cb, hhb, rb)
    t_in, s_in = 0.0 < t < 1.0, 0.0 < s < 1.0
    one_in = t_in or s_in
    order = (  # sides first when their axis is inside, else the faces; then rim-rim
        (0 if t_in else (1 if s_in else 3)),
        (1 if t_in else (0 if s_in else 4)),
        2,
        (3 if one_in else 0),
        (4 if one_in else 1),
    )
    for c in order:
        if c == 0:
            ok, xa, xb = _side_rim(a0, a1, ra, ua, ca, b0, b1, rb, t, q)
        elif c == 1:
            ok, xb, xa = _side_rim(b0, b1, rb, ub, cb, a0, a1, ra, s, p)
        elif c == 2:
            diff = q - p
            dd = _dot(diff, diff)
            ok = dd > 0.0
            if ok:
                xa, xb = _rim_rim(ca, ua, hha, ra, cb, ub, hhb, rb, diff / math.sqrt(dd))
        elif c == 3:
            ok, xa, xb = _rim_face(ca, ua, hha, ra, cb, ub, hhb, rb, 1.0 if t > 0.5 else -1.0)
        else:
            ok, xb, xa = _rim_face(cb, ub, hhb, rb, ca, ua, hha, ra, 1.0 if s > 0.5 else -1.0)
        if ok:
            ok, d, n = _certified(ca, ua, hha, ra, cb, ub, hhb, rb, xa, xb, scale)
            if ok:
                return True, d, xa, xb, n
    return False, 0.0, p, q, ua


def _swept_cylinder(s0, s1, rs, c0, c1, rc) -> Result:
    """Swept segment (s0, s1, rs) vs cylinder (c0, c1, rc > 0)."""
    if s0[0] == s1[0] and s0[1] == s1[1] and s0[2] == s1[2]:
        return _sphere_cylinder(s0, rs, c0, c1, rc)
    s, t = _seg_seg(s0, s1, c0, c1)
    p, q = s0 + s * (s1 - s0), c0 + t * (c1 - c0)
    if 0.0 < t < 1.0:  # the capsule around the cylinder's axis touches on its side: exact
        diff = q - p
        dist = math.sqrt(_dot(diff, diff))
        if dist > rs + rc:
            n = diff / dist
            return dist - rs - rc, p + rs * n, q + (-rc) * n, n
    else:
        ok, d, pa, pb, n = _swept_cylinder_fast(s0, s1, s, p, c0, c1, rc)
        if ok:
            return d - rs, pa + rs * n, pb, n
    ua, la = _axis(s0, s1)
    ub, lb = _axis(c0, c1)
    ca, cb = (s0 + s1) * 0.5, (c0 + c1) * 0.5
    d, pa, pb, n, gap = _gjk_epa(ca, ua, 0.5 * la, 0.0, cb, ub, 0.5 * lb, rc, p, q)
    tol = GJK_TOL * _pair_scale(ca, 0.5 * la, 0.0, cb, 0.5 * lb, rc)
    if d > 0.0 and gap > tol:  # GJK stalled near a segment-to-rim contact: 1-D search
        f, _, p, m = _segment_cylinder(s0, s1, c0, ub, lb, rc)
        if f > 0.0 and f <= d + tol:
            d, pa, pb, n = f, p, p + f * m, m
    return d - rs, pa + rs * n, pb, n


def _side_as_capsule(p0, p1, r, c0, c1, rc):
    """Cylinder (p0, p1, r) by its side vs cylinder (c0, c1, rc): its axis capsule, exact
    when the capsule's closest point is inside the axis range. (ok, d, p_here, p_there, n)."""
    uc, lc = _axis(c0, c1)
    f, t, p, m = _segment_cylinder(p0, p1, c0, uc, lc, rc)
    ok = f > r and 1e-9 < t < 1.0 - 1e-9
    here = p + r * m
    return ok, f - r, here, here + (f - r) * m, m


def _axis_capsule(p0, p1, r, c0, c1, rc):
    """Cylinder (p0, p1, r) vs cylinder (c0, c1, rc) via the capsule of the first's axis:
    exact when its closest point is inside the axis range. (ok, d, p_here, p_there, n)."""
    u, length = _axis(p0, p1)
    uc, lc = _axis(c0, c1)
    s, t = _seg_seg(p0, p1, c0, c1)
    cc = (c0 + c1) * 0.5
    d, ps, pc, m, gap = _gjk_epa(
        (p0 + p1) * 0.5, u, 0.5 * length, 0.0, cc, uc, 0.5 * lc, rc,
        p0 + s * (p1 - p0), c0 + t * (c1 - c0),
    )  # fmt: skip
    along = _dot(ps - p0, u)
    scale = _pair_scale((p0 + p1) * 0.5, 0.5 * length, 0.0, cc, 0.5 * lc, rc)
    ok = d > r and gap <= GJK_TOL * scale and 1e-9 * length < along < (1.0 - 1e-9) * length
    return ok, d - r, ps + r * m, pc, m


def _cylinder_cylinder(a0, a1, ra, b0, b1, rb) -> Result:
    s, t = _seg_seg(a0, a1, b0, b1)
    p, q = a0 + s * (a1 - a0), b0 + t * (b1 - b0)
    if 0.0 < s < 1.0 and 0.0 < t < 1.0:
        # the axes' capsules contain the cylinders and touch on both sides: same distance
        diff = q - p
        dist = math.sqrt(_dot(diff, diff))
        if dist > ra + rb:
            n = diff / dist
            return dist - ra - rb, p + ra * n, q + (-rb) * n, n
    else:
        ok, d2, p2, q2, m2 = _cylinder_cylinder_fast(a0, a1, ra, b0, b1, rb, s, t, p, q)
        if ok:
            return d2, p2, q2, m2
        if 0.0 < t < 1.0:  # b likely touches by its side: a vs the capsule of b's axis
            ok, d2, p2, q2, m2 = _axis_capsule(b0, b1, rb, a0, a1, ra)
            if ok:
                return d2, q2, p2, -m2
        elif 0.0 < s < 1.0:
            ok, d2, p2, q2, m2 = _axis_capsule(a0, a1, ra, b0, b1, rb)
            if ok:
                return d2, p2, q2, m2
    ua, la = _axis(a0, a1)
    ub, lb = _axis(b0, b1)
    ca, cb = (a0 + a1) * 0.5, (b0 + b1) * 0.5
    d, pa, pb, n, gap = _gjk_epa(ca, ua, 0.5 * la, ra, cb, ub, 0.5 * lb, rb, p, q)
    scale = _pair_scale(ca, 0.5 * la, ra, cb, 0.5 * lb, rb)
    if d > 0.0 and gap > GJK_TOL * scale:
        # GJK stalls near side-to-rim contacts: redo as capsule (the side) vs cylinder
        if abs(_dot(n, ua)) < 0.05:
            ok, d2, p2, q2, m2 = _side_as_capsule(a0, a1, ra, b0, b1, rb)
            if ok and d2 <= d + GJK_TOL * scale:  # certified, and as close
                return d2, p2, q2, m2
        if abs(_dot(n, ub)) < 0.05:
            ok, d2, p2, q2, m2 = _side_as_capsule(b0, b1, rb, a0, a1, ra)
            if ok and d2 <= d + GJK_TOL * scale:  # certified, and as close
                return d2, q2, p2, -m2
    return d, pa, pb, n


def prim_distance(a, b) -> Result:
    """Signed distance (m) of packed rows a, b: ``(d, pa, pb, n)``, ``pb - pa = d n``.

    d < 0 when they overlap; pa, pb are the critical points (m) on a and b; n is the unit
    normal from a to b (moving b by -d n separates an overlapping pair).
    """
    ka, a0, a1, ra = _row_parts(a)
    kb, b0, b1, rb = _row_parts(b)
    cyl_a = ka == CYLINDER and ra > 0.0
    cyl_b = kb == CYLINDER and rb > 0.0
    if cyl_a and cyl_b:
        return _cylinder_cylinder(a0, a1, ra, b0, b1, rb)
    if cyl_b:
        return _swept_cylinder(a0, a1, ra, b0, b1, rb)
    if cyl_a:
        d, pb, pa, n = _swept_cylinder(b0, b1, rb, a0, a1, ra)
        return d, pa, pb, -n
    return _swept_pair(a0, a1, ra, b0, b1, rb)


def _bounding_sphere(row) -> tuple[np.ndarray, float]:
    kind, p0, p1, r = _row_parts(row)
    h = p1 - p0
    half = 0.5 * math.sqrt(_dot(h, h))
    c = p0 + 0.5 * h
    if kind == CYLINDER:
        return c, math.sqrt(half * half + r * r)
    return c, half + r


def bound_distance(a, b) -> float:
    """Lower bound (m) of the signed distance of rows a, b from their bounding spheres."""
    ca, rra = _bounding_sphere(a)
    cb, rrb = _bounding_sphere(b)
    dc = cb - ca
    return math.sqrt(_dot(dc, dc)) - rra - rrb


def batch_distance(prims_a, prims_b, pairs, out=None) -> np.ndarray:
    """Result rows (p, 10) ``[d, pa, pb, n]`` for the index pairs (p, 2) into prims_a/prims_b."""
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    if out is None:
        out = np.empty((pairs.shape[0], 10))
    for k, (i, j) in enumerate(pairs):
        d, pa, pb, n = prim_distance(prims_a[i], prims_b[j])
        out[k, 0], out[k, 1:4], out[k, 4:7], out[k, 7:10] = d, pa, pb, n
    return out
