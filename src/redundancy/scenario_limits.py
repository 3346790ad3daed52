"""The ``[solver]`` and ``[limits.*]`` tables of a scenario file (docs/scenarios.md).

    [solver]
    mode = "qp"                   # "wdls" (the book, default) or "qp" (hard limits)

    [limits.joint_position]       # each table optional; none at all: the defaults
    lower = [...]                 # rad (or lower_deg); default the robot's; same for upper
    margin = 0.0                  # rad (or margin_deg)
    form = "step"                 # or "damper"
    gain = 0.95                   # step: fraction per step; damper: rad/s at the zone edge
    zone = 0.2                    # damper zone, rad (or zone_deg)
    [limits.joint_velocity]
    velocity = [...]              # rad/s; default the robot's
    [limits.joint_acceleration]
    acceleration = [...]          # rad/s^2; default the robot's, else 5 x velocity
    [limits.obstacles]
    safety = 0.01                 # d_s, in the file's length unit
    influence = 0.1               # d_i, length unit
    speed = ...                   # xi, length unit per s; default 20 (self: 25) 1/s x (d_i - d_s)
    correct = true                # take the last step's prediction error off each row
    [limits.self_collision]       # same keys as obstacles

With ``mode = "qp"`` and no ``[limits]`` table the defaults of
:func:`redundancy.limits.default_limits` apply.
"""

from __future__ import annotations

from ._table import Table
from .exceptions import RedundancyError, ScenarioError
from .limits import (
    JointAccelerationLimit,
    JointPositionLimit,
    JointVelocityLimit,
    ObstacleLimit,
    SelfCollisionLimit,
)

KINDS = ("joint_position", "joint_velocity", "joint_acceleration", "obstacles", "self_collision")


def read_solver(top: Table, n: int, scale: float) -> tuple[str, list | None]:
    """(solver mode, limits or None for the defaults) from the top-level table; lengths in
    the file's unit are multiplied by ``scale`` (m per unit)."""
    sv = top.table("solver", {})
    mode = sv.string("mode", ("wdls", "qp"), "wdls")
    sv.done()
    lt = top.table("limits", None)
    if lt is None:
        return mode, None
    if mode != "qp":
        raise ScenarioError('limits: hard limits need [solver] mode = "qp"')
    limits: list = []
    for key in list(lt.data):
        if key not in KINDS:
            raise ScenarioError(f"limits.{key}: unknown limit; choose from {list(KINDS)}")
        t = lt.table(key)
        try:
            limits.append(_limit(key, t, n, scale))
        except ScenarioError:
            raise
        except RedundancyError as exc:
            raise ScenarioError(f"{t.where}: {exc}") from None
        t.done()
    lt.done()
    return mode, limits


def _limit(key: str, t: Table, n: int, scale: float):
    """One limit object from its table ``limits.<key>``."""
    if key == "joint_position":
        has = {k: t.has(k) or t.has(k + "_deg") for k in ("lower", "upper")}
        return JointPositionLimit(
            lower=t.angles("lower", (n,)) if has["lower"] else None,
            upper=t.angles("upper", (n,)) if has["upper"] else None,
            margin=t.angles("margin", None, 0.0),
            form=t.string("form", ("step", "damper"), "step"),
            gain=t.number("gain", 0.95, positive=True),
            zone=float(t.angles("zone", (), 0.2)),
        )
    if key == "joint_velocity":
        v = t.array("velocity", (n,), None, minimum=0.0) if t.has("velocity") else None
        return JointVelocityLimit(v)
    if key == "joint_acceleration":
        a = t.array("acceleration", (n,), None, minimum=0.0) if t.has("acceleration") else None
        return JointAccelerationLimit(a)
    cls = ObstacleLimit if key == "obstacles" else SelfCollisionLimit
    d = cls()
    return cls(
        safety=t.number("safety", d.safety / scale, minimum=0.0) * scale,
        influence=t.number("influence", d.influence / scale, positive=True) * scale,
        speed=t.number("speed", None, positive=True) * scale if t.has("speed") else None,
        correct=t.boolean("correct", True),
    )
