"""The joint interval: the joint limits intersected, by priority; plain-numpy reference of
:func:`redundancy.compiled.stages.limits.joint_box`.

Joint limits as bounds of the QP (ours; the book keeps joint limits as a weighted task).

Each joint's q_dot_i gets one interval, the intersection of the joint limits below; where
they conflict (a joint already past a limit, too fast to brake) the interval is made
consistent by priority: speed first, then position, then acceleration (a drive's own ramp
catches one over-fast acceleration command; nothing catches an end stop), and the amount
given up is reported as that joint's relaxation (rad/s, or m/s for a prismatic joint).
"""

from __future__ import annotations

import numpy as np


def braking_bound(room, a, dt, gain, form="step"):
    """The largest speed (rad/s) toward a limit ``room`` (rad) away that still lets the joint
    stop under its acceleration limit ``a`` (rad/s^2). Step form: the discrete braking curve
    v (v + a dt) = 2 a (room - c a dt^2), c = (2 - g)^2 / (8 g^2) for the step gain g (0
    where room <= c a dt^2); with it, from any speed the interval allows, the next step's
    bound is at most a dt lower, so the acceleration limit never gives way to the position
    limit. Damper form: sqrt(2 a room). (:func:`redundancy.compiled.stages.limits.braking_bound`)"""
    if form == "damper":
        return float(np.sqrt(2 * a * room))
    a = a * (1.0 - 1e-9)  # a hair inside: rounding never makes the two bounds cross
    r = room - (2.0 - gain) ** 2 / (8.0 * gain * gain) * a * dt * dt
    if r <= 0:
        return 0.0
    h = 0.5 * a * dt
    return float(np.sqrt(h * h + 2 * a * r) - h)


def joint_interval(
    q: np.ndarray,
    qd_prev: np.ndarray,
    dt: float,
    position: tuple | None = None,
    velocity: np.ndarray | None = None,
    acceleration: np.ndarray | None = None,
    robot: object = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Plain-numpy reference of the compiled joint interval: (lo, hi, relaxation) (n,) each,
    from the resolved limits (``position`` = (lower, upper, margin, form, gain, zone),
    ``velocity`` (n,), ``acceleration`` (n,); None for a limit that is off)."""
    n = q.shape[0]
    lo, hi, rel = np.empty(n), np.empty(n), np.zeros(n)
    for i in range(n):
        vlo, vhi = -np.inf, np.inf
        if velocity is not None:
            vlo, vhi = -velocity[i], velocity[i]
        alo, ahi = -np.inf, np.inf
        if acceleration is not None:
            alo, ahi = qd_prev[i] - acceleration[i] * dt, qd_prev[i] + acceleration[i] * dt
        plo, phi = -np.inf, np.inf
        if position is not None:
            lower, upper, margin, form, gain, zone = position
            up = upper[i] - margin[i] - q[i]
            dn = q[i] - (lower[i] + margin[i])
            if form == "damper":
                phi = gain * up / zone if up < zone else np.inf
                plo = -gain * dn / zone if dn < zone else -np.inf
            else:
                phi, plo = gain * up / dt, -gain * dn / dt
            if acceleration is not None:
                if up > 0:
                    phi = min(phi, braking_bound(up, acceleration[i], dt, gain, form))
                if dn > 0:
                    plo = max(plo, -braking_bound(dn, acceleration[i], dt, gain, form))
        l2, h2 = max(vlo, plo), min(vhi, phi)
        if l2 > h2:
            rel[i] = l2 - h2
            l2 = h2 = vhi if plo > vhi else vlo
        l3, h3 = max(l2, alo), min(h2, ahi)
        if l3 > h3:
            rel[i] = max(rel[i], l3 - h3)
            l3 = h3 = h2 if alo > h2 else l2
        lo[i], hi[i] = l3, h3
    return lo, hi, rel
