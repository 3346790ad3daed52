"""Index layout shared by the compiled control step and the Python that feeds it.

Everything a step needs travels in a few flat float64 arrays (few arguments keep
numba's dispatch cheap): ``prm`` (task and solver parameters), ``ws`` (scratch),
``out`` (joint rates, diagnostics, active constraints). This module only names the
indices; :mod:`redundancy.controller` fills the arrays.
"""

from __future__ import annotations

import numba as nb

# --- prm: scalars, then blocks of n
P_WP = 0  # 3 diagonal position weights (1/m^2 scaled so that J^T W J is in rad^-2... see docs)
P_WO = 3  # 3 diagonal orientation weights
P_KP = 6  # position gain K_pP (1/s)
P_KO = 7  # orientation gain K_pO (1/s)
P_EFORM = 8  # orientation error form (0: k sin(phi), 1: k phi)
P_DMODE = 9  # damping: 0 fixed, 1 variable (SVD), 2 variable (Gerschgorin bound)
P_DGAIN = 10  # variable damping gain c: w = c / sigma_min
P_DMIN = 11  # variable damping floor
P_DMAX = 12  # variable damping ceiling
P_LCHAR = 13  # characteristic length (m)
P_COND = 14  # 1: compute condition numbers every step
P_OMODE = 15  # obstacle weight: 0 fixed, 1 scheduled with depth into the SOI
P_OW = 16  # obstacle weight W_c (1/m^2)
P_OK = 17  # obstacle gain (1/s)
P_SON = 18  # self-collision avoidance on
P_SMARGIN = 19  # self-collision influence distance (m)
P_SW = 20  # self-collision weight (1/m^2)
P_SK = 21  # self-collision gain (1/s)
P_SMODE = 22  # self weight: 0 fixed, 1 scheduled
P_JK = 23  # joint-limit gain (1/s)
P_OON = 24  # obstacle avoidance on
P_POSON = 25  # position task on
P_ORION = 26  # orientation task on
P_DEXACT = 27  # distances below this (m) are reported exactly; above, as a lower bound
P_VLIM = 28  # 1: scale q_dot down uniformly to respect the joint speed limits (WDLS only)
# --- hard limits (solver "qp", :mod:`redundancy.limits`)
P_SOLVER = 29  # 0: WDLS (the book, eq. 3.3.7), 1: QP with the hard limits below
P_DT = 30  # control period (s) the position and acceleration limits look ahead by
P_LQON = 31  # joint position limit on
P_LQFORM = 32  # 0: q + dt q_dot within the limits (times a gain), 1: velocity damper
P_LQGAIN = 33  # step form: fraction (0, 1] of the distance to the limit per step; damper: xi 1/s
P_LQZONE = 34  # damper form: influence zone (rad or m) inside the limits
P_LVON = 35  # joint speed limit on
P_LAON = 36  # joint acceleration limit on
P_LOON = 37  # obstacle collision limit on
P_LODS = 38  # obstacle limit: safety distance d_s (m)
P_LODI = 39  # obstacle limit: influence distance d_i (m)
P_LOXI = 40  # obstacle limit: damper speed xi (m/s)
P_LSON = 41  # self-collision limit on
P_LSDS = 42
P_LSDI = 43
P_LSXI = 44
P_RHO = 45  # unused (was the slack weight; the relaxation is lexicographic since issue 24)
P_QPITER = 46  # QP iteration cap
P_LOCORR = 47  # obstacle limit: 1 corrects each row by the last step's prediction error
P_LSCORR = 48  # self-collision limit: the same
# --- priorities (:mod:`redundancy.compiled.stages.hierarchy`): the level of each book task
P_LEVP = 50  # position task of the path (main task)
P_LEVO = 51  # orientation task of the path
P_LEVJ = 52  # joint-limit task (soft)
P_LEVOB = 53  # obstacle task (soft)
P_LEVS = 54  # self-collision task (soft)
P_NULLTOL = 55  # a direction is free for the lower levels below this fraction of the largest
P_SCALARS = 58
# blocks of n after the scalars
B_WV, B_JLO, B_JHI, B_JBETA, B_JW, B_VMAX = 0, 1, 2, 3, 4, 5
B_LQLO, B_LQHI, B_LQMARGIN, B_AMAX, B_JTYPE = 6, 7, 8, 9, 10
N_BLOCKS = 11

