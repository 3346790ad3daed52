"""Weight schedules of the additional tasks (our design: the book's Sec. 2.4.1.3 is not
available).

A task becomes active at the edge of its zone of influence (a joint's buffer zone, an
obstacle's Surface of Influence, a self-collision margin) and its weight grows with the
normalised depth ``x`` into that zone as the smoothstep ``w = w_max (3x^2 - 2x^3)``,
saturating at ``w_max`` at the limit (x = 1). Since w and dw/dx are 0 at the edge, the
weight is continuous in the depth; it is not limited in its rate of change, so a zone
entered fast (a moving obstacle: several mm of depth in one step) still makes q_dot jump in
that step, by less than with ``"fixed"``, which applies w_max at once (the book's
Figure 3.17 runs, the joint-velocity pulse the book reports). Measured on the Figure 3.17
scene (tests/test_claims.py, docs/design.md): 0.17 rad/s against 0.47 rad/s in the entry
step.
"""

from __future__ import annotations

import numpy as np


def smoothstep(x: float) -> float:
    """0 below 0, 1 above 1, 3x^2 - 2x^3 between (same as the compiled kernel)."""
    x = float(np.clip(x, 0.0, 1.0))
    return x * x * (3.0 - 2.0 * x)


SCHEDULES = ("fixed", "smooth")
