"""Stage: the main task (position and orientation tracking), eqs. (3.3.3)-(3.3.11).

e_P = p_d - p_e,  x_r,P = v_d + K_pP e_P           (3.3.4, 3.3.10)
e_O = k sin(phi)  (or k phi),  x_r,O = w_d + K_pO e_O  (3.3.6, 3.3.11)
A = J^T W J,  b = J^T W x_r   (W diagonal; the rows of a task that is off are skipped)
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .. import layout as L
from ..pose import desired_into, orientation_error_into
from ..views import view2


@nb.njit(cache=True)
def pose_rows(F, J, path, t, prm, A, b, A2, b2, diag, vd, wd, xr, eo):
    """Reset A (n, n) and b (n,) to the main task's J^T W J and J^T W x_r at time t (s);
    write the desired pose and the errors (m, rad) into ``diag``. The orientation rows go
    to ``A2``, ``b2`` (the same arrays as A, b when both tasks share a priority level)."""
    n = J.shape[1]
    pd = diag[L.D_PD : L.D_PD + 3]
    Rd = view2(diag[L.D_RD : L.D_RD + 9], 3, 3)
    desired_into(path, t, pd, Rd, vd, wd)
    orientation_error_into(F[n, :3, :3], Rd, int(prm[L.P_EFORM]), eo)
    kp = prm[L.P_KP]
    ko = prm[L.P_KO]
    epn = 0.0
    eon = 0.0
    for i in range(3):
        ep = pd[i] - F[n, i, 3]
        diag[L.D_EP + i] = ep
        diag[L.D_EO + i] = eo[i]
        diag[L.D_P + i] = F[n, i, 3]
        epn += ep * ep
        eon += eo[i] * eo[i]
        xr[i] = vd[i] + kp * ep
        xr[3 + i] = wd[i] + ko * eo[i]
    diag[L.D_EPN] = np.sqrt(epn)
    diag[L.D_EON] = np.sqrt(eon)
    for i in range(n):
        b[i] = 0.0
        b2[i] = 0.0
        for j in range(n):
            A[i, j] = 0.0
            A2[i, j] = 0.0
    row0 = 0 if prm[L.P_POSON] > 0.0 else 3
    row1 = 6 if prm[L.P_ORION] > 0.0 else 3
    for k in range(row0, row1):
        w = prm[L.P_WP + k]  # P_WO follows P_WP: indices 0..5
        if w == 0.0:
            continue
        Ak = A if k < 3 else A2
        bk = b if k < 3 else b2
        for i in range(n):
            wi = w * J[k, i]
            bk[i] += wi * xr[k]
            for j in range(i, n):
                Ak[i, j] += wi * J[k, j]
    for i in range(n):
        for j in range(i):
            A[i, j] = A[j, i]
            A2[i, j] = A2[j, i]
