"""The real-time :class:`Controller`: every task of the book in one compiled call.

``Controller(robot, tasks, damping)`` reads its parameters from the same task objects the
numpy solver (:func:`redundancy.solver.solve`) uses, packs them into a few flat arrays once,
and then ``step(q, t)`` runs :func:`redundancy.compiled.step.step`: kinematics, desired pose,
errors, damping, the task table (every other frame, posture, joint and relative task),
joint-limit, obstacle and self-collision rows, the Cholesky solve or the QP, and the lower
priority levels, writing into buffers it owns. Nothing is allocated per step; the returned
``q_dot`` and the diagnostics are views that the next step overwrites.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validate import as_array, as_index, as_scalar
from .compiled import layout as L
from .compiled import warmup as _warmup
from .compiled.motion import MOT
from .compiled.motion import move_all as _move_all
from .compiled.step import (
    I_AXES,
    I_BODIES,
    I_HWS,
    I_K,
    I_LEN,
    I_M,
    I_N,
    I_NLEV,
    I_NT,
    I_O,
    I_OBST,
    I_OUT,
    I_P,
    I_PAIRS,
    I_PATH,
    I_PRM,
    I_QPF,
    I_QPFN,
    I_QPI,
    I_S,
    I_SALL,
    I_TAB,
    I_WS,
    I_WSN,
    qp_sizes,
)
from .compiled.step import move_obstacle as _move_obstacle
from .compiled.step import step as _step_kernel
from .damping import FixedDamping, VariableDamping
from .exceptions import DivergenceError, InputError, UnreachableError
from .geometry import Primitive, from_packed
from .limits import (
    JointAccelerationLimit,
    JointPositionLimit,
    JointVelocityLimit,
    ObstacleLimit,
    SelfCollisionLimit,
    default_limits,
)
from .path import Path
from .resources import check_workspace
from .robot import Robot
from .tasks import (
    JointLimitTask,
    ObstacleTask,
    OrientationTask,
    PositionTask,
    SelfCollisionTask,
)
from .tasks.frame import FrameTarget, FrameTask
from .tasks.obstacles import motion_table, obstacle_rows
from .tasks.orientation import FORMS
from .tasks.position import gain_at_period
from .tasks.posture import JointTask, PostureTask
from .tasks.relative import RelativeFrameTask
from .tasks.table import pack_task, write_target

_F64 = np.dtype(np.float64)
_BIG = float(np.finfo(float).max)
_STATUS = {
    1: "the system matrix A is not positive definite (no damping and a rank-deficient task)",
    2: "the joint rates are not finite",
    3: "q holds a NaN or inf",
    5: "t is NaN or inf",
}
SOLVERS = ("wdls", "qp")
_LIMIT_TYPES = (
    JointPositionLimit,
    JointVelocityLimit,
    JointAccelerationLimit,
    ObstacleLimit,
    SelfCollisionLimit,
)


@dataclass(frozen=True)
class Constraint:
    """An active additional task after a step: ``kind`` ('joint', 'obstacle', 'self'),
    indices ``i``, ``j`` (joint; body and obstacle; body and body), distance or depth
    ``h`` (m or rad), weight ``w``, critical points ``pa``, ``pb`` (m)."""

    kind: str
    i: int
    j: int
    h: float
    w: float
    pa: np.ndarray
    pb: np.ndarray


class Controller:
    """Weighted damped least-squares configuration control, compiled.

    Args:
        robot: the arm.
        tasks: any number of PositionTask, OrientationTask, FrameTask, PostureTask,
            JointTask and RelativeFrameTask, on any frame (``link=``, ``offset=``), and at
            most one each of JointLimitTask, ObstacleTask, SelfCollisionTask. The first
            position and orientation task that follow a Path on the end effector are the
            book's main task (the step's pose stage); every other one runs from the step's
            task table (no new kernel). Each task's ``priority`` (0 first, at most 4 levels)
            is a level of a strict hierarchy: a lower level acts only in the freedom the
            levels above leave (``residuals``, ``levels_solved``; docs/design.md "Task stack
            and priorities"). With more than one level, ``speed_limits`` is refused.
        damping: FixedDamping or VariableDamping.
        diagnostics: compute the condition number and the smallest self distance in every
            step (about 2-3 us of a 5-7 us step). Off by default: ``value("cond")`` and
            ``value("dmin_self")`` then compute them on demand from the last step's
            kinematics; :func:`redundancy.simulate` turns them on, since it logs them.
        exact_below: the reported smallest obstacle and self distances are exact below this
            distance (m); above it they are the capsule lower bound (exact for spheres and
            capsules, within the end-cap difference for flat cylinders), which spares the
            exact cylinder queries of pairs far from contact. Avoidance is always exact.
        speed_limits: (WDLS) scale q_dot down uniformly (direction kept) whenever a joint
            would exceed its speed limit ``robot.velocity`` (rad/s); off by default (the
            book's scheme has no speed limits).
        solver: "wdls" (the book: q_dot = A^-1 b, eq. 3.3.7) or "qp": the same objective
            1/2 q_dot^T A q_dot - b^T q_dot under hard ``limits``
            (:mod:`redundancy.limits`), relaxed by the least amount and reported
            (``value("relaxed")``) only when they cannot all hold. An ObstacleTask,
            SelfCollisionTask or JointLimitTask given no weight is weighed 0 where its hard
            limit is among the limits (:func:`redundancy.solver.qp_tasks`); a weight given
            is kept.
        limits: the hard limits of the "qp" solver, at most one of each kind; None takes
            :func:`redundancy.limits.default_limits` (joint position and speed limits,
            collision limits for the obstacles and the self pairs).
        dt: the control period (s) the position and acceleration limits look ahead by; it
            also sets the defaults that depend on it: K = min(100, 1/dt) 1/s for a pose
            task given no gain, and a lower speed for a damper given none when dt is long
            (:mod:`redundancy.limits.damper`). Changing ``ctrl.dt`` updates both.
    """

    def __init__(
        self,
        robot: Robot,
        tasks,
        damping=None,
        *,
        diagnostics: bool = False,
        exact_below: float = 0.1,
        speed_limits: bool = False,
        solver: str = "wdls",
        limits=None,
        dt: float = 0.01,
    ):
        if not isinstance(robot, Robot):
            raise InputError(f"robot must be a redundancy.Robot, got {type(robot).__name__}")
        if isinstance(tasks, str) or not hasattr(tasks, "__iter__"):
            raise InputError(f"tasks must be a list of tasks, got {type(tasks).__name__}")
        self.robot = robot
        self.tasks = list(tasks)
        self.damping = FixedDamping(1.0) if damping is None else damping
        n = robot.n
        kinds: dict[type, object] = {}
        table: list = []  # every task outside the book's main task and its three others
        pos = ori = None
        for task in self.tasks:
            if not isinstance(task, _TASK_TYPES):
                raise InputError(f"the compiled controller cannot run {type(task).__name__}")
            if isinstance(task, JointLimitTask | ObstacleTask | SelfCollisionTask):
                if type(task) in kinds:
                    raise InputError(f"at most one {type(task).__name__} per controller")
                kinds[type(task)] = task
            elif isinstance(task, PositionTask) and pos is None and _on_path_tip(task, robot):
                pos = task
            elif isinstance(task, OrientationTask) and ori is None and _on_path_tip(task, robot):
                ori = task
            else:
                table.append(task)
        if pos is not None and ori is not None and pos.path is not ori.path:
            table.append(ori)  # a second path: the orientation runs from the table
            ori = None
        jl, ob, sc = (
            kinds.get(JointLimitTask),
            kinds.get(ObstacleTask),
            kinds.get(SelfCollisionTask),
        )
        for task in (pos, ori):
            if task is not None:
                _check_reach(robot, task.path)
        self._table_tasks = table
        # priorities: the distinct levels given, in order, become levels 0 .. nlev - 1
        given = sorted({int(getattr(t, "priority", 0)) for t in self.tasks} or {0})
        self._levels = {p: i for i, p in enumerate(given)}
        self.n_levels = len(given)
        if self.n_levels > 1 and speed_limits:
            raise InputError(
                "speed_limits: WDLS's uniform scaling takes one priority level; "
                "with priorities use solver='qp' and a JointVelocityLimit"
            )
        self.obstacle_task = ob
        self.path = (
            (pos or ori).path
            if (pos or ori)
            else Path.hold(robot.fk(robot.home)[:3, 3], robot.fk(robot.home)[:3, :3])
        )
        prm = np.zeros(L.P_SCALARS + L.N_BLOCKS * n)
        blk = prm[L.P_SCALARS :].reshape(L.N_BLOCKS, n)
        self._pose_tasks = (pos, ori)
        lev = self._levels
        prm[L.P_NULLTOL] = 1e-9
        for slot, task in ((L.P_LEVP, pos), (L.P_LEVO, ori), (L.P_LEVJ, jl), (L.P_LEVOB, ob),
                           (L.P_LEVS, sc)):  # fmt: skip
            prm[slot] = lev[task.priority] if task is not None else 0
        if pos is not None:
            prm[L.P_POSON] = 1.0
            prm[L.P_WP : L.P_WP + 3] = pos.weight
            prm[L.P_KP] = pos.gain
        if ori is not None:
            prm[L.P_ORION] = 1.0
            prm[L.P_WO : L.P_WO + 3] = ori.weight
            prm[L.P_KO] = ori.gain
            prm[L.P_EFORM] = FORMS[ori.form]
        d = self.damping
        prm[L.P_LCHAR] = robot.characteristic_length
        if isinstance(d, FixedDamping):
            prm[L.P_DMODE] = 0
            if d.value.ndim > 1 or d.value.size not in (1, n):
                raise InputError(f"damping value must be a scalar or have shape ({n},)")
            blk[L.B_WV] = np.broadcast_to(d.value, (n,))
        elif isinstance(d, VariableDamping):
            prm[L.P_DMODE] = 1 if d.bound == "svd" else 2
            prm[L.P_DGAIN], prm[L.P_DMIN], prm[L.P_DMAX] = d.gain, d.minimum, d.maximum
            if d.length is not None:
                prm[L.P_LCHAR] = d.length
        else:
            raise InputError(f"unknown damping {type(d).__name__}")
        prm[L.P_COND] = 1.0 if diagnostics else 0.0
        prm[L.P_DEXACT] = as_scalar(exact_below, "exact_below", minimum=0.0)
        if speed_limits:
            if np.any(robot.velocity <= 0):
                raise InputError("speed_limits needs velocity limits > 0 on every joint")
            prm[L.P_VLIM] = 1.0
            blk[L.B_VMAX] = robot.velocity
        if jl is not None:
            if jl.lower.size != n:
                raise InputError(f"joint limits have {jl.lower.size} joints, the robot {n}")
            blk[L.B_JLO], blk[L.B_JHI] = jl.lower, jl.upper
            blk[L.B_JBETA], blk[L.B_JW] = jl.buffer, jl.weight
            prm[L.P_JK] = jl.gain
        if ob is not None:
            prm[L.P_OON] = 1.0
            prm[L.P_OW], prm[L.P_OK] = ob.weight, ob.gain
            prm[L.P_OMODE] = 1 if ob.schedule == "smooth" else 0
        if sc is not None:
            prm[L.P_SON] = 1.0
            prm[L.P_SMARGIN], prm[L.P_SW], prm[L.P_SK] = sc.margin, sc.weight, sc.gain
            prm[L.P_SMODE] = 1 if sc.schedule == "smooth" else 0
        blk[L.B_JTYPE] = robot.jtype
        if solver not in SOLVERS:
            raise InputError(f"solver must be one of {SOLVERS}, got {solver!r}")
        self.solver = solver
        prm[L.P_SOLVER] = 1.0 if solver == "qp" else 0.0
        prm[L.P_DT] = as_scalar(dt, "dt", positive=True)
        self._resolve_gains(prm)
        if solver == "wdls" and limits:
            raise InputError("limits need solver='qp' (WDLS keeps every limit a weighted task)")
        if solver == "qp":
            if speed_limits:
                raise InputError(
                    "speed_limits is WDLS's uniform scaling; with solver='qp' "
                    "use a JointVelocityLimit"
                )
            if limits is None:
                limits = default_limits(robot, bool(ob is not None and ob.obstacles))
            obstacles = self._pack_limits(prm, blk, limits, ob)
            # a collision task given no weight is off where its hard damper is on (qp_tasks)
            if ob is not None and not ob.weight_given and prm[L.P_LOON] > 0.0:
                prm[L.P_OW] = 0.0
            if sc is not None and not sc.weight_given and prm[L.P_LSON] > 0.0:
                prm[L.P_SW] = 0.0
            if jl is not None and not jl.weight_given and prm[L.P_LQON] > 0.0:
                blk[L.B_JW] = 0.0
            if ob is None and obstacles:
                self.obstacle_task = ObstacleTask(obstacles, weight=0.0)
                ob = self.obstacle_task
        self.limits = list(limits or [])
        obstacles = ob.obstacles if ob is not None else []
        self._prm0 = prm
        self._pairs0 = np.ascontiguousarray(robot.self_pairs, dtype=np.int64).reshape(-1, 2)
        obst = obstacle_rows(obstacles, 0.0) if obstacles else np.zeros((0, L.OBST))
        # scripted motions, compiled (None when an obstacle moves by a user's own motion)
        self._motions = (
            motion_table(obstacles) if obstacles else (np.zeros((0, MOT)), np.zeros((1, 4)))
        )
        self._tmp = np.zeros(8)
        self._tab0, self._segs = self._task_table()
        self._pack(self.path.segments, obst)
        self._bind()
        # the compiled step, or None while a first run's kernels run interpreted (warmup)
        self._kern = _step_kernel if _warmup.kernel("step", "step")[1] else None
        if _warmup.announce():  # a cold cache: compile now, visibly, not in the first step
            self._compile_now()

    def _task_table(self) -> tuple[np.ndarray, list]:
        """The packed task table and the path segments of its tasks (after the main path's)."""
        n = self.robot.n
        rows, segs = [], []
        seg0 = self.path.segments.shape[0]
        dt = float(self._prm0[L.P_DT])
        for task in self._table_tasks:
            row, sg = pack_task(task, self.robot, self._levels[task.priority], seg0, dt)
            rows.append(row)
            segs += sg
            seg0 += sum(x.shape[0] for x in sg)
        width = int(L.task_width(n))
        return (np.array(rows) if rows else np.zeros((0, width))), segs

    def _bind(self) -> None:
        """Let ``task.set_target`` reach this controller's packed rows between steps."""
        for k, task in enumerate(self._table_tasks):
            if hasattr(task, "_bindings"):
                task._bindings.add(self, "_retarget", k)
        for task in self._pose_tasks:
            if task is not None:
                task._bindings.add(self, "_hold_main", None)

    def _retarget(self, k: int, task) -> None:
        """A table task given a new target: write it into its packed row."""
        write_target(self.tab[k], task)

    def _hold_main(self, _key, task) -> None:
        """A main-path task given a target: every segment of the main path holds it (no
        allocation; the other sub-task keeps following its own part of the path)."""
        from .compiled.pose import SEG_K, SEG_P0, SEG_P1, SEG_PHI, SEG_R0

        seg = self.segments
        if isinstance(task, PositionTask):
            seg[:, SEG_P0 : SEG_P0 + 3] = task._p
            seg[:, SEG_P1 : SEG_P1 + 3] = task._p
        else:
            seg[:, SEG_R0 : SEG_R0 + 9] = task._R.ravel()
            seg[:, SEG_K : SEG_K + 3] = (0.0, 0.0, 1.0)
            seg[:, SEG_PHI] = 0.0

    def _compile_now(self) -> None:
        """Compile (or load) the step kernel with a throw-away copy of the buffers."""
        _warmup.compile_leaves()  # with the child compiling the distance kernel, if any
        buf, idx = self._buf.copy(), self._idx.copy()
        _step_kernel(buf, idx, np.array(self.robot.home, dtype=float), 0.0)  # writable, as in step
        if self._motions is not None:  # update_obstacles' kernel, on a copy
            obst = self.obst.copy()
            _warmup.call("motion", "move_all", obst, *self._motions, 0.0, self._tmp.copy())
        _warmup.compiled_step()
        _warmup.done()

    def _pack(self, segments: np.ndarray, obst: np.ndarray) -> None:
        """Lay every array of the step into one float buffer and one int index (see
        :func:`redundancy.compiled.step.step`); the attributes below are views into it."""
        robot = self.robot
        n, m = robot.n, robot.bodies.shape[0]
        o, k = obst.shape[0], self._pairs0.shape[0]
        tab = getattr(self, "tab", self._tab0).copy()
        rcap = int(L.row_capacity(m, o, k))
        segs_all = np.vstack([segments] + self._segs) if self._segs else segments
        # WDLS never calls the QP: its scratch, dense in n + rows variables, would make
        # memory grow with (bodies x obstacles)^2 for nothing
        qp = self.solver == "qp"
        nqf, nqi = (int(v) for v in qp_sizes(n, m, o, k)) if qp else (0, n)
        nws = int(L.ws_size(n, m, o, k)) - (0 if qp else int(L.relaxed_size(n, rcap)))
        parts = [  # an array to copy in, or the length of a scratch left zero
            ("P", robot.P),
            ("axes", robot.axes),
            ("bodies", robot.bodies),
            ("segments_all", segs_all),
            ("obst", obst),
            ("prm", getattr(self, "prm", self._prm0).copy()),
            ("ws", nws),
            ("out", int(L.out_size(n, m, o, k))),
            ("qpf", nqf),
            ("tab", tab),
            ("hws", int(L.levels_size(n, rcap))),
        ]
        sizes = [a if isinstance(a, int) else np.asarray(a).size for _, a in parts]
        offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        check_workspace(8 * (int(offsets[-1]) + I_LEN + 2 * k + nqi), m, o, k, self.solver)
        buf = np.zeros(int(offsets[-1]))
        idx = np.zeros(I_LEN + 2 * k + nqi, dtype=np.int64)
        idx[[I_N, I_M, I_O, I_K, I_S]] = n, m, o, k, segments.shape[0]
        idx[[I_NT, I_NLEV, I_SALL]] = len(tab), self.n_levels, segs_all.shape[0]
        slots = (I_P, I_AXES, I_BODIES, I_PATH, I_OBST, I_PRM, I_WS, I_OUT, I_QPF, I_TAB, I_HWS)
        for j, slot in enumerate(slots):
            idx[slot] = offsets[j]
        idx[I_QPFN], idx[I_WSN] = nqf, nws
        idx[I_PAIRS] = I_LEN
        idx[I_LEN : I_LEN + 2 * k] = self._pairs0.ravel()
        idx[I_QPI] = I_LEN + 2 * k
        for (name, a), off, size in zip(parts, offsets[:-1], sizes, strict=True):
            shape = (a,) if isinstance(a, int) else np.shape(a)
            view = buf[off : off + size].reshape(shape)
            if not isinstance(a, int):
                view[...] = a
            setattr(self, name, view)
        self._buf, self._idx = buf, idx
        self.segments = self.segments_all[: segments.shape[0]]
        self.pairs = self._pairs0
        self.qd = self.out[:n]
        self.diag = self.out[n : n + L.DIAG]
        cmax = int(L.crit_capacity(n, m, o, k))
        self.crit = self.out[n + L.DIAG : n + L.DIAG + L.CRIT * cmax].reshape(-1, L.CRIT)
        self.lim = self.out[n + L.DIAG + L.CRIT * cmax :].reshape(-1, L.LIM)
        self._qbuf = np.zeros(n)
        self._state = self.ws[self.ws.shape[0] - int(L.state_size(m, o, k)) :]

    def _pack_limits(self, prm, blk, limits, ob) -> list:
        """Write the hard limits into the parameters; returns the obstacles they name."""
        if isinstance(limits, str) or not hasattr(limits, "__iter__"):
            raise InputError(f"limits must be a list of limits, got {type(limits).__name__}")
        robot = self.robot
        seen: set[type] = set()
        obstacles: list = []
        prm[L.P_QPITER] = 200
        for lim in limits:
            if not isinstance(lim, _LIMIT_TYPES):
                raise InputError(f"unknown limit {type(lim).__name__}")
            if type(lim) in seen:
                raise InputError(f"at most one {type(lim).__name__} per controller")
            seen.add(type(lim))
            if isinstance(lim, JointPositionLimit):
                lo, hi, mg = lim.resolve(robot)
                prm[L.P_LQON] = 1.0
                prm[L.P_LQFORM] = 1.0 if lim.form == "damper" else 0.0
                prm[L.P_LQGAIN], prm[L.P_LQZONE] = lim.gain, lim.zone
                blk[L.B_LQLO], blk[L.B_LQHI], blk[L.B_LQMARGIN] = lo, hi, mg
            elif isinstance(lim, JointVelocityLimit):
                prm[L.P_LVON] = 1.0
                blk[L.B_VMAX] = lim.resolve(robot)
            elif isinstance(lim, JointAccelerationLimit):
                prm[L.P_LAON] = 1.0
                blk[L.B_AMAX] = lim.resolve(robot)
            elif isinstance(lim, ObstacleLimit):
                lim = lim.at_period(prm[L.P_DT])
                lim.check_period(prm[L.P_DT])
                prm[L.P_LOON] = 1.0
                prm[L.P_LODS], prm[L.P_LODI], prm[L.P_LOXI] = lim.safety, lim.influence, lim.speed
                prm[L.P_LOCORR] = 1.0 if lim.correct else 0.0
                if lim.obstacles is not None:
                    if ob is not None and list(lim.obstacles) != list(ob.obstacles):
                        raise InputError(
                            "ObstacleLimit.obstacles: the controller has one set of obstacles, "
                            "its ObstacleTask's; leave obstacles=None"
                        )
                    obstacles = list(lim.obstacles)
            elif isinstance(lim, SelfCollisionLimit):
                lim = lim.at_period(prm[L.P_DT])
                lim.check_period(prm[L.P_DT])
                if robot.self_pairs.shape[0] == 0:
                    raise InputError("SelfCollisionLimit: the robot has no self pairs")
                prm[L.P_LSON] = 1.0
                prm[L.P_LSDS], prm[L.P_LSDI], prm[L.P_LSXI] = lim.safety, lim.influence, lim.speed
                prm[L.P_LSCORR] = 1.0 if lim.correct else 0.0
        return obstacles

    # ------------------------------------------------------------------ stepping
    def step(self, q: ArrayLike, t: float = 0.0) -> NDArray[np.float64]:
        """Joint rates q_dot (rad/s) at joint angles ``q`` (rad) and time ``t`` (s).

        The result is a view into the controller's buffer, overwritten by the next step.
        Raises :class:`DivergenceError` when the rates cannot be computed.
        """
        if (
            q.__class__ is not np.ndarray
            or q.dtype is not _F64
            or q.ndim != 1
            or not q.flags.c_contiguous
            or not q.flags.writeable
        ):  # one compiled version: copy anything else into a buffer of the kernel's type
            qa = as_array(q, "q", (self.robot.n,))
            np.copyto(self._qbuf, qa)
            q = self._qbuf
        if t.__class__ is not float:
            t = as_scalar(t, "t")
        kern = self._kern
        if kern is None:  # a first run, interpreted until the background compile is done
            kern, compiled = _warmup.kernel("step", "step")
            if compiled:
                self._kern = kern
        status = kern(self._buf, self._idx, q, t)
        if status == 4:
            as_array(q, "q", (self.robot.n,))  # raises the one-line shape error
        if status:
            raise DivergenceError(f"step at t={t:.4f} s: {_STATUS.get(status, status)}")
        return self.qd

    def run_chunk(self, q: np.ndarray, k0: int, m: int, dt: float, dsl, rows, frames, obs, crits):
        """Steps k0 .. k0 + m - 1 of a run in one compiled call (see
        :func:`redundancy.compiled.run.run_chunk`); None when the obstacles move by a motion
        the compiled layer does not know, or on a first run until the background compile
        is done (the steps then go one by one). Used by :func:`redundancy.simulate`."""
        if self._motions is None or "step" in vars(self):  # a motion or a step of one's own
            return None
        if self._kern is None or _warmup.run_pending():  # a first run: step by step
            return None
        from .compiled.run import run_chunk

        mot, wp = self._motions
        return run_chunk(
            self._buf, self._idx, mot, wp, q, k0, m, dt, dsl, rows, frames, obs, crits, self._tmp
        )

    def reset(self) -> None:
        """Forget the last command: the acceleration limit's reference q_dot_prev becomes 0
        (as at start, the arm at rest), and the collision limits' distance predictions go."""
        self.qd[:] = 0.0
        self._state[0] = 0.0

    def predicted_distances(self, t: float) -> np.ndarray | None:
        """The distances (m) the last step predicted for time ``t`` (s), one per pair slot:
        body j and obstacle k at j * o + k, then self pair p at m * o + p; NaN where the
        pair had no damper row. None when the last step was not a solved QP step at
        t - dt (then the next step applies no correction; see ObstacleLimit.correct)."""
        t = as_scalar(t, "t")
        st = self._state
        if st[0] <= 0.0 or abs(t - st[1]) > 1e-6 * self.dt:
            return None
        cap = (st.shape[0] - 2) // 3
        return st[2 : 2 + cap].copy()

    def _resolve_gains(self, prm: np.ndarray) -> None:
        """The pose gains at the period in ``prm`` (tasks.position.gain_at_period)."""
        for task, slot in zip(self._pose_tasks, (L.P_KP, L.P_KO), strict=True):
            if task is not None and not task.gain_given:  # a gain given stays as packed
                prm[slot] = gain_at_period(task, float(prm[L.P_DT]))
        for k, task in enumerate(self._table_tasks if hasattr(self, "tab") else ()):
            if isinstance(task, FrameTarget) and not task.gain_given:
                self.tab[k, L.T_GAIN] = gain_at_period(task, float(prm[L.P_DT]))

    @property
    def dt(self) -> float:
        """The control period (s) the position and acceleration limits look ahead by."""
        return float(self.prm[L.P_DT])

    @dt.setter
    def dt(self, value: float) -> None:
        v = as_scalar(value, "dt", positive=True)
        for lim in self.limits:
            if isinstance(lim, ObstacleLimit | SelfCollisionLimit):
                lim.at_period(v).check_period(v)
        self.prm[L.P_DT] = v
        self._state[0] = 0.0  # a prediction made for the old period no longer applies
        for lim in self.limits:  # a default damper speed follows the period (limits.damper)
            if isinstance(lim, ObstacleLimit):
                self.prm[L.P_LOXI] = lim.at_period(v).speed
            elif isinstance(lim, SelfCollisionLimit):
                self.prm[L.P_LSXI] = lim.at_period(v).speed
        self._resolve_gains(self.prm)

    def limit_rows(self) -> list[LimitRow]:
        """The hard limits of the last QP step: one row per joint, then one per collision
        damper built (pairs closer than their influence distance)."""
        if self.solver != "qp":
            return []
        kinds = {L.C_JL: "joint", L.C_OBST: "obstacle", L.C_SELF: "self"}
        n = self.robot.n
        rows = self.lim[: n + int(self.diag[L.D_NROWS])]
        return [
            LimitRow(kinds[int(r[0])], int(r[1]), int(r[2]), *(float(x) for x in r[3:8]))
            for r in rows
        ]

    def relaxed(self) -> list[LimitRow]:
        """The hard limits the last step had to relax (empty when every limit held)."""
        return [r for r in self.limit_rows() if r.relaxation > 0.0]

    def set_path(self, path: Path) -> None:
        """Replace the desired pose trajectory (the tasks keep their weights)."""
        _check_reach(self.robot, path)
        self.path = path
        self._pack(np.ascontiguousarray(path.segments), self.obst.copy())

    def set_target(self, position: ArrayLike, rotation: ArrayLike) -> None:
        """Hold a fixed pose (m; 3x3 rotation), e.g. for servoing from a planner."""
        self.set_path(Path.hold(position, rotation))

    def set_obstacle(
        self,
        k: int,
        *,
        shape: Primitive | ArrayLike | None = None,
        soi: Primitive | ArrayLike | None = None,
        velocity: ArrayLike | None = None,
        enabled: bool | None = None,
    ) -> None:
        """Update obstacle ``k`` between steps, e.g. from a sensor: its packed world primitive
        ``shape`` (8,) (m), its ``soi`` (8,), ``velocity`` (3,) (m/s), ``enabled``."""
        k = as_index(k, "obstacle index", 0, self.obst.shape[0] - 1)
        row = self.obst[k]
        if shape is not None:
            s = as_array(getattr(shape, "packed", lambda: shape)(), "shape", (8,))
            from_packed(s)  # checks the kind and the radius
            if soi is None:  # keep the same SOI clearance around the moved shape
                soi_new = row[L.O_SOI : L.O_SOI + 8].copy()
                off = s[1:4] - row[L.O_REAL + 1 : L.O_REAL + 4]
                soi_new[1:4] += off
                soi_new[4:7] += off
                row[L.O_SOI : L.O_SOI + 8] = soi_new
            row[L.O_REAL : L.O_REAL + 8] = s
        if soi is not None:
            soi_row = as_array(getattr(soi, "packed", lambda: soi)(), "soi", (8,))
            from_packed(soi_row)  # checks the kind and the radius
            row[L.O_SOI : L.O_SOI + 8] = soi_row
        if velocity is not None:
            row[L.O_VEL : L.O_VEL + 3] = as_array(velocity, "velocity", (3,))
        if enabled is not None:
            row[L.O_ON] = 1.0 if enabled else 0.0

    def move_obstacle(self, k: int, position: ArrayLike, velocity: ArrayLike) -> None:
        """Fast sensor update (about 0.5 us): translate obstacle ``k`` and its SOI so that its
        centre (sphere) or first axis point (capsule, cylinder) is at ``position`` (m), and
        set its ``velocity`` (m/s). Float64 arrays of shape (3,) are used as they are (the fast
        path); anything else is checked and converted first."""
        p, v = position, velocity
        if p.__class__ is not np.ndarray or p.dtype is not _F64 or p.ndim != 1:
            p = as_array(position, "position", (3,))
        if v.__class__ is not np.ndarray or v.dtype is not _F64 or v.ndim != 1:
            v = as_array(velocity, "velocity", (3,))
        if k.__class__ is not int:
            k = as_index(k, "obstacle index", 0, max(self.obst.shape[0] - 1, 0))
        mo = _warmup.kernel("step", "move_obstacle")[0] if _warmup.TWIN else _move_obstacle
        if not mo(self.obst, k, p, v):
            as_array(p, "position", (3,))
            as_array(v, "velocity", (3,))
            raise InputError(f"obstacle index must be in 0..{self.obst.shape[0] - 1}, got {k}")

    def update_obstacles(self, t: float) -> None:
        """Move every obstacle of the ObstacleTask to its scripted state at time t (s)."""
        if self.obstacle_task is not None and self.obst.shape[0]:
            if t.__class__ is not float or not -_BIG < t < _BIG:  # (NaN fails it too)
                t = as_scalar(t, "t")
            if self._motions is not None:
                mv = _warmup.kernel("motion", "move_all")[0] if _warmup.TWIN else _move_all
                mv(self.obst, self._motions[0], self._motions[1], t, self._tmp)
            else:
                self.obst[:] = obstacle_rows(self.obstacle_task.obstacles, t)

    # ------------------------------------------------------------------ diagnostics
    @property
    def frames(self) -> np.ndarray:
        """World frames {1}..{n+1} (n+1, 4, 4) at the last step's q (m): the step's own
        kinematics, a view into its scratch (the first block it writes)."""
        n = self.robot.n
        return self.ws[: 16 * (n + 1)].reshape(n + 1, 4, 4)

    @property
    def position_error(self) -> np.ndarray:
        """e_P (3,) of the last step, m."""
        return self.diag[L.D_EP : L.D_EP + 3]

    @property
    def orientation_error(self) -> np.ndarray:
        """e_O (3,) of the last step, rad."""
        return self.diag[L.D_EO : L.D_EO + 3]

    def value(self, name: str) -> float:
        """A scalar diagnostic of the last step: 'ep_norm', 'eo_norm', 'cond', 'cond_scaled',
        'wv', 'dmin_obstacle', 'dmin_self', 'n_active', 'qd_norm', 'sigma_min', 'penetration',
        and for solver "qp": 'relaxed' (largest relaxation of a hard limit, m/s or rad/s),
        'n_limits' (active hard limits), 'n_limit_rows', 'qp_status' (0 every limit held,
        1 relaxed, 2 iteration cap)."""
        if name not in DIAG_NAMES:
            raise InputError(f"unknown diagnostic {name!r}; choose from {sorted(DIAG_NAMES)}")
        v = float(self.diag[DIAG_NAMES[name]])
        if (
            self.prm[L.P_COND] <= 0.0
            and name in ("cond", "dmin_self")
            and self.diag[L.D_STATUS] == 0
        ):
            v = self._on_demand(name, v)
        return v

    @property
    def diagnostics(self) -> bool:
        """Whether every step computes the condition number and the self distances."""
        return bool(self.prm[L.P_COND] > 0.0)

    @diagnostics.setter
    def diagnostics(self, on: bool) -> None:
        self.prm[L.P_COND] = 1.0 if on else 0.0

    def _on_demand(self, name: str, value: float) -> float:
        """cond / dmin_self of the last step, from its own frames, when the step skipped them."""
        n = self.robot.n
        o = 16 * (n + 1) + 16
        J = self.ws[o : o + 6 * n].reshape(6, n)
        if not np.any(J):
            return value  # no step yet
        if name == "cond":
            s = np.linalg.svd(J, compute_uv=False)
            return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
        if not np.isinf(value):
            return value  # the self-collision task computed it
        from .tasks.base import row_distance

        F = self.frames
        W = np.empty((self.robot.bodies.shape[0], 8))
        for j, b in enumerate(self.robot.bodies):
            T = F[int(b[0])]
            W[j, 0] = b[1]
            W[j, 1:4] = T[:3, :3] @ b[2:5] + T[:3, 3]
            W[j, 4:7] = T[:3, :3] @ b[5:8] + T[:3, 3]
            W[j, 7] = b[8]
        return min((row_distance(W[a], W[b])[0] for a, b in self.pairs), default=float("inf"))

    @property
    def residuals(self) -> np.ndarray:
        """Each priority level's weighted rate residual |W^1/2 (J q_dot - x_r)| in the last
        step (one per level, 0 first), over its pose, frame, posture and joint rows: 0 where
        the level was met exactly. A view, overwritten by the next step."""
        return self.diag[L.D_RES : L.D_RES + self.n_levels]

    @property
    def levels_solved(self) -> int:
        """How many priority levels the last step solved: the first, plus each lower one
        that had freedom left by the levels above (and, with solver "qp", a feasible QP)."""
        return int(self.diag[L.D_LSOLVED])

    def task_error(self, task) -> np.ndarray:
        """The last step's error of ``task`` (world axes), as ``task.error`` gives it: e_P (m)
        of a position task, e_O (rad) of an orientation task, [e_P; e_O] (6,) of a frame or
        relative task, q_ref - q (rad) of a posture task and of a joint task's joints."""
        pos, ori = self._pose_tasks
        if task is not None and task is pos:
            return self.position_error.copy()
        if task is not None and task is ori:
            return self.orientation_error.copy()
        for k, t in enumerate(self._table_tasks):
            if t is task:
                row = self.tab[k]
                if isinstance(t, PostureTask | JointTask):
                    n = self.robot.n
                    q0 = L.T_J + 6 * n
                    e = row[L.T_J : L.T_J + n].copy()  # q_ref - q, as the step saw q
                    return e[row[q0 + n : q0 + 2 * n] > 0] if isinstance(t, JointTask) else e
                if isinstance(t, PositionTask):
                    return row[L.T_EP : L.T_EP + 3].copy()
                if isinstance(t, OrientationTask):
                    return row[L.T_EO : L.T_EO + 3].copy()
                return row[L.T_EP : L.T_EP + 6].copy()
        raise InputError("task_error: the task is not one of this controller's tasks")

    def active(self) -> list[Constraint]:
        """The additional tasks active in the last step."""
        out = []
        kinds = {L.C_JL: "joint", L.C_OBST: "obstacle", L.C_SELF: "self"}
        for row in self.crit[: int(self.diag[L.D_NACT])]:
            out.append(
                Constraint(
                    kinds[int(row[0])],
                    int(row[1]),
                    int(row[2]),
                    float(row[3]),
                    float(row[4]),
                    row[5:8].copy(),
                    row[8:11].copy(),
                )
            )
        return out


_TASK_TYPES = (
    PositionTask,
    OrientationTask,
    FrameTask,
    PostureTask,
    JointTask,
    RelativeFrameTask,
    JointLimitTask,
    ObstacleTask,
    SelfCollisionTask,
)


def _on_path_tip(task, robot: Robot) -> bool:
    """Whether a position or orientation task is the book's main task: along a path, on the
    end effector itself (the step's pose stage, eqs. 3.3.3-3.3.11)."""
    if task.path is None:
        return False
    k, T = task.link_index(robot)
    return k == robot.n and np.array_equal(T, np.eye(4))


@dataclass(frozen=True)
class LimitRow:
    """One hard limit of a QP step: ``kind`` ('joint', 'obstacle', 'self'), indices ``i``,
    ``j`` (joint, -1; body, obstacle; body, body), ``value`` (q_i in rad, or the distance d
    in m), the bounds ``lower``, ``upper`` it put on q_dot_i (rad/s) or on d_dot (m/s), the
    ``relaxation`` it needed (same unit; 0 when it held) and its multiplier (0 inactive)."""

    kind: str
    i: int
    j: int
    value: float
    lower: float
    upper: float
    relaxation: float
    multiplier: float


def reach(robot: Robot) -> float:
    """An upper bound (m) on how far the end effector gets from the first joint's origin:
    the sum of the distances between consecutive frame origins."""
    F = robot.frames(robot.home)
    return float(np.sum(np.linalg.norm(np.diff(F[:, :3, 3], axis=0), axis=1)))


def _check_reach(robot: Robot, path) -> None:
    """UnreachableError when a pose of ``path`` lies beyond the arm's reach."""
    if not isinstance(path, Path):
        raise InputError(f"path must be a redundancy.Path, got {type(path).__name__}")
    base = robot.frames(robot.home)[0, :3, 3]
    r = reach(robot)
    for seg in path.segments:
        for p in (seg[2:5], seg[5:8]):
            d = float(np.linalg.norm(p - base))
            if d > r + 1e-9:
                raise UnreachableError(
                    f"target {np.round(p, 4).tolist()} m is {d:.3f} m from the base; "
                    f"the arm reaches at most {r:.3f} m"
                )


DIAG_NAMES = {
    "ep_norm": L.D_EPN,
    "eo_norm": L.D_EON,
    "cond": L.D_COND,
    "cond_scaled": L.D_CONDS,
    "wv": L.D_WV,
    "dmin_obstacle": L.D_DOBS,
    "dmin_self": L.D_DSELF,
    "n_active": L.D_NACT,
    "qd_norm": L.D_QDN,
    "sigma_min": L.D_SMIN,
    "penetration": L.D_PEN,
    "n_joint": L.D_NJL,
    "n_obstacle": L.D_NOB,
    "n_self": L.D_NSE,
    "speed_ratio": L.D_VSCALE,
    "relaxed": L.D_RELAX,
    "n_limits": L.D_NLIM,
    "n_limit_rows": L.D_NROWS,
    "qp_status": L.D_QP,
    "n_levels": L.D_NLEV,
    "levels_solved": L.D_LSOLVED,
    "residual_0": L.D_RES,
}
