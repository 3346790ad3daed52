"""Stage: the arm's collision primitives placed in the world by the step's frames."""

from __future__ import annotations

import numba as nb


@nb.njit(cache=True)
def bodies_into(F, bodies, W):
    """W (m, 8) = world rows ``[kind, p0(3), p1(3), radius]`` (m) of the link-frame
    ``bodies`` (m, 9) rows ``[link, kind, p0(3), p1(3), radius]``."""
    for j in range(bodies.shape[0]):
        T = F[int(bodies[j, 0])]
        W[j, 0] = bodies[j, 1]
        for rr in range(3):
            W[j, 1 + rr] = (
                T[rr, 0] * bodies[j, 2] + T[rr, 1] * bodies[j, 3] + T[rr, 2] * bodies[j, 4]
            ) + T[rr, 3]
            W[j, 4 + rr] = (
                T[rr, 0] * bodies[j, 5] + T[rr, 1] * bodies[j, 6] + T[rr, 2] * bodies[j, 7]
            ) + T[rr, 3]
        W[j, 7] = bodies[j, 8]
