"""Compiled desired-pose interpolation and orientation error (eqs. 3.3.4-3.3.6, 3.3.10-3.3.11).

Path segments are rows of a (K, SEG) float array, see :data:`SEG` and
:func:`redundancy.reference.pose.segment_row` which builds them. Within a segment
``s = clip((t - t0) / (t1 - t0), 0, 1)`` and

    p_d(t) = p0 + s (p1 - p0)
    R_d(t) = Rot(k_w, theta(s)) R0,     k_w = R0 k  (world axis of R0^T R1 = Rot(k, phi))

with ``theta = s phi`` for the geodesic (slerp) and, for the book's linear
interpolation of the matrix entries followed by re-orthonormalisation (polar
decomposition), the closed form ``theta = atan2(s sin phi, 1 - s (1 - cos phi))``:
the polar factor of ``R0 + s (R1 - R0)`` is exactly that rotation about the same axis.
Desired rates are the exact derivatives: ``v_d = (p1 - p0) s_dot`` and
``omega_d = k_w theta_dot``.
"""

from __future__ import annotations

import numba as nb
import numpy as np

# segment row layout
SEG_T0, SEG_T1, SEG_P0, SEG_P1, SEG_R0, SEG_K, SEG_PHI, SEG_MODE = 0, 1, 2, 5, 8, 17, 20, 21
SEG = 22
MODE_LINEAR, MODE_SLERP = 0, 1
FORM_SIN, FORM_ANGLE = 0, 1


@nb.njit(cache=True, inline="always")
def _angle_schedule(s, phi, mode):
    """theta(s) and d theta / d s for the two interpolation modes."""
    if mode == MODE_SLERP:
        return s * phi, phi
    sp = np.sin(phi)
    x = 1.0 - s * (1.0 - np.cos(phi))
    y = s * sp
    return np.arctan2(y, x), sp / (x * x + y * y)


@nb.njit(cache=True)
def desired_into(path, t, pd, Rd, vd, wd):
    """Desired position pd (m), rotation Rd, velocity vd (m/s), angular velocity wd (rad/s)."""
    K = path.shape[0]
    k = 0
    while k < K - 1 and t >= path[k, SEG_T1]:
        k += 1
    seg = path[k]
    t0, t1 = seg[SEG_T0], seg[SEG_T1]
    dur = t1 - t0
    if dur > 0.0:
        s = (t - t0) / dur
        sdot = 1.0 / dur
    else:
        s = 1.0
        sdot = 0.0
    if s < 0.0:  # before the segment: at rest; at its start the rate is already on
        s = 0.0
        sdot = 0.0
    elif s >= 1.0:
        s = 1.0
        sdot = 0.0
    for i in range(3):
        dp = seg[SEG_P1 + i] - seg[SEG_P0 + i]
        pd[i] = seg[SEG_P0 + i] + s * dp
        vd[i] = dp * sdot
    theta, dtheta = _angle_schedule(s, seg[SEG_PHI], int(seg[SEG_MODE]))
    kx, ky, kz = seg[SEG_K], seg[SEG_K + 1], seg[SEG_K + 2]
    wd[0] = kx * dtheta * sdot
    wd[1] = ky * dtheta * sdot
    wd[2] = kz * dtheta * sdot
    c = np.cos(theta)
    sn = np.sin(theta)
    v = 1.0 - c
    g00 = c + kx * kx * v
    g01 = kx * ky * v - kz * sn
    g02 = kx * kz * v + ky * sn
    g10 = ky * kx * v + kz * sn
    g11 = c + ky * ky * v
    g12 = ky * kz * v - kx * sn
    g20 = kz * kx * v - ky * sn
    g21 = kz * ky * v + kx * sn
    g22 = c + kz * kz * v
    for j in range(3):
        r0 = seg[SEG_R0 + j]
        r1 = seg[SEG_R0 + 3 + j]
        r2 = seg[SEG_R0 + 6 + j]
        Rd[0, j] = g00 * r0 + g01 * r1 + g02 * r2
        Rd[1, j] = g10 * r0 + g11 * r1 + g12 * r2
        Rd[2, j] = g20 * r0 + g21 * r1 + g22 * r2


