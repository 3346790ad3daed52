"""Collision limits: velocity dampers on distances (Faverjon-Tournassoud; ours, beside the
book's weighted obstacle and self-collision tasks).

For each arm-obstacle pair and each self pair closer than the influence distance d_i (m),
with d (m) the exact signed distance of the primitives (the one the soft tasks use):

    d_dot >= -xi (d - d_s) / (d_i - d_s)

xi (m/s) is the approach speed allowed at d_i, falling to 0 at the safety distance d_s and
turning into a push-out below it. For an obstacle moving at v (m/s),
d_dot = r q_dot + u^T v with r = -u^T J(p_a) and u the unit normal from the arm to the
obstacle: its velocity is fed forward (the book's MOCA idea), so a moving obstacle is met
by the arm moving away in time, not by the damper noticing after the fact. In discrete time
(explicit Euler, period dt) the damper keeps d - d_s >= (d_0 - d_s)(1 - dt xi / (d_i - d_s))^k
to first order, which needs dt xi < d_i - d_s (checked).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import as_scalar
from ..exceptions import InputError


@dataclass(eq=False)
class _Damper:
    safety: float
    influence: float
    speed: float

    def __post_init__(self) -> None:
        self.safety = as_scalar(self.safety, "safety", minimum=0.0)
        self.influence = as_scalar(self.influence, "influence", positive=True)
        self.speed = as_scalar(self.speed, "speed", positive=True)
        if self.influence <= self.safety:
            raise InputError(f"influence ({self.influence} m) must exceed safety ({self.safety} m)")

    def check_period(self, dt: float) -> None:
        """The damper is stable in discrete time only for dt xi < d_i - d_s."""
        if dt * self.speed >= self.influence - self.safety:
            raise InputError(
                f"speed: dt * speed ({dt * self.speed:.4g} m) must be below influence - safety "
                f"({self.influence - self.safety:.4g} m) for a stable damper"
            )

    def lower_bound(self, d: np.ndarray) -> np.ndarray:
        """The damper's lower bound on d_dot (m/s) at distances d (m)."""
        return -self.speed * (np.asarray(d) - self.safety) / (self.influence - self.safety)


@dataclass(eq=False)
class ObstacleLimit(_Damper):
    """Arm-obstacle distances stay above ``safety`` (m): a damper row per body-obstacle pair
    closer than ``influence`` (m), approach speed at most ``speed`` (m/s) at ``influence``.
    The obstacles are the controller's (those of its ObstacleTask, or ``obstacles`` here
    when it has none)."""

    safety: float = 0.01
    influence: float = 0.10
    speed: float = 0.5
    obstacles: object = None


@dataclass(eq=False)
class SelfCollisionLimit(_Damper):
    """Distances of the robot's self pairs stay above ``safety`` (m), with a damper row per
    pair closer than ``influence`` (m)."""

    safety: float = 0.005
    influence: float = 0.05
    speed: float = 0.5


def obstacle_rows(config, obst: np.ndarray, limit: ObstacleLimit):
    """Plain-numpy reference of the compiled obstacle damper rows: (C (r, n), lower (r,),
    pairs [(body, obstacle, d)]) for the packed obstacle rows ``obst`` (o, 20) (m, m/s)."""
    from ..compiled import layout as L
    from ..tasks.base import row_distance

    W = config.bodies_world()
    rows, lows, info = [], [], []
    for k in range(obst.shape[0]):
        if obst[k, L.O_ON] <= 0:
            continue
        real = obst[k, L.O_REAL : L.O_REAL + 8]
        v = obst[k, L.O_VEL : L.O_VEL + 3]
        for j in range(W.shape[0]):
            d, pa, _, u = row_distance(W[j], real)
            if d >= limit.influence:
                continue
            link = int(config.robot.bodies[j, 0])
            rows.append(-u @ config.point_jacobian(link, pa))
            lows.append(float(limit.lower_bound(d)) - float(u @ v))
            info.append((j, k, d))
    n = config.robot.n
    return np.array(rows).reshape(-1, n), np.array(lows), info


def self_rows(config, limit: SelfCollisionLimit):
    """Plain-numpy reference of the compiled self-collision damper rows: (C, lower, pairs)."""
    from ..tasks.base import row_distance

    W = config.bodies_world()
    bodies = config.robot.bodies
    rows, lows, info = [], [], []
    for ia, ib in config.robot.self_pairs:
        d, pa, pb, u = row_distance(W[ia], W[ib])
        if d >= limit.influence:
            continue
        r = -u @ config.point_jacobian(int(bodies[ia, 0]), pa)
        r = r + u @ config.point_jacobian(int(bodies[ib, 0]), pb)
        rows.append(r)
        lows.append(float(limit.lower_bound(d)))
        info.append((int(ia), int(ib), d))
    n = config.robot.n
    return np.array(rows).reshape(-1, n), np.array(lows), info
