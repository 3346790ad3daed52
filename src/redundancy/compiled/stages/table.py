"""Stage: the task table, every task outside the book's main task, from one packed table.

Each row of ``tab`` (:data:`redundancy.compiled.layout.T_KIND` ...) is one task: position,
orientation or frame task on frame F[k] @ offset, a joint task (posture or chosen joints), or
a relative frame task. For each, the rows J (r, n), reference rates x_r and weights w are
formed and added to its level's A += J^T W J, b += J^T W x_r; the errors, the rates x_r
and the rows J are written back into the table row (:func:`table_residual` reads them after
the solve). The math of each kind
is the numpy task of the same name in :mod:`redundancy.tasks` (frame, posture, relative),
which the tests hold this stage to. A controller with any number of these needs no new kernel.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .. import layout as L
from ..kinematics import point_jacobian_into
from ..pose import SEG, desired_into, orientation_error_into
from ..views import view2


@nb.njit(cache=True, inline="always")
def _frame(F, k, off, T):
    """T (4x4) = F[k] @ off (off row-major, 16)."""
    for r in range(3):
        for c in range(4):
            s = 0.0
            for j in range(4):
                s += F[k, r, j] * off[4 * j + c]
            T[r, c] = s
    T[3, 0] = 0.0
    T[3, 1] = 0.0
    T[3, 2] = 0.0
    T[3, 3] = 1.0


@nb.njit(cache=True, inline="always")
def _angular(Z, jtype, k, Ja):
    """Angular Jacobian (3, n) of a frame on link k."""
    n = Z.shape[0]
    for j in range(n):
        on = j < k and jtype[j] != 1.0
        for r in range(3):
            Ja[r, j] = Z[j, r] if on else 0.0


@nb.njit(cache=True, inline="always")
def _add_row(A, b, Jrow, w, xr):
    n = A.shape[0]
    for i in range(n):
        wi = w * Jrow[i]
        if wi == 0.0:
            continue
        b[i] += wi * xr
        for j in range(n):
            A[i, j] += wi * Jrow[j]


@nb.njit(cache=True)
def table_rows(F, Z, O, jtype, q, tab, pathflat, t, As, bs, sc):
    """Add the rows of every task of ``tab`` (nt, task_width) at time t (s) to its level's
    ``As[lev]``, ``bs[lev]``. ``pathflat`` holds the path segments (SEG each),
    ``sc`` is scratch (see layout.levels_size)."""
    n = Z.shape[0]
    nt = tab.shape[0]
    o = 0
    Jl = view2(sc[o : o + 3 * n], 3, n)
    o += 3 * n
    Ja = view2(sc[o : o + 3 * n], 3, n)
    o += 3 * n
    Jl2 = view2(sc[o : o + 3 * n], 3, n)
    o += 3 * n
    Ja2 = view2(sc[o : o + 3 * n], 3, n)
    o += 3 * n
    T = view2(sc[o : o + 16], 4, 4)
    o += 16
    T2 = view2(sc[o : o + 16], 4, 4)
    o += 16
    Rd = view2(sc[o : o + 9], 3, 3)
    o += 9
    pd = sc[o : o + 3]
    vd = sc[o + 3 : o + 6]
    wd = sc[o + 6 : o + 9]
    e = sc[o + 9 : o + 12]
    pdes = sc[o + 12 : o + 15]
    for ti in range(nt):
        row = tab[ti]
        kind = int(row[L.T_KIND])
        lev = int(row[L.T_LEV])
        A = As[lev]
        b = bs[lev]
        gain = row[L.T_GAIN]
        if kind == L.K_JOINT:  # its error q_ref - q goes where frame tasks keep J
            qr = L.T_J + 6 * n
            for i in range(n):
                ej = row[qr + i] - q[i]
                row[L.T_J + i] = ej
                w = row[qr + n + i]
                if w == 0.0:
                    continue
                A[i, i] += w
                b[i] += w * gain * ej
            continue
        k = int(row[L.T_LINK])
        _frame(F, k, row[L.T_OFF : L.T_OFF + 16], T)
        if kind == L.K_REL:  # desired pose of frame a: T_b @ target (frame b on link kb)
            kb = int(row[L.T_LINKB])
            _frame(F, kb, row[L.T_OFFB : L.T_OFFB + 16], T2)
            for r in range(3):
                for c in range(3):
                    s = 0.0
                    for j in range(3):
                        s += T2[r, j] * row[L.T_TGT + 4 * j + c]
                    Rd[r, c] = s
                s = T2[r, 3]
                for j in range(3):
                    s += T2[r, j] * row[L.T_TGT + 4 * j + 3]
                pd[r] = s
                vd[r] = 0.0
                wd[r] = 0.0
        elif row[L.T_MODE] > 0.0:
            s0 = int(row[L.T_SEG0])
            ns = int(row[L.T_NSEG])
            path = view2(pathflat[SEG * s0 : SEG * (s0 + ns)], ns, SEG)
            desired_into(path, t, pd, Rd, vd, wd)
        else:
            for r in range(3):
                for c in range(3):
                    Rd[r, c] = row[L.T_TGT + 4 * r + c]
                pd[r] = row[L.T_TGT + 4 * r + 3]
                vd[r] = 0.0
                wd[r] = 0.0
        for r in range(3):
            pdes[r] = T[r, 3]
        point_jacobian_into(Z, O, jtype, k, pdes, Jl)
        _angular(Z, jtype, k, Ja)
        if kind == L.K_REL:  # minus frame b's motion at the desired point
            point_jacobian_into(Z, O, jtype, kb, pd, Jl2)
            _angular(Z, jtype, kb, Ja2)
            for r in range(3):
                for j in range(n):
                    Jl[r, j] -= Jl2[r, j]
                    Ja[r, j] -= Ja2[r, j]
        orientation_error_into(T[:3, :3], Rd, int(row[L.T_FORM]), e)
        epn = 0.0
        eon = 0.0
        for r in range(3):
            ep = pd[r] - T[r, 3]
            row[L.T_EP + r] = ep
            row[L.T_EO + r] = e[r]
            epn += ep * ep
            eon += e[r] * e[r]
        row[L.T_EPN] = np.sqrt(epn)
        row[L.T_EON] = np.sqrt(eon)
        for r in range(3):
            row[L.T_XR + r] = vd[r] + gain * row[L.T_EP + r]
            row[L.T_XR + 3 + r] = wd[r] + gain * e[r]
            for j in range(n):
                row[L.T_J + r * n + j] = Jl[r, j]
                row[L.T_J + (3 + r) * n + j] = Ja[r, j]
        if kind != L.K_ORI:
            for r in range(3):
                w = row[L.T_W + r]
                if w != 0.0:
                    _add_row(A, b, Jl[r], w, row[L.T_XR + r])
        if kind != L.K_POS:
            for r in range(3):
                w = row[L.T_W + 3 + r]
                if w != 0.0:
                    _add_row(A, b, Ja[r], w, row[L.T_XR + 3 + r])


@nb.njit(cache=True)
def table_residual(tab, x, res):
    """res[lev] += sum of w (J_r x - x_r)^2 over the rows of every task of ``tab`` at the
    joint rates ``x`` (rad/s), from what :func:`table_rows` stored."""
    n = x.shape[0]
    for ti in range(tab.shape[0]):
        row = tab[ti]
        kind = int(row[L.T_KIND])
        lev = int(row[L.T_LEV])
        if kind == L.K_JOINT:
            qr = L.T_J + 6 * n
            for i in range(n):
                w = row[qr + n + i]
                if w != 0.0:
                    d = x[i] - row[L.T_GAIN] * row[L.T_J + i]
                    res[lev] += w * d * d
            continue
        for r in range(6):
            w = row[L.T_W + r]
            if w == 0.0 or (kind == L.K_POS and r >= 3) or (kind == L.K_ORI and r < 3):
                continue
            d = -row[L.T_XR + r]
            for j in range(n):
                d += row[L.T_J + r * n + j] * x[j]
            res[lev] += w * d * d
