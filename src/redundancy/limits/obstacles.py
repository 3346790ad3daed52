"""Obstacle limit: a velocity damper per arm-obstacle pair closer than d_i, the obstacle's
velocity fed forward (see :mod:`redundancy.limits.damper`); its rows' numpy reference."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .damper import Damper


@dataclass(eq=False)
class ObstacleLimit(Damper):
    """Arm-obstacle distances stay above ``safety`` (m): a damper row per body-obstacle pair
    closer than ``influence`` (m), approach speed at most ``speed`` (m/s) at ``influence``
    (not given: 20 1/s times ``influence - safety``, 1.8 m/s with the defaults; see
    :mod:`redundancy.limits.damper`). The obstacles are the controller's (those of its
    ObstacleTask, or ``obstacles`` here when it has none). ``correct``: tighten each row by
    the last step's error in predicting its distance (default; see the damper module)."""

    safety: float = 0.01
    influence: float = 0.10
    speed: float | None = None
    obstacles: object = None
    correct: bool = True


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
