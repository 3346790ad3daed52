"""Self-collision limit: a velocity damper per self pair closer than d_i (see
:mod:`redundancy.limits.damper`); its rows' numpy reference."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .damper import Damper


@dataclass(eq=False)
class SelfCollisionLimit(Damper):
    """Distances of the robot's self pairs stay above ``safety`` (m), with a damper row per
    pair closer than ``influence`` (m), approach speed at most ``speed`` (m/s) at
    ``influence`` (not given: 25 1/s times ``influence - safety``, 1.125 m/s with the
    defaults; see :mod:`redundancy.limits.damper`). ``correct`` as for ObstacleLimit."""

    safety: float = 0.005
    influence: float = 0.05
    speed: float | None = None
    correct: bool = True
    default_rate: ClassVar[float] = 25.0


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
