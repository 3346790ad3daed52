"""Helpers the stages share: activation schedule, the capsule distance bound, row updates."""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True, inline="always")
def smoothstep(x):
    """0 for x <= 0, 1 for x >= 1, 3x^2 - 2x^3 between: a C^1 activation."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * (3.0 - 2.0 * x)


@nb.njit(cache=True, inline="always")
def clamp01(x):
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


@nb.njit(cache=True)
def capsule_bound(a, b):
    """Lower bound (m) of the distance of packed rows a, b: the distance of the capsules on
    the same axes and radii, which enclose flat cylinders. Exact for sphere and capsule
    pairs; for cylinders a tight bound at the cost of one segment-segment query (Ericson's
    clamped closest points). It repeats the clamping of ``compiled.distance._seg_seg`` in
    scalars because it needs the distance only, not a deterministic witness pair, and runs
    2.5x faster that way (0.04 us), which matters for 70 self pairs per step."""
    d1x, d1y, d1z = a[4] - a[1], a[5] - a[2], a[6] - a[3]
    d2x, d2y, d2z = b[4] - b[1], b[5] - b[2], b[6] - b[3]
    if a[0] == 0.0:  # a sphere is its centre, whatever p1 holds
        d1x, d1y, d1z = 0.0, 0.0, 0.0
    if b[0] == 0.0:
        d2x, d2y, d2z = 0.0, 0.0, 0.0
    rx, ry, rz = a[1] - b[1], a[2] - b[2], a[3] - b[3]
    aa = d1x * d1x + d1y * d1y + d1z * d1z
    ee = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    tiny = 1e-24
    if aa <= tiny and ee <= tiny:
        s = 0.0
        t = 0.0
    elif aa <= tiny:
        s = 0.0
        t = clamp01(f / ee)
    else:
        c = d1x * rx + d1y * ry + d1z * rz
        if ee <= tiny:
            t = 0.0
            s = clamp01(-c / aa)
        else:
            bb = d1x * d2x + d1y * d2y + d1z * d2z
            den = aa * ee - bb * bb
            s = clamp01((bb * f - c * ee) / den) if den > 1e-14 * aa * ee else 0.0
            t = (bb * s + f) / ee
            if t < 0.0:
                t = 0.0
                s = clamp01(-c / aa)
            elif t > 1.0:
                t = 1.0
                s = clamp01((bb - c) / aa)
    dx = rx + s * d1x - t * d2x
    dy = ry + s * d1y - t * d2y
    dz = rz + s * d1z - t * d2z
    return np.sqrt(dx * dx + dy * dy + dz * dz) - a[7] - b[7]


@nb.njit(cache=True, inline="always")
def add_row(A, b, r, w, z, n):
    """A += w r r^T, b += w r z (one scalar additional task)."""
    for i in range(n):
        wi = w * r[i]
        b[i] += wi * z
        for j in range(n):
            A[i, j] += wi * r[j]


@nb.njit(cache=True, inline="always")
def log_crit(crit, c, kind, i, j, h, w, pa, pb):
    row = crit[c]
    row[0] = kind
    row[1] = i
    row[2] = j
    row[3] = h
    row[4] = w
    for k in range(3):
        row[5 + k] = pa[k]
        row[8 + k] = pb[k]


@nb.njit(cache=True, inline="always")
def store_distance(rec, dres):
    """Cache an exact distance result ``[d, pa, pb, n]`` in a record ``[valid, d, pa, pb, n]``."""
    rec[0] = 1.0
    for k in range(10):
        rec[1 + k] = dres[k]
