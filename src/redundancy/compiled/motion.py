"""Scripted obstacle motions, compiled: the twin of :mod:`redundancy.motion` (static, linear,
waypoints, periodic), so that a whole run, or ``Controller.update_obstacles``, moves its
obstacles without Python.

Each obstacle is one row of ``mot`` (o, MOT): the motion's kind and parameters and the
obstacle's packed primitive and SOI at offset 0; waypoint motions index a shared ``wp``
array of rows ``[t, x, y, z]`` (s, m). The arithmetic repeats :mod:`redundancy.motion`
operation for operation, so both give the same rows bit for bit (tested).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from . import layout as L

K_STATIC, K_LINEAR, K_WAYPOINTS, K_PERIODIC = 0, 1, 2, 3
M_KIND, M_T0, M_T1, M_V, M_PERIOD, M_PHASE, M_WOFF, M_WCNT, M_REAL, M_SOI = (
    0, 1, 2, 3, 6, 7, 8, 9, 10, 18,
)  # fmt: skip
MOT = 26


@nb.njit(cache=True)
def _offset_velocity(row, wp, t, off, vel):
    kind = int(row[M_KIND])
    for i in range(3):
        off[i] = 0.0
        vel[i] = 0.0
    if kind == K_LINEAR:
        t0, t1 = row[M_T0], row[M_T1]
        tau = min(max(t, t0), t1) - t0
        moving = t0 <= t < t1
        for i in range(3):
            off[i] = row[M_V + i] * tau
            vel[i] = row[M_V + i] if moving else 0.0
    elif kind == K_PERIODIC:
        period, phase = row[M_PERIOD], row[M_PHASE]
        s = np.sin(2 * np.pi * t / period + phase)
        w = 2 * np.pi / period
        c = np.cos(w * t + phase)
        for i in range(3):
            off[i] = row[M_V + i] * s
            vel[i] = row[M_V + i] * w * c
    elif kind == K_WAYPOINTS:
        o = int(row[M_WOFF])
        cnt = int(row[M_WCNT])
        ts = wp[o : o + cnt, 0]
        if t <= ts[0]:
            for i in range(3):
                off[i] = wp[o, 1 + i]
        elif t >= ts[cnt - 1]:
            for i in range(3):
                off[i] = wp[o + cnt - 1, 1 + i]
        else:
            k = 0
            while k < cnt - 2 and ts[k + 1] <= t:
                k += 1
            for i in range(3):
                f0, f1 = wp[o + k, 1 + i], wp[o + k + 1, 1 + i]
                slope = (f1 - f0) / (ts[k + 1] - ts[k])
                off[i] = slope * (t - ts[k]) + f0
        if ts[0] <= t < ts[cnt - 1]:
            k = 0
            while k < cnt - 2 and ts[k + 1] <= t:
                k += 1
            for i in range(3):
                vel[i] = (wp[o + k + 1, 1 + i] - wp[o + k, 1 + i]) / (ts[k + 1] - ts[k])


@nb.njit(cache=True)
def move_all(obst, mot, wp, t, tmp):
    """Set every obstacle row of ``obst`` (o, OBST) to its scripted state at time t (s):
    primitive and SOI translated by the offset, velocity, enabled. ``tmp``: 6 floats."""
    off = tmp[:3]
    vel = tmp[3:6]
    for k in range(obst.shape[0]):
        row = mot[k]
        _offset_velocity(row, wp, t, off, vel)
        ob = obst[k]
        for c in range(8):
            ob[L.O_REAL + c] = row[M_REAL + c]
            ob[L.O_SOI + c] = row[M_SOI + c]
        for i in range(3):
            ob[L.O_REAL + 1 + i] += off[i]
            ob[L.O_REAL + 4 + i] += off[i]
            ob[L.O_SOI + 1 + i] += off[i]
            ob[L.O_SOI + 4 + i] += off[i]
            ob[L.O_VEL + i] = vel[i]
        ob[L.O_ON] = 1.0