@nb.njit(cache=True)
def orientation_error_into(R, Rd, form, e):
    """Orientation error e (3,) of actual R towards desired Rd, world frame (rad).

    With R_e = Rd R^T = Rot(k, phi): ``form`` 0 is the book's e_O = k sin(phi)
    (= 1/2 sum_i r_i x r_d,i), finite everywhere but zero again at phi = pi;
    ``form`` 1 is k phi, zero only when the orientations agree. Near phi = pi the
    axis is taken from the symmetric part of R_e (R_e + R_e^T = 2 k k^T (1 - cos) + 2 cos I),
    with its sign chosen to agree with the skew part, so the result stays finite.
    """
    # R_e = Rd R^T
    e00 = Rd[0, 0] * R[0, 0] + Rd[0, 1] * R[0, 1] + Rd[0, 2] * R[0, 2]
    e11 = Rd[1, 0] * R[1, 0] + Rd[1, 1] * R[1, 1] + Rd[1, 2] * R[1, 2]
    e22 = Rd[2, 0] * R[2, 0] + Rd[2, 1] * R[2, 1] + Rd[2, 2] * R[2, 2]
    e01 = Rd[0, 0] * R[1, 0] + Rd[0, 1] * R[1, 1] + Rd[0, 2] * R[1, 2]
    e10 = Rd[1, 0] * R[0, 0] + Rd[1, 1] * R[0, 1] + Rd[1, 2] * R[0, 2]
    e02 = Rd[0, 0] * R[2, 0] + Rd[0, 1] * R[2, 1] + Rd[0, 2] * R[2, 2]
    e20 = Rd[2, 0] * R[0, 0] + Rd[2, 1] * R[0, 1] + Rd[2, 2] * R[0, 2]
    e12 = Rd[1, 0] * R[2, 0] + Rd[1, 1] * R[2, 1] + Rd[1, 2] * R[2, 2]
    e21 = Rd[2, 0] * R[1, 0] + Rd[2, 1] * R[1, 1] + Rd[2, 2] * R[1, 2]
    vx = 0.5 * (e21 - e12)
    vy = 0.5 * (e02 - e20)
    vz = 0.5 * (e10 - e01)
    if form == FORM_SIN:
        e[0] = vx
        e[1] = vy
        e[2] = vz
        return
    sn = np.sqrt(vx * vx + vy * vy + vz * vz)
    cs = 0.5 * (e00 + e11 + e22 - 1.0)
    phi = np.arctan2(sn, cs)
    if cs > -0.9:
        # sin(phi) is well conditioned here; phi / sin(phi) -> 1 as phi -> 0
        f = 1.0 if sn < 1e-12 else phi / sn
        e[0] = vx * f
        e[1] = vy * f
        e[2] = vz * f
        return
    # near pi: k k^T = (R_e + R_e^T - 2 cos I) / (2 (1 - cos))
    d = 1.0 / (1.0 - cs)
    kxx = (e00 - cs) * d
    kyy = (e11 - cs) * d
    kzz = (e22 - cs) * d
    if kxx >= kyy and kxx >= kzz:
        kx = np.sqrt(max(kxx, 0.0))
        ky = 0.5 * (e01 + e10) * d / kx
        kz = 0.5 * (e02 + e20) * d / kx
    elif kyy >= kzz:
        ky = np.sqrt(max(kyy, 0.0))
        kx = 0.5 * (e01 + e10) * d / ky
        kz = 0.5 * (e12 + e21) * d / ky
    else:
        kz = np.sqrt(max(kzz, 0.0))
        kx = 0.5 * (e02 + e20) * d / kz
        ky = 0.5 * (e12 + e21) * d / kz
    nk = np.sqrt(kx * kx + ky * ky + kz * kz)
    kx /= nk
    ky /= nk
    kz /= nk
    if kx * vx + ky * vy + kz * vz < 0.0:
        kx, ky, kz = -kx, -ky, -kz
    e[0] = kx * phi
    e[1] = ky * phi
    e[2] = kz * phi
