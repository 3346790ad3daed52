"""Self-collision limit: a velocity damper per self pair closer than d_i (see
:mod:`redundancy.limits.damper`); its rows' numpy reference."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .damper import Damper


@dataclass(eq=False)
class SelfCollisionLimit(Damper):
    """Distances of the robot's self pairs stay above ``safety`` (m), with a damper row per
    pair closer than ``influence`` (m)."""

    safety: float = 0.005
    influence: float = 0.05
    speed: float = 0.5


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
