"""Stage: hard limits as the QP's bounds and rows (solver "qp"; not in the book).

Joint i gets one interval lo_i <= q_dot_i <= hi_i, the intersection of

* speed:        |q_dot_i| <= v_i;
* acceleration: |q_dot_i - q_dot_prev,i| <= a_i dt;
* position, step form:  q_lo + margin <= q_i + dt q_dot_i / gain <= q_hi - margin, i.e.
  q_dot_i <= gain (q_hi - margin - q_i) / dt, and with an acceleration limit also the
  discrete braking bound of :func:`braking_bound` (the joint can still brake in time, and
  the next step's bound is never more than a_i dt lower);
  damper form: inside a zone z of the limit, q_dot_i <= xi (q_hi - margin - q_i) / z.

When these conflict (a joint already past a limit, or too fast to brake) the interval is
made consistent by priority, speed first, then position, then acceleration, and the amount
given up is reported as that joint's relaxation.

Each arm-obstacle pair and self pair closer than its influence distance d_i gets a velocity
damper row (Faverjon-Tournassoud), with the obstacle's own velocity fed forward:

    d_dot = r q_dot + u^T v_obstacle >= -xi (d - d_s) / (d_i - d_s)

r = -u^T J(p_a) for a body point p_a, u the unit normal from the arm to the obstacle; for a
self pair r = u^T (J(p_b) - J(p_a)). Stored as rows C q_dot >= lo.

The row is linear in q_dot, the distance is not: a link that turns while it slides past an
obstacle ends a step closer than d + dt d_dot says (about 0.08 mm per step on the README's
scene, which added up to 0.4 mm below d_s). With the correction on (ours; ``correct`` of the
limits), each step predicts every row's next distance d + dt (r q_dot + u^T v)
(:func:`predict_distances`), and the next step, when it comes at t + dt, tightens that
pair's row by the error it then measures, e = d - d_pred < 0 (clipped at 0.1 (d_i - d_s)):

    r q_dot + u^T v >= -xi (d - d_s) / (d_i - d_s) - e / dt

a one-step disturbance observer: a slowly varying error (curvature, an obstacle that moves
otherwise than its reported velocity says; tests/test_damper_correction.py) is taken off the
next step.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .. import layout as L
from ..kinematics import point_row_into


@nb.njit(cache=True, inline="always")
def braking_bound(room, a, dt, gain, damper):
    """The largest speed (rad/s) toward a limit ``room`` (rad) away from which the joint can
    still stop within its acceleration limit ``a`` (rad/s^2). Step form (ours, issue 24): the
    discrete braking curve v (v + a dt) = 2 a (room - c a dt^2), c = (2 - g)^2 / (8 g^2) for
    the step gain g: from any speed it allows, the next step's bound (this one's, or the
    step form's g room / dt) is at most a dt lower, so the acceleration limit never has to
    give way to the position limit (the continuous sqrt(2 a room) asked up to twice a dt
    where the step form takes over; the joint now stops at most c a dt^2, 0.2 mrad at
    a = 13 rad/s^2, short of the limit). Damper form: sqrt(2 a room), as before."""
    if damper:
        return np.sqrt(2.0 * a * room)
    a = a * (1.0 - 1e-9)  # a hair inside: rounding never makes the two bounds cross
    r = room - (2.0 - gain) ** 2 / (8.0 * gain * gain) * a * dt * dt
    if r <= 0.0:
        return 0.0
    h = 0.5 * a * dt
    return np.sqrt(h * h + 2.0 * a * r) - h


@nb.njit(cache=True)
def joint_box(q, qprev, prm, blk, lo, hi, lim):
    """Fill the joint interval ``lo``, ``hi`` (rad/s or m/s) and the joint rows of ``lim``;
    returns the largest relaxation the priorities needed."""
    n = q.shape[0]
    dt = prm[L.P_DT]
    gain = prm[L.P_LQGAIN]
    zone = prm[L.P_LQZONE]
    damper = prm[L.P_LQFORM] == 1.0
    vmax_relax = 0.0
    for i in range(n):
        vlo, vhi = -np.inf, np.inf
        if prm[L.P_LVON] > 0.0:
            vhi = blk[L.B_VMAX * n + i]
            vlo = -vhi
        alo, ahi = -np.inf, np.inf
        amax = blk[L.B_AMAX * n + i]
        if prm[L.P_LAON] > 0.0:
            alo = qprev[i] - amax * dt
            ahi = qprev[i] + amax * dt
        plo, phi = -np.inf, np.inf
        if prm[L.P_LQON] > 0.0:
            mg = blk[L.B_LQMARGIN * n + i]
            up = blk[L.B_LQHI * n + i] - mg - q[i]  # room to the upper limit
            dn = q[i] - (blk[L.B_LQLO * n + i] + mg)  # room to the lower limit
            if damper:
                if up < zone:
                    phi = gain * up / zone
                if dn < zone:
                    plo = -gain * dn / zone
            else:
                phi = gain * up / dt
                plo = -gain * dn / dt
            if prm[L.P_LAON] > 0.0:
                if up > 0.0:
                    phi = min(phi, braking_bound(up, amax, dt, gain, damper))
                if dn > 0.0:
                    plo = max(plo, -braking_bound(dn, amax, dt, gain, damper))
        # intersect by priority: speed, then position, then acceleration
        l1, h1 = vlo, vhi
        relax = 0.0
        l2, h2 = max(l1, plo), min(h1, phi)
        if l2 > h2:  # position conflicts with speed: keep speed, get as close as it allows
            relax = l2 - h2
            if plo > h1:
                l2, h2 = h1, h1
            else:
                l2, h2 = l1, l1
        l3, h3 = max(l2, alo), min(h2, ahi)
        if l3 > h3:  # acceleration conflicts: keep the rest, nearest side
            relax = max(relax, l3 - h3)
            if alo > h2:
                l3, h3 = h2, h2
            else:
                l3, h3 = l2, l2
        lo[i] = l3
        hi[i] = h3
        row = lim[i]
        row[0] = L.C_JL
        row[1] = i
        row[2] = -1
        row[3] = q[i]
        row[4] = l3
        row[5] = h3
        row[6] = relax
        row[7] = 0.0
        if relax > vmax_relax:
            vmax_relax = relax
    return vmax_relax


@nb.njit(cache=True, inline="always")
def _damper(d, ds, di, xi):
    """Lower bound on d_dot (m/s) of the velocity damper at distance d (m)."""
    return -xi * (d - ds) / (di - ds)


@nb.njit(cache=True, inline="always")
def _state_views(state):
    """(predicted distance per pair slot, pair slot per row, feed-forward per row) of the
    persistent ``state`` (layout.state_size; state[0] valid flag, state[1] its time)."""
    cap = (state.shape[0] - 2) // 3
    return state[2 : 2 + cap], state[2 + cap : 2 + 2 * cap], state[2 + 2 * cap : 2 + 3 * cap]


@nb.njit(cache=True, inline="always")
def _correction(d, pred, span, dt):
    """e / dt (m/s, <= 0) for the error e = d - pred (m) of the last step's prediction, 0 when
    there was none or the pair is no closer than predicted; e clipped at -0.1 span."""
    if not np.isfinite(pred):
        return 0.0
    e = d - pred
    if e >= 0.0:
        return 0.0
    return max(e, -0.1 * span) / dt


@nb.njit(cache=True)
def collision_rows(
    Z, O, jtype, bodies, obst, pairs, prm, odist, sdist, C, rlo, rhi, lim, r0, state, t
):
    """Write one damper row per close pair into C, rlo, rhi and ``lim`` from row ``r0`` of
    ``lim`` (rows 0..n-1 are the joints), each corrected by its pair's prediction error when
    the last step predicted for this ``t`` (s) (``state``: see layout.state_size). Returns
    the number of rows."""
    n = Z.shape[0]
    m = bodies.shape[0]
    no = obst.shape[0]
    dt = prm[L.P_DT]
    dpred, rslot, rff = _state_views(state)
    valid = state[0] > 0.0 and abs(t - state[1]) <= 1e-6 * dt
    nr = 0
    if prm[L.P_LOON] > 0.0:
        ds, di, xi = prm[L.P_LODS], prm[L.P_LODI], prm[L.P_LOXI]
        corr = valid and prm[L.P_LOCORR] > 0.0
        for k in range(no):
            v = obst[k, L.O_VEL : L.O_VEL + 3]
            for j in range(m):
                rec = odist[j * no + k]
                if rec[0] <= 0.0 or rec[1] >= di:
                    continue
                u = rec[8:11]
                c = C[nr]
                for i in range(n):
                    c[i] = 0.0
                point_row_into(Z, O, jtype, int(bodies[j, 0]), rec[2:5], u, 1.0, c)
                ff = u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
                rlo[nr] = _damper(rec[1], ds, di, xi) - ff
                if corr:
                    rlo[nr] -= _correction(rec[1], dpred[j * no + k], di - ds, dt)
                rhi[nr] = np.inf
                rslot[nr] = j * no + k
                rff[nr] = ff
                _lim_row(lim[r0 + nr], L.C_OBST, j, k, rec[1], rlo[nr])
                nr += 1
    if prm[L.P_LSON] > 0.0:
        ds, di, xi = prm[L.P_LSDS], prm[L.P_LSDI], prm[L.P_LSXI]
        corr = valid and prm[L.P_LSCORR] > 0.0
        for p in range(pairs.shape[0]):
            rec = sdist[p]
            if rec[0] <= 0.0 or rec[1] >= di:
                continue
            u = rec[8:11]
            c = C[nr]
            for i in range(n):
                c[i] = 0.0
            point_row_into(Z, O, jtype, int(bodies[pairs[p, 0], 0]), rec[2:5], u, 1.0, c)
            point_row_into(Z, O, jtype, int(bodies[pairs[p, 1], 0]), rec[5:8], u, -1.0, c)
            rlo[nr] = _damper(rec[1], ds, di, xi)
            if corr:
                rlo[nr] -= _correction(rec[1], dpred[m * no + p], di - ds, dt)
            rhi[nr] = np.inf
            rslot[nr] = m * no + p
            rff[nr] = 0.0
            _lim_row(lim[r0 + nr], L.C_SELF, pairs[p, 0], pairs[p, 1], rec[1], rlo[nr])
            nr += 1
    for c in range(r0 + nr, lim.shape[0]):
        lim[c, 0] = -1.0
    return nr


@nb.njit(cache=True)
def predict_distances(C, x, nr, lim, r0, prm, state, t):
    """After a solved QP step at ``t`` (s): each damper row's distance at t + dt to first
    order, d + dt (r q_dot + u^T v) (m), into its pair's slot of ``state``; NaN for the
    pairs without a row. The next step's :func:`collision_rows` compares."""
    n = x.shape[0]
    dt = prm[L.P_DT]
    dpred, rslot, rff = _state_views(state)
    for s in range(dpred.shape[0]):
        dpred[s] = np.nan
    for r in range(nr):
        dd = rff[r]
        for i in range(n):
            dd += C[r, i] * x[i]
        dpred[int(rslot[r])] = lim[r0 + r, 3] + dt * dd
    state[0] = 1.0
    state[1] = t + dt


@nb.njit(cache=True, inline="always")
def _lim_row(row, kind, i, j, d, lo):
    row[0] = kind
    row[1] = i
    row[2] = j
    row[3] = d
    row[4] = lo
    row[5] = np.inf
    row[6] = 0.0
    row[7] = 0.0
