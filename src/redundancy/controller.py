"""The real-time :class:`Controller`: every task of the book in one compiled call.

``Controller(robot, tasks, damping)`` reads its parameters from the same task objects the
numpy solver (:func:`redundancy.solver.solve`) uses, packs them into a few flat arrays once,
and then ``step(q, t)`` runs :func:`redundancy.compiled.step.step`: kinematics, desired pose,
errors, damping, joint-limit, obstacle and self-collision rows, and the Cholesky solve,
writing into buffers it owns. Nothing is allocated per step; the returned ``q_dot`` and
the diagnostics are views that the next step overwrites.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validate import as_array, as_index, as_scalar
from .compiled import layout as L
from .compiled.step import (
    I_AXES,
    I_BODIES,
    I_K,
    I_LEN,
    I_M,
    I_N,
    I_O,
    I_OBST,
    I_OUT,
    I_P,
    I_PAIRS,
    I_PATH,
    I_PRM,
    I_S,
    I_WS,
)
from .compiled.step import move_obstacle as _move_obstacle
from .compiled.step import step as _step_kernel
from .damping import FixedDamping, VariableDamping
from .exceptions import DivergenceError, InputError, UnreachableError
from .geometry import from_packed
from .path import Path
from .robot import Robot
from .tasks import (
    JointLimitTask,
    ObstacleTask,
    OrientationTask,
    PositionTask,
    SelfCollisionTask,
)
from .tasks.obstacles import obstacle_rows
from .tasks.orientation import FORMS

_F64 = np.dtype(np.float64)
_STATUS = {
    1: "the system matrix A is not positive definite (no damping and a rank-deficient task)",
    2: "the joint rates are not finite",
    3: "q holds a NaN or inf",
}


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
        tasks: any of PositionTask, OrientationTask (sharing one Path), JointLimitTask,
            ObstacleTask, SelfCollisionTask; at most one of each kind.
        damping: FixedDamping or VariableDamping.
        diagnostics: compute the condition number and the self distances every step.
        exact_below: the reported smallest obstacle and self distances are exact below this
            distance (m); above it they are the capsule lower bound (exact for spheres and
            capsules, within the end-cap difference for flat cylinders), which spares the
            exact cylinder queries of pairs far from contact. Avoidance is always exact.
        speed_limits: scale q_dot down uniformly (direction kept) whenever a joint would
            exceed its speed limit ``robot.velocity`` (rad/s); off by default (the book's
            scheme has no speed limits).
    """

    def __init__(
        self,
        robot: Robot,
        tasks,
        damping=None,
        *,
        diagnostics: bool = True,
        exact_below: float = 0.1,
        speed_limits: bool = False,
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
        for task in self.tasks:
            if type(task) in kinds:
                raise InputError(f"at most one {type(task).__name__} per controller")
            if not isinstance(
                task,
                PositionTask | OrientationTask | JointLimitTask | ObstacleTask | SelfCollisionTask,
            ):
                raise InputError(f"the compiled controller cannot run {type(task).__name__}")
            kinds[type(task)] = task
        pos, ori = kinds.get(PositionTask), kinds.get(OrientationTask)
        jl, ob, sc = (
            kinds.get(JointLimitTask),
            kinds.get(ObstacleTask),
            kinds.get(SelfCollisionTask),
        )
        for task in (pos, ori):
            if task is not None:
                _check_reach(robot, task.path)
        if pos is not None and ori is not None and pos.path is not ori.path:
            raise InputError("the position and orientation tasks must share one Path")
        self.obstacle_task = ob
        self.path = (
            (pos or ori).path
            if (pos or ori)
            else Path.hold(robot.fk(robot.home)[:3, 3], robot.fk(robot.home)[:3, :3])
        )
        prm = np.zeros(L.P_SCALARS + L.N_BLOCKS * n)
        blk = prm[L.P_SCALARS :].reshape(L.N_BLOCKS, n)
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
        obstacles = ob.obstacles if ob is not None else []
        if ob is not None:
            prm[L.P_OON] = 1.0
            prm[L.P_OW], prm[L.P_OK] = ob.weight, ob.gain
            prm[L.P_OMODE] = 1 if ob.schedule == "smooth" else 0
        if sc is not None:
            prm[L.P_SON] = 1.0
            prm[L.P_SMARGIN], prm[L.P_SW], prm[L.P_SK] = sc.margin, sc.weight, sc.gain
            prm[L.P_SMODE] = 1 if sc.schedule == "smooth" else 0
        self._prm0 = prm
        self._pairs0 = np.ascontiguousarray(robot.self_pairs, dtype=np.int64).reshape(-1, 2)
        obst = obstacle_rows(obstacles, 0.0) if obstacles else np.zeros((0, L.OBST))
        self._pack(self.path.segments, obst)

    def _pack(self, segments: np.ndarray, obst: np.ndarray) -> None:
        """Lay every array of the step into one float buffer and one int index (see
        :func:`redundancy.compiled.step.step`); the attributes below are views into it."""
        robot = self.robot
        n, m = robot.n, robot.bodies.shape[0]
        o, k = obst.shape[0], self._pairs0.shape[0]
        parts = [
            ("P", robot.P),
            ("axes", robot.axes),
            ("bodies", robot.bodies),
            ("segments", segments),
            ("obst", obst),
            ("prm", getattr(self, "prm", self._prm0).copy()),
            ("ws", np.zeros(int(L.ws_size(n, m, k)))),
            ("out", np.zeros(L.out_size(n, m, o, k))),
        ]
        sizes = [np.asarray(a).size for _, a in parts]
        offsets = np.concatenate([[0], np.cumsum(sizes)])
        buf = np.zeros(int(offsets[-1]))
        idx = np.zeros(I_LEN + 2 * k, dtype=np.int64)
        idx[[I_N, I_M, I_O, I_K, I_S]] = n, m, o, k, segments.shape[0]
        for j, slot in enumerate((I_P, I_AXES, I_BODIES, I_PATH, I_OBST, I_PRM, I_WS, I_OUT)):
            idx[slot] = offsets[j]
        idx[I_PAIRS] = I_LEN
        idx[I_LEN:] = self._pairs0.ravel()
        for (name, a), off, size in zip(parts, offsets[:-1], sizes, strict=True):
            view = buf[off : off + size].reshape(np.shape(a))
            view[...] = a
            setattr(self, name, view)
        self._buf, self._idx = buf, idx
        self.pairs = self._pairs0
        self.qd = self.out[:n]
        self.diag = self.out[n : n + L.DIAG]
        self.crit = self.out[n + L.DIAG :].reshape(-1, L.CRIT)

    # ------------------------------------------------------------------ stepping
    def step(self, q, t: float = 0.0) -> np.ndarray:
        """Joint rates q_dot (rad/s) at joint angles ``q`` (rad) and time ``t`` (s).

        The result is a view into the controller's buffer, overwritten by the next step.
        Raises :class:`DivergenceError` when the rates cannot be computed.
        """
        if q.__class__ is not np.ndarray or q.dtype is not _F64 or q.ndim != 1:
            q = as_array(q, "q", (self.robot.n,))
        if t.__class__ is not float:
            t = as_scalar(t, "t")
        status = _step_kernel(self._buf, self._idx, q, t)
        if status == 4:
            as_array(q, "q", (self.robot.n,))  # raises the one-line shape error
        if status:
            raise DivergenceError(f"step at t={t:.4f} s: {_STATUS.get(status, status)}")
        return self.qd

    def set_path(self, path: Path) -> None:
        """Replace the desired pose trajectory (the tasks keep their weights)."""
        _check_reach(self.robot, path)
        self.path = path
        self._pack(np.ascontiguousarray(path.segments), self.obst.copy())

    def set_target(self, position, rotation) -> None:
        """Hold a fixed pose (m; 3x3 rotation), e.g. for servoing from a planner."""
        self.set_path(Path.hold(position, rotation))

    def set_obstacle(self, k: int, *, shape=None, soi=None, velocity=None, enabled=None) -> None:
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

    def move_obstacle(self, k: int, position, velocity) -> None:
        """Fast sensor update (about 0.5 us): translate obstacle ``k`` and its SOI so that its
        centre (sphere) or first axis point (capsule, cylinder) is at ``position`` (m), and
        set its ``velocity`` (m/s). Both must be float64 arrays of shape (3,)."""
        p, v = position, velocity
        if p.__class__ is not np.ndarray or p.dtype is not _F64 or p.ndim != 1:
            p = as_array(position, "position", (3,))
        if v.__class__ is not np.ndarray or v.dtype is not _F64 or v.ndim != 1:
            v = as_array(velocity, "velocity", (3,))
        if k.__class__ is not int:
            k = as_index(k, "obstacle index", 0, max(self.obst.shape[0] - 1, 0))
        if not _move_obstacle(self.obst, k, p, v):
            as_array(p, "position", (3,))
            as_array(v, "velocity", (3,))
            raise InputError(f"obstacle index must be in 0..{self.obst.shape[0] - 1}, got {k}")

    def update_obstacles(self, t: float) -> None:
        """Move every obstacle of the ObstacleTask to its scripted state at time t (s)."""
        if self.obstacle_task is not None and self.obst.shape[0]:
            self.obst[:] = obstacle_rows(self.obstacle_task.obstacles, as_scalar(t, "t"))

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
        'wv', 'dmin_obstacle', 'dmin_self', 'n_active', 'qd_norm', 'sigma_min', 'penetration'."""
        if name not in DIAG_NAMES:
            raise InputError(f"unknown diagnostic {name!r}; choose from {sorted(DIAG_NAMES)}")
        return float(self.diag[DIAG_NAMES[name]])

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
}
