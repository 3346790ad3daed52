"""Joint limits as bounds of the QP (ours; the book keeps joint limits as a weighted task).

Each joint's q_dot_i gets one interval, the intersection of the joint limits below; where
they conflict (a joint already past a limit, too fast to brake) the interval is made
consistent by priority: speed first, then position, then acceleration (a drive's own ramp
catches one over-fast acceleration command; nothing catches an end stop), and the amount
given up is reported as that joint's relaxation (rad/s, or m/s for a prismatic joint).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import as_array, as_scalar
from ..exceptions import InputError

#: URDF has no acceleration limits: a robot without them gets a_i = factor * v_i (1/s),
#: i.e. full speed in 0.2 s.
DEFAULT_ACCELERATION_FACTOR = 5.0

FORMS = ("step", "damper")


def _vector(value, name: str, n: int, *, positive: bool = False) -> np.ndarray:
    arr = as_array(value, name)
    arr = np.full(n, float(arr)) if arr.ndim == 0 else arr
    if arr.shape != (n,):
        raise InputError(f"{name} must be a scalar or have shape ({n},), got {arr.shape}")
    if np.isnan(arr).any():
        raise InputError(f"{name} must not be NaN")
    if positive and np.any(arr <= 0):
        raise InputError(f"{name} must be > 0, got {np.round(arr, 6).tolist()}")
    return arr


@dataclass(eq=False)
class JointPositionLimit:
    """Keep q_i within [lower_i + margin, upper_i - margin] (rad, or m if prismatic).

    ``form="step"`` (mink's configuration limit): q + dt q_dot / gain stays inside, i.e.
    q_dot_i <= gain (upper_i - margin - q_i) / dt, and likewise below; with an acceleration
    limit also |q_dot_i| <= sqrt(2 a_i room_i), so the joint can still brake in time.
    ``form="damper"``: inside a zone (rad) next to a limit, q_dot_i <= gain room_i / zone,
    a velocity damper that allows ``gain`` (rad/s) at the zone's edge and 0 at the limit.

    Args:
        lower, upper: (n,) limits; None takes the robot's.
        margin: scalar or (n,) distance kept from the limits (rad), >= 0.
        form: "step" or "damper".
        gain: step form: fraction of the room covered per step, in (0, 1]; damper form:
            the speed (rad/s) allowed at the zone's edge, > 0.
        zone: damper form: width of the zone of influence (rad), > 0.
    """

    lower: object = None
    upper: object = None
    margin: object = 0.0
    form: str = "step"
    gain: float = 0.95
    zone: float = 0.2

    def __post_init__(self) -> None:
        if self.form not in FORMS:
            raise InputError(f"form must be one of {FORMS}, got {self.form!r}")
        self.gain = as_scalar(self.gain, "gain", positive=True)
        if self.form == "step" and self.gain > 1.0:
            raise InputError(f"gain of the step form must be in (0, 1], got {self.gain}")
        self.zone = as_scalar(self.zone, "zone", positive=True)

    def resolve(self, robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lower, upper, margin) arrays for ``robot``, checked."""
        n = robot.n
        lo = robot.lower if self.lower is None else _vector(self.lower, "lower", n)
        hi = robot.upper if self.upper is None else _vector(self.upper, "upper", n)
        mg = _vector(self.margin, "margin", n)
        if np.any(mg < 0):
            raise InputError("margin must be >= 0")
        if np.any(lo + mg > hi - mg):
            j = int(np.argmax(lo + mg > hi - mg))
            raise InputError(f"joint {j + 1}: lower + margin exceeds upper - margin")
        return lo, hi, mg


@dataclass(eq=False)
class JointVelocityLimit:
    """|q_dot_i| <= velocity_i (rad/s, or m/s if prismatic); None takes ``robot.velocity``."""

    velocity: object = None

    def resolve(self, robot) -> np.ndarray:
        v = robot.velocity if self.velocity is None else self.velocity
        v = _vector(v, "velocity", robot.n, positive=True)
        if not np.all(np.isfinite(v)):
            raise InputError("velocity limits must be finite (the robot has none on some joint)")
        return v


@dataclass(eq=False)
class JointAccelerationLimit:
    """|q_dot_i - q_dot_prev,i| <= acceleration_i dt (rad/s^2); None takes the robot's
    ``acceleration`` or, where it has none, DEFAULT_ACCELERATION_FACTOR * velocity."""

    acceleration: object = None

    def resolve(self, robot) -> np.ndarray:
        a = self.acceleration
        if a is None:
            a = getattr(robot, "acceleration", None)
            if a is None or not np.size(a) or not np.all(np.isfinite(a)):
                a = DEFAULT_ACCELERATION_FACTOR * robot.velocity
        a = _vector(a, "acceleration", robot.n, positive=True)
        if not np.all(np.isfinite(a)):
            raise InputError("acceleration limits must be finite")
        return a


def joint_interval(q, qd_prev, dt, position=None, velocity=None, acceleration=None, robot=None):
    """Plain-numpy reference of the compiled joint interval: (lo, hi, relaxation) (n,) each,
    from the resolved limits (``position`` = (lower, upper, margin, form, gain, zone),
    ``velocity`` (n,), ``acceleration`` (n,); None for a limit that is off)."""
    n = q.shape[0]
    lo, hi, rel = np.empty(n), np.empty(n), np.zeros(n)
    for i in range(n):
        vlo, vhi = -np.inf, np.inf
        if velocity is not None:
            vlo, vhi = -velocity[i], velocity[i]
        alo, ahi = -np.inf, np.inf
        if acceleration is not None:
            alo, ahi = qd_prev[i] - acceleration[i] * dt, qd_prev[i] + acceleration[i] * dt
        plo, phi = -np.inf, np.inf
        if position is not None:
            lower, upper, margin, form, gain, zone = position
            up = upper[i] - margin[i] - q[i]
            dn = q[i] - (lower[i] + margin[i])
            if form == "damper":
                phi = gain * up / zone if up < zone else np.inf
                plo = -gain * dn / zone if dn < zone else -np.inf
            else:
                phi, plo = gain * up / dt, -gain * dn / dt
            if acceleration is not None:
                if up > 0:
                    phi = min(phi, np.sqrt(2 * acceleration[i] * up))
                if dn > 0:
                    plo = max(plo, -np.sqrt(2 * acceleration[i] * dn))
        l2, h2 = max(vlo, plo), min(vhi, phi)
        if l2 > h2:
            rel[i] = l2 - h2
            l2 = h2 = vhi if plo > vhi else vlo
        l3, h3 = max(l2, alo), min(h2, ahi)
        if l3 > h3:
            rel[i] = max(rel[i], l3 - h3)
            l3 = h3 = h2 if alo > h2 else l2
        lo[i], hi[i] = l3, h3
    return lo, hi, rel
