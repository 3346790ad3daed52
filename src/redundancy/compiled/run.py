"""A stretch of a simulated run in one compiled call: scripted obstacle motions, the
control step, explicit Euler q_{k+1} = q_k + dt q_dot_k, and every logged value of each
step written into preallocated arrays. :func:`redundancy.simulation.simulate` calls it chunk
by chunk (so a run's memory stays bounded, and Ctrl-C is seen between chunks) whenever the
obstacles move by scripted motions; its Python loop is the reference (tests: same log to
1e-12)."""

from __future__ import annotations

import numba as nb
import numpy as np

from . import layout as L
from .motion import move_all
from .step import I_N, I_O, I_OBST, I_OUT, I_WS, step
from .views import view2, view3


@nb.njit(cache=True)
def run_chunk(buf, idx, mot, wp, q, k0, m, dt, dsl, rows, frames, obs, crits, tmp):
    """Steps k0 .. k0 + m - 1 at t = k dt (s) from joint positions ``q`` (updated in place).

    Per step s: ``rows[s]`` = [t, q, q_dot, diag slices ``dsl`` (start, count)...],
    ``frames[s]`` the world frames, ``obs[s]`` the obstacles' [primitive, SOI] rows,
    ``crits[s]`` the step's active-task rows. Returns (steps recorded, status): a step
    whose status is not 0 is not recorded and ends the chunk (q is then that step's)."""
    n = idx[I_N]
    no = idx[I_O]
    obst = view2(buf[idx[I_OBST] : idx[I_OBST] + L.OBST * no], no, L.OBST)
    F = view3(buf[idx[I_WS] : idx[I_WS] + 16 * (n + 1)], n + 1, 4, 4)
    o_out = idx[I_OUT]
    cmax = crits.shape[1]
    for s in range(m):
        k = k0 + s
        t = k * dt
        if no > 0:
            move_all(obst, mot, wp, t, tmp)
        st = step(buf, idx, q, t)
        if st != 0:
            return s, st
        row = rows[s]
        row[0] = t
        for i in range(n):
            row[1 + i] = q[i]
            row[1 + n + i] = buf[o_out + i]
        j = 1 + 2 * n
        for c in range(dsl.shape[0]):
            for e in range(dsl[c, 1]):
                row[j] = buf[o_out + n + dsl[c, 0] + e]
                j += 1
        for f in range(F.shape[0]):  # frames[s] = F, elementwise (no broadcasting error path)
            for r in range(4):
                for c in range(4):
                    frames[s, f, r, c] = F[f, r, c]
        for kk in range(no):
            for c in range(8):
                obs[s, kk, c] = obst[kk, L.O_REAL + c]
                obs[s, kk, 8 + c] = obst[kk, L.O_SOI + c]
        c0 = o_out + n + L.DIAG
        for c in range(cmax):
            for e in range(L.CRIT):
                crits[s, c, e] = buf[c0 + c * L.CRIT + e]
        for i in range(n):
            q[i] += dt * buf[o_out + i]
    return m, 0


@nb.njit(cache=True)
def critical_points(crits, m, pts):
    """pts[s, c] = [pa, pb, h] of the c-th obstacle or self row of step s (< m) of a chunk's
    ``crits`` (NaN rows after the last); joint rows carry no points. Returns nothing."""
    cmax = crits.shape[1]
    for s in range(m):
        c = 0
        for r in range(cmax):
            kind = crits[s, r, 0]
            if kind < 0.0:
                break
            if kind == L.C_JL:
                continue
            for e in range(6):
                pts[s, c, e] = crits[s, r, 5 + e]
            pts[s, c, 6] = crits[s, r, 3]
            c += 1
        for cc in range(c, cmax):
            for e in range(7):
                pts[s, cc, e] = np.nan
