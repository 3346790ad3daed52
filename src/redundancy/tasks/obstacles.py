"""Stationary and moving obstacle avoidance, an additional task (eqs. 3.3.12-3.3.15).

For each arm primitive j whose critical distance h to obstacle k's Surface of Influence is
negative (it is inside the SOI), with critical point p_c on the arm, unit direction u from
the arm towards the obstacle and obstacle velocity v_k:

    h_dot = -u^T (J(p_c) q_dot - v_k)                         (3.3.12)
    J_c = -u^T J(p_c),   J(p_c) = [a_1 x (p_c - p_1) ... 0]    (3.3.13-3.3.15)
    z_r_dot = K_c (-h) - u^T v_k

so the obstacle's velocity is fed forward and the depth into the SOI is pushed back to its
boundary (our design: the book states z_d = z_d_dot = 0 for active constraints). The weight
is W_c fixed (the book's Figure 3.17) or ``"smooth"``: W_c smoothstep(-h / margin), margin
the SOI's radial clearance. Weight 1/m^2, gain 1/s.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .._validate import as_scalar, describe
from ..exceptions import InputError
from ..geometry import Capsule, Cylinder, Obstacle, Primitive, Sphere, from_packed
from ..motion import Static
from .base import Configuration, TaskTerms, row_distance
from .frame import as_priority
from .schedule import SCHEDULES, smoothstep


def _primitive(value: Primitive | ArrayLike, name: str) -> Primitive:
    """A geometry primitive from a primitive or its packed row (m)."""
    if isinstance(value, Sphere | Capsule | Cylinder):
        return value
    try:
        return from_packed(value)
    except InputError as exc:
        raise InputError(f"{name}: {exc}") from None


@dataclass(eq=False)
class MovingObstacle:
    """A :class:`redundancy.geometry.Obstacle` (a primitive and its SOI) translated by
    ``motion`` (default: standing).

    Args:
        shape: a :mod:`redundancy.geometry` primitive, its packed row (m), or an ``Obstacle``.
        soi_margin: the SOI is ``shape`` inflated by this margin (m) ...
        soi: ... or this larger primitive.
        motion: :mod:`redundancy.motion` object giving offset(t) and velocity(t).
    """

    shape: Primitive | Obstacle | ArrayLike
    soi_margin: float = 0.0
    soi: Primitive | ArrayLike | None = None
    motion: object = field(default_factory=Static)
    name: str = ""

    def __post_init__(self) -> None:
        if isinstance(self.shape, Obstacle):
            ob = self.shape
        else:
            soi = None if self.soi is None else _primitive(self.soi, "obstacle soi")
            ob = Obstacle(_primitive(self.shape, "obstacle shape"), self.soi_margin, soi)
        if not (
            callable(getattr(self.motion, "offset", None))
            and callable(getattr(self.motion, "velocity", None))
        ):
            raise InputError(
                f"obstacle motion: must be a redundancy motion (Static, Linear, Waypoints, "
                f"Periodic), got {type(self.motion).__name__}"
            )
        self.obstacle = ob
        self.row = ob.shape.packed()
        self.soi_row = ob.soi.packed()

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(real row, soi row, velocity) at time t (s)."""
        off = self.motion.offset(t)
        real, soi = self.row.copy(), self.soi_row.copy()
        for r in (real, soi):
            r[1:4] += off
            r[4:7] += off
        return real, soi, self.motion.velocity(t)


DEFAULT_WEIGHT = 1e4  # W_c (1/m^2) of an ObstacleTask given no weight (see ObstacleTask)


