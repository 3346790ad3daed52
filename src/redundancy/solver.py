"""Configuration control by weighted damped least squares (eqs. 3.3.7-3.3.9).

    q_dot = A^-1 b,  A = sum_i J_i^T W_i J_i + W_v,  b = sum_i J_i^T W_i x_r,i

This is the readable numpy solve over task objects; :class:`redundancy.Controller` runs the
same math in one compiled call.
"""

from __future__ import annotations

import numpy as np

from .exceptions import DivergenceError
from .tasks.base import Configuration, TaskTerms


def assemble(config: Configuration, tasks, damping, t: float, length: float | None = None):
    """(A, b, terms) for ``tasks`` at time t (s), with damping W_v."""
    n = config.robot.n
    L = config.robot.characteristic_length if length is None else length
    A = damping.matrix(config.jacobian, getattr(damping, "length", None) or L).copy()
    b = np.zeros(n)
    terms: list[TaskTerms] = []
    for task in tasks:
        tt = task.terms(config, t)
        if tt.J.size:
            A += tt.J.T @ (tt.weight[:, None] * tt.J)
            b += tt.J.T @ (tt.weight * tt.rate)
        terms.append(tt)
    return A, b, terms


def solve(
    config: Configuration, tasks, damping, t: float = 0.0, *, speed_limits: bool = False
) -> np.ndarray:
    """Joint rates q_dot (rad/s) minimising sum_i |J_i q_dot - x_r,i|^2_W_i + |q_dot|^2_W_v;
    with ``speed_limits``, scaled down uniformly so no joint exceeds ``robot.velocity``."""
    A, b, _ = assemble(config, tasks, damping, t)
    try:
        L = np.linalg.cholesky(A)
    except np.linalg.LinAlgError:
        raise DivergenceError(
            "A is not positive definite: add damping or tasks that span all joints"
        ) from None
    qd = np.linalg.solve(L.T, np.linalg.solve(L, b))
    if speed_limits:
        ratio = float(np.max(np.abs(qd) / config.robot.velocity))
        if ratio > 1.0:
            qd = qd / ratio
    return qd
