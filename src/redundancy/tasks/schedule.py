"""Weight schedules of the additional tasks (our design: the book's Sec. 2.4.1.3 is not
available).

A task becomes active at the edge of its zone of influence (a joint's buffer zone, an
obstacle's Surface of Influence, a self-collision margin) and its weight grows with the
normalised depth ``x`` into that zone as the smoothstep ``w = w_max (3x^2 - 2x^3)``,
saturating at ``w_max`` at the limit (x = 1). Since w and dw/dx are 0 at the edge, q_dot
does not jump when the task switches on. ``"fixed"`` applies w_max at once (the book's
Figure 3.17 runs), which produces the joint-velocity pulse the book reports.
"""

from __future__ import annotations

import numpy as np


def smoothstep(x: float) -> float:
    """0 below 0, 1 above 1, 3x^2 - 2x^3 between (same as the compiled kernel)."""
    x = float(np.clip(x, 0.0, 1.0))
    return x * x * (3.0 - 2.0 * x)


SCHEDULES = ("fixed", "smooth")