# --- obstacle rows: real primitive, SOI primitive, velocity, enabled
O_REAL, O_SOI, O_VEL, O_ON = 0, 8, 16, 19
OBST = 20

# --- out: qd (n) | diag (DIAG) | crit (cmax, CRIT)
D_STATUS = 0  # 0 ok, 1 A not positive definite, 2 non-finite result, 3 non-finite q
D_EP = 1  # position error (3), m
D_EO = 4  # orientation error (3), rad
D_EPN = 7
D_EON = 8
D_COND = 9  # condition number of [J_P; J_O] (SI units)
D_CONDS = 10  # same with J_P divided by the characteristic length (SVD damping only)
D_WV = 11  # largest diagonal entry of W_v
D_DOBS = 12  # smallest arm-obstacle distance to the obstacle itself (m), see P_DEXACT
D_DSELF = 13  # smallest self distance among the checked pairs (m), see P_DEXACT
D_NACT = 14
D_QDN = 15  # 2-norm of q_dot (rad/s)
D_PD = 16  # desired position (3)
D_RD = 19  # desired rotation (9, row-major)
D_P = 28  # actual position (3)
D_SMIN = 31  # sigma_min of the scaled main-task Jacobian (when computed)
D_NJL = 32
D_NOB = 33
D_NSE = 34
D_PEN = 35  # 1 when the arm penetrates an obstacle or itself this step
D_VSCALE = 36  # max_i |q_dot_i| / v_max_i before scaling (when speed limits are on)
D_RELAX = 37  # QP: largest relaxation of a hard limit (m/s for collision rows, rad/s joints)
D_NLIM = 38  # QP: hard limits active at the solution
D_NROWS = 39  # QP: collision-limit rows built this step
D_QP = 40  # QP: 0 solved with every limit, 1 relaxed, 2 iteration cap (last iterate)
D_QPIT = 41  # QP: iterations
D_NLEV = 42  # priority levels of the step
D_LSOLVED = 43  # levels solved: the first one, plus each lower one that had freedom left
D_RES = 44  # per level (MAXLEV): weighted rate residual |W^1/2 (J q_dot - x_r)| of its pose,
#             frame, posture and joint rows (the soft collision and joint-limit rows are not
#             counted: they have their own diagnostics)
MAXLEV = 4
DIAG = D_RES + MAXLEV
# crit rows: kind, i, j, h, weight, pa(3), pb(3); joint rows: kind, joint, -1, depth, w, q_i
C_JL, C_OBST, C_SELF = 0, 1, 2
CRIT = 11
# lim rows (QP): kind (C_JL / C_OBST / C_SELF), i, j, value (q_i rad or d m), lower, upper
# bound of the row (rad/s; m/s for d_dot), relaxation (same unit), multiplier
LIM = 8


@nb.njit(cache=True)
def crit_capacity(n, m, o, k):
    """Most constraints one step can activate: joints, body-obstacle pairs, self pairs."""
    return n + m * o + k


@nb.njit(cache=True)
def row_capacity(m, o, k):
    """Most collision-limit rows one step can build: body-obstacle pairs and self pairs."""
    return m * o + k


# cached exact distances: valid flag, d, pa(3), pb(3), n(3)
DREC = 11


@nb.njit(cache=True)
def state_size(m, o, k):
    """Floats at the end of the scratch that persist from one step to the next (QP mode):
    a valid flag, the time the prediction is for (s), the predicted distance (m) of each
    body-obstacle and self pair (NaN: no damper row), then per damper row of the step its
    pair slot and feed-forward u^T v (m/s)."""
    return 2 + 3 * row_capacity(m, o, k)


