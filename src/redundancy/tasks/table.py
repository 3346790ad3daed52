"""Packing of the tasks the compiled step reads from its task table
(:mod:`redundancy.compiled.stages.table`): one row per task, laid out as
:mod:`redundancy.compiled.layout` names it (``T_*``). Used by :class:`redundancy.Controller`.
"""

from __future__ import annotations

import numpy as np

from ..compiled import layout as L
from ..exceptions import InputError
from .frame import FORMS, FrameTask, gain_at_period
from .orientation import OrientationTask
from .position import PositionTask
from .posture import JointTask, PostureTask
from .relative import RelativeFrameTask


def pack_task(task, robot, level: int, seg0: int, dt: float) -> tuple[np.ndarray, list]:
    """(row (task_width(n),), path segments) of one table task at priority ``level``; its
    path's segments start at row ``seg0`` of the step's segment array."""
    n = robot.n
    row = np.zeros(int(L.task_width(n)))
    row[L.T_LEV] = level
    segs: list = []
    if isinstance(task, PostureTask | JointTask):
        row[L.T_KIND] = L.K_JOINT
        row[L.T_GAIN] = task.gain
        ref, w = task.resolve(robot)
        q0 = L.T_J + 6 * n
        row[q0 : q0 + n] = ref
        row[q0 + n : q0 + 2 * n] = w
        return row, segs
    if isinstance(task, RelativeFrameTask):
        ka, Ta, kb, Tb = task.frames(robot)
        row[L.T_KIND] = L.K_REL
        row[L.T_LINK], row[L.T_LINKB] = ka, kb
        row[L.T_OFF : L.T_OFF + 16] = Ta.ravel()
        row[L.T_OFFB : L.T_OFFB + 16] = Tb.ravel()
        row[L.T_TGT : L.T_TGT + 16] = task.target.ravel()
        row[L.T_GAIN] = task.gain
        row[L.T_W : L.T_W + 3] = task.position_weight
        row[L.T_W + 3 : L.T_W + 6] = task.orientation_weight
        return row, segs
    if task.path is None and task.target is None:
        raise InputError(
            f"{type(task).__name__}.target: the task has neither a path nor a target "
            "(give one, or call set_target before building the Controller)"
        )
    k, T = task.link_index(robot)
    row[L.T_LINK] = k
    row[L.T_OFF : L.T_OFF + 16] = T.ravel()
    row[L.T_GAIN] = gain_at_period(task, dt)
    if isinstance(task, FrameTask):
        row[L.T_KIND] = L.K_FRAME
        row[L.T_W : L.T_W + 6] = task.weights()
        row[L.T_FORM] = FORMS[task.form]
    elif isinstance(task, PositionTask):
        row[L.T_KIND] = L.K_POS
        row[L.T_W : L.T_W + 3] = task.weight
    elif isinstance(task, OrientationTask):
        row[L.T_KIND] = L.K_ORI
        row[L.T_W + 3 : L.T_W + 6] = task.weight
        row[L.T_FORM] = FORMS[task.form]
    else:  # pragma: no cover - the Controller checks the types first
        raise InputError(f"the compiled controller cannot run {type(task).__name__}")
    if task.path is not None:
        row[L.T_MODE] = 1.0
        row[L.T_SEG0] = seg0
        row[L.T_NSEG] = task.path.segments.shape[0]
        segs.append(np.ascontiguousarray(task.path.segments))
    else:
        write_target(row, task)
    return row, segs


def write_target(row: np.ndarray, task) -> None:
    """Write ``task``'s fixed target into its table row (mode: target)."""
    T = np.eye(4)
    if isinstance(task, RelativeFrameTask):
        row[L.T_TGT : L.T_TGT + 16] = task.target.ravel()
        return
    T[:3, :3] = task._R
    T[:3, 3] = task._p
    row[L.T_MODE] = 0.0
    row[L.T_TGT : L.T_TGT + 16] = T.ravel()
