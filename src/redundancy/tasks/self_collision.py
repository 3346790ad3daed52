"""Self-collision avoidance, an additional task (Sec. 3.3.3, same construction as 3.3.12-15).

For a pair (a, b) of the arm's own primitives closer than the influence distance d_s, with
critical points p_a, p_b and unit direction u from a to b, both points move:

    h_dot = -u^T (J(p_a) - J(p_b)) q_dot,   J_c = -u^T (J(p_a) - J(p_b)),
    z_r_dot = K_s (d_s - h),   w = W_s (fixed) or W_s smoothstep((d_s - h) / d_s)

Weight 1/m^2, gain 1/s, distances m.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._validate import as_scalar, describe
from ..exceptions import InputError
from .base import Configuration, TaskTerms, row_distance
from .frame import as_priority
from .schedule import SCHEDULES, smoothstep

DEFAULT_WEIGHT = 1e4  # W_s (1/m^2) of a SelfCollisionTask given no weight (see the class)


@dataclass(eq=False)
class SelfCollisionTask:
    """Keep the robot's ``self_pairs`` of bodies at least ``margin`` (m) apart.

    Args:
        margin: influence distance d_s (m), > 0.
        weight: W_s (1/m^2). Not given: ``DEFAULT_WEIGHT`` (1e4), except under
            ``solver="qp"`` with a :class:`~redundancy.SelfCollisionLimit`, where the default
            is 0 (the hard damper keeps the clearance). ``weight_given`` says which.
        gain: K_s (1/s).
        schedule: ``"fixed"`` or ``"smooth"``.
    """

    margin: float = 0.05
    weight: float | None = None
    gain: float = 1.0
    schedule: str = "smooth"
    priority: int = 0
    weight_given: bool = field(init=False, repr=False, default=True)

    def __post_init__(self) -> None:
        self.priority = as_priority(self.priority, f"{type(self).__name__}.priority")
        self.margin = as_scalar(self.margin, "self-collision margin", positive=True)
        self.weight_given = self.weight is not None
        if self.weight is None:
            self.weight = DEFAULT_WEIGHT
        self.weight = as_scalar(self.weight, "self-collision weight", minimum=0.0)
        self.gain = as_scalar(self.gain, "self-collision gain", minimum=0.0)
        if not isinstance(self.schedule, str) or self.schedule not in SCHEDULES:
            raise InputError(f"self-collision schedule: must be one of {SCHEDULES}, got "
                             f"{describe(self.schedule)}")  # fmt: skip

    def terms(self, config: Configuration, t: float) -> TaskTerms:
        """One row per self pair closer than the margin."""
        robot = config.robot
        n = robot.n
        W = config.bodies_world()
        links = robot.bodies[:, 0].astype(int)
        rows, rates, weights, info = [], [], [], []
        for ia, ib in robot.self_pairs:
            d, pa, pb, u = row_distance(W[ia], W[ib])
            if d >= self.margin:
                continue
            depth = self.margin - d
            w = self.weight * (smoothstep(depth / self.margin) if self.schedule == "smooth" else 1)
            J = config.point_jacobian(links[ia], pa) - config.point_jacobian(links[ib], pb)
            rows.append(-u @ J)
            rates.append(self.gain * depth)
            weights.append(w)
            info.append(("self", int(ia), int(ib), d, w, pa, pb))
        return TaskTerms(np.array(rows).reshape(-1, n), np.array(rates), np.array(weights), info)


def min_self_distance(config: Configuration) -> float:
    """Smallest distance (m) over the robot's self pairs."""
    W = config.bodies_world()
    return min((row_distance(W[a], W[b])[0] for a, b in config.robot.self_pairs), default=np.inf)