@nb.njit(cache=True)
def ws_size(n, m, o, k):
    """Scratch floats a step needs for n joints, m bodies, o obstacles and k self pairs (the
    views that :func:`redundancy.compiled.step.views` cuts from it, in order, plus 8 spare)."""
    frames = 16 * (n + 1) + 16  # F, M
    jac = 6 * n + 3 * n + 3 * n  # J, Z, O
    solve = n * n + 3 * n  # A, b, r, x
    eig = 36 + 6 + 18  # S, ev, etmp
    rates = 10 + 24 + 6 * n  # dres, vd/wd/xr/eo, spare rows
    dist = DREC * (m * o + k)  # exact distances shared by the tasks and the limits
    r = row_capacity(m, o, k)
    qp = 2 * n + n + r * n + 2 * r  # box lo/hi, g, C, row lo/hi
    qp += n + r  # the QP's multipliers
    qp += relaxed_size(n, r)
    return frames + jac + solve + eig + rates + 8 * m + k + dist + qp + 8 + state_size(m, o, k)


@nb.njit(cache=True)
def relaxed_size(n, r):
    """Scratch floats of the relaxed QP (q_dot and one slack per collision row), the last
    part of ``ws_size`` before the state: H, g, lbx, ubx, C, lo, up, its multipliers and x.
    Dense in n + r variables; WDLS mode leaves it out (:class:`redundancy.Controller`)."""
    nv = n + r
    return nv * nv + 3 * nv + r * nv + 2 * r + (nv + r) + nv


@nb.njit(cache=True)
def out_size(n, m, o, k):
    """Length of the ``out`` array: q_dot, diagnostics, active tasks, limit rows."""
    return n + DIAG + CRIT * crit_capacity(n, m, o, k) + LIM * (n + row_capacity(m, o, k))


# --- the task table: one row per task outside the book's main task (kinds below)
K_POS, K_ORI, K_FRAME, K_JOINT, K_REL = 1, 2, 3, 4, 5
T_KIND = 0
T_LEV = 1  # priority level
T_LINK = 2  # frame index k: the task's frame is F[k] @ offset
T_LINKB = 3  # relative task: frame b's index
T_GAIN = 4  # K (1/s)
T_MODE = 5  # 0: a fixed target (T_TGT), 1: a path (segments T_SEG0 .. + T_NSEG of ``path``)
T_SEG0 = 6
T_NSEG = 7
T_FORM = 8  # orientation error form
T_W = 9  # six row weights (1/m^2, 1/rad^2)
T_OFF = 15  # offset on the link, 4x4 row-major
T_OFFB = 31  # relative task: offset on link b
T_TGT = 47  # target pose (4x4; relative task: a's pose in b)
T_EP = 63  # out: position error (3), m
T_EO = 66  # out: orientation error (3), rad
T_EPN = 69
T_EON = 70
T_XR = 71  # out: the six reference rates x_r (m/s, rad/s)
T_J = 77  # out: the six Jacobian rows (6, n) (joint tasks: their error q_ref - q (n)); then,
#            for joint tasks, the reference (n) and the per-joint weights (n) at T_J + 6 n


@nb.njit(cache=True)
def task_width(n):
    """Floats of one task-table row for n joints."""
    return T_J + 8 * n


@nb.njit(cache=True)
def levels_size(n, r):
    """Scratch floats of the priority levels for n joints and r collision rows: A, b of
    every level, their accumulated range, eigenvectors, the null-space basis, the reduced
    QP and its rows, the task table's frame Jacobians and 4x4s."""
    lv = MAXLEV * (n * n + n)
    eig = 3 * n * n + 2 * n  # S, its copy, N; w, Ax
    red = n * n + 2 * n + (n + r) * n + 2 * (n + r) + (2 * n + r) + n  # H, g, z, C, lo/hi, lam, Cx
    tab = 12 * n + 56 + n  # J rows, two 4x4, small vectors; W_v's diagonal
    return lv + eig + red + tab + 8