@dataclass(eq=False)
class ObstacleTask:
    """Keep every arm body out of each obstacle's SOI.

    Args:
        obstacles: list of :class:`MovingObstacle`.
        weight: W_c (1/m^2, >= 0); a weight in the book's millimetre units converts as
            W[SI] = 1e6 W[mm] (docs/scenarios.md). Not given: ``DEFAULT_WEIGHT`` (1e4), except
            under ``solver="qp"`` with an :class:`~redundancy.ObstacleLimit`, where the hard
            damper keeps the clearance and the default is 0 (the soft rows would only pull
            against tracking; docs/design.md, "Choosing weights"). ``weight_given`` says which.
        gain: K_c (1/s).
        schedule: ``"fixed"`` or ``"smooth"`` (see :mod:`redundancy.tasks.schedule`).
    """

    obstacles: list
    weight: float | None = None
    gain: float = 1.0
    schedule: str = "fixed"
    priority: int = 0
    weight_given: bool = field(init=False, repr=False, default=True)

    def __post_init__(self) -> None:
        self.priority = as_priority(self.priority, f"{type(self).__name__}.priority")
        if isinstance(self.obstacles, MovingObstacle):
            self.obstacles = [self.obstacles]
        if isinstance(self.obstacles, str) or not hasattr(self.obstacles, "__iter__"):
            raise InputError(
                "ObstacleTask.obstacles: must be a list of MovingObstacle, got "
                + describe(self.obstacles)
            )
        self.obstacles = [
            ob if isinstance(ob, MovingObstacle) else MovingObstacle(ob) for ob in self.obstacles
        ]
        self.weight_given = self.weight is not None
        if self.weight is None:
            self.weight = DEFAULT_WEIGHT
        self.weight = as_scalar(self.weight, "obstacle weight", minimum=0.0)
        self.gain = as_scalar(self.gain, "obstacle gain", minimum=0.0)
        if self.weight > 0.0:
            for k, ob in enumerate(self.obstacles):
                if not ob.soi_row[7] > ob.row[7] and ob.obstacle.soi_shape is None:
                    label = f"obstacle {k}" + (f" ({ob.name[:40]!r})" if ob.name else "")
                    raise InputError(
                        f"{label}: its SOI must be larger than the obstacle (give soi_margin "
                        f"> 0): avoidance would start only on contact"
                    )
        if not isinstance(self.schedule, str) or self.schedule not in SCHEDULES:
            raise InputError(
                f"obstacle schedule: must be one of {SCHEDULES}, got {describe(self.schedule)}"
            )

    def terms(self, config: Configuration, t: float) -> TaskTerms:
        """One row per (arm body, obstacle) pair inside the SOI."""
        n = config.robot.n
        W = config.bodies_world()
        links = config.robot.bodies[:, 0].astype(int)
        rows, rates, weights, info = [], [], [], []
        for k, ob in enumerate(self.obstacles if self.weight > 0 else []):
            real, soi, vel = ob.state(t)
            margin = soi[7] - real[7]
            for j in range(W.shape[0]):
                h, pa, pb, u = row_distance(W[j], soi)
                if h >= 0:
                    continue
                if self.schedule == "smooth" and margin > 0:
                    w = self.weight * smoothstep(-h / margin)
                else:
                    w = self.weight
                rows.append(-u @ config.point_jacobian(links[j], pa))
                rates.append(-self.gain * h - u @ vel)
                weights.append(w)
                info.append(("obstacle", j, k, h, w, pa, pb))
        return TaskTerms(np.array(rows).reshape(-1, n), np.array(rates), np.array(weights), info)

    def min_distance(self, config: Configuration, t: float) -> float:
        """Smallest distance (m) from the arm to any obstacle itself (negative: penetration)."""
        W = config.bodies_world()
        best = np.inf
        for ob in self.obstacles:
            real = ob.state(t)[0]
            for j in range(W.shape[0]):
                best = min(best, row_distance(W[j], real)[0])
        return best


def obstacle_rows(obstacles: list, t: float) -> np.ndarray:
    """(o, OBST) obstacle rows for the compiled step at time t."""
    from ..compiled.layout import O_ON, O_REAL, O_SOI, O_VEL, OBST

    out = np.zeros((len(obstacles), OBST))
    for k, ob in enumerate(obstacles):
        real, soi, vel = ob.state(t)
        out[k, O_REAL : O_REAL + 8] = real
        out[k, O_SOI : O_SOI + 8] = soi
        out[k, O_VEL : O_VEL + 3] = vel
        out[k, O_ON] = 1.0
    return out


__all__ = ["MovingObstacle", "ObstacleTask", "obstacle_rows"]


def motion_table(obstacles: list):
    """(mot (o, MOT), wp (w, 4)) for :func:`redundancy.compiled.motion.move_all`, or None
    when an obstacle moves by a motion the compiled layer does not know (a user's own)."""
    from ..compiled import motion as cm
    from ..motion import Linear, Periodic, Static, Waypoints

    mot = np.zeros((len(obstacles), cm.MOT))
    wps: list[np.ndarray] = []
    nwp = 0
    for k, ob in enumerate(obstacles):
        m, row = ob.motion, mot[k]
        row[cm.M_REAL : cm.M_REAL + 8] = ob.row
        row[cm.M_SOI : cm.M_SOI + 8] = ob.soi_row
        if type(m) is Static:
            row[cm.M_KIND] = cm.K_STATIC
        elif type(m) is Linear:
            row[cm.M_KIND] = cm.K_LINEAR
            row[cm.M_T0], row[cm.M_T1] = m.t_start, m.t_stop
            row[cm.M_V : cm.M_V + 3] = m.velocity_mps
        elif type(m) is Periodic:
            row[cm.M_KIND] = cm.K_PERIODIC
            row[cm.M_V : cm.M_V + 3] = m.amplitude
            row[cm.M_PERIOD], row[cm.M_PHASE] = m.period, m.phase
        elif type(m) is Waypoints:
            row[cm.M_KIND] = cm.K_WAYPOINTS
            row[cm.M_WOFF], row[cm.M_WCNT] = nwp, m.times.size
            wps.append(np.column_stack([m.times, m.points]))
            nwp += m.times.size
        else:
            return None
    wp = np.vstack(wps) if wps else np.zeros((1, 4))
    return mot, np.ascontiguousarray(wp)
