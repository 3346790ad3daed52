"""Configuration control by weighted damped least squares (eqs. 3.3.7-3.3.9).

    q_dot = A^-1 b,  A = sum_i J_i^T W_i J_i + W_v,  b = sum_i J_i^T W_i x_r,i

This is the readable numpy solve over task objects; :class:`redundancy.Controller` runs the
same math in one compiled call.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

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


def solve_limited(
    config: Configuration,
    tasks,
    damping,
    t: float,
    limits,
    *,
    dt: float = 0.01,
    qd_prev: ArrayLike | None = None,
    obst: np.ndarray | None = None,
    predicted: np.ndarray | None = None,
):
    """Plain-numpy reference of the QP mode (``Controller(..., solver="qp")``): the WDLS
    objective 1/2 q_dot^T A q_dot - b^T q_dot under the hard ``limits``, solved with daqp
    through qpsolvers (test oracles, not dependencies of the library). ``obst`` holds the
    packed obstacle rows (o, 20) the obstacle limit sees, ``predicted`` the distances the
    last step predicted (:meth:`redundancy.Controller.predicted_distances`; None: no
    correction). Where the rows cannot all hold, the least relaxation first, then the
    objective under it (:func:`least_relaxation`; daqp, or quadprog where daqp calls the
    relaxed set infeasible). Returns (q_dot, relaxation): the
    relaxation of each joint interval and of each damper row (0 where the limit held).
    """
    import qpsolvers

    A, b, lo, hi, C, c_lo, jrel = limited_problem(
        config, tasks, damping, t, limits, dt=dt, qd_prev=qd_prev, obst=obst, predicted=predicted
    )
    r = C.shape[0]
    kw = dict(solver="daqp", lb=lo, ub=hi, primal_tol=1e-12, dual_tol=1e-12)
    x = None
    if r:
        x = qpsolvers.solve_qp(A, -b, -C, -c_lo, **kw)
    else:
        x = qpsolvers.solve_qp(A, -b, **kw)
    if x is not None:
        return x, np.concatenate([jrel, np.zeros(r)])
    s, x1 = least_relaxation(lo, hi, C, c_lo)
    relaxed = s > 0.0
    # the rows relaxed by their slacks, 1e-12 m/s more as the compiled step does; daqp may
    # call that thin set (a row reachable only on a face of the box) infeasible: then
    # quadprog, and last the least-slack q_dot, which meets the relaxed rows
    c2 = np.where(relaxed, c_lo - s - 1e-12, c_lo)
    x = qpsolvers.solve_qp(A, -b, -C, -c2, **kw)
    if x is None:
        x = qpsolvers.solve_qp(A, -b, -C, -c2, lb=lo, ub=hi, solver="quadprog")
    if x is None:
        x = x1
    x = np.clip(x, lo, hi)  # as the compiled step: the joint intervals exactly
    give = np.where(relaxed, np.maximum(c_lo - C @ x, 0.0), 0.0)
    return x, np.concatenate([jrel, give])


def least_relaxation(lo, hi, C, c_lo, eps: float = 1e-8) -> tuple[np.ndarray, np.ndarray]:
    """The least slacks s >= 0 (m/s) that make C q_dot + s >= c_lo hold within the joint
    intervals lo <= q_dot <= hi: the least-squares minimum, with eps |q_dot|^2 added only to
    make the QP strictly convex (as the compiled step does, ``stages.solve.EPS_X``); daqp.
    Returns (s, the q_dot found with them)."""
    import qpsolvers

    n, r = lo.shape[0], C.shape[0]
    H = np.diag(np.concatenate([np.full(n, eps), np.ones(r)]))
    y = qpsolvers.solve_qp(
        H,
        np.zeros(n + r),
        -np.hstack([C, np.eye(r)]),
        -c_lo,
        lb=np.concatenate([lo, np.zeros(r)]),
        ub=np.concatenate([hi, np.full(r, np.inf)]),
        solver="daqp",
        primal_tol=1e-12,
        dual_tol=1e-12,
    )
    return np.maximum(y[n:], 0.0), y[:n]


def qp_tasks(tasks, limits) -> list:
    """The tasks as the QP mode weighs them: an :class:`~redundancy.ObstacleTask`,
    :class:`~redundancy.SelfCollisionTask` or :class:`~redundancy.JointLimitTask` given no
    weight gets weight 0 when the matching hard limit (:class:`~redundancy.ObstacleLimit`,
    :class:`~redundancy.SelfCollisionLimit`, :class:`~redundancy.JointPositionLimit`) is
    among ``limits``: the limit holds, and the soft rows would only pull against tracking
    (benchmarks/equal_clearance.py). A weight given is kept."""
    import dataclasses

    from .limits import JointPositionLimit, ObstacleLimit, SelfCollisionLimit
    from .tasks import JointLimitTask, ObstacleTask, SelfCollisionTask

    kinds = {type(lim) for lim in limits}
    pairs = (
        (ObstacleTask, ObstacleLimit),
        (SelfCollisionTask, SelfCollisionLimit),
        (JointLimitTask, JointPositionLimit),
    )
    out = []
    for task in tasks:
        hard = any(isinstance(task, tk) and lk in kinds for tk, lk in pairs)
        if hard and not task.weight_given:
            task = dataclasses.replace(task, weight=0.0)
        out.append(task)
    return out


def tasks_at_period(tasks, dt: float) -> list:
    """The tasks as a Controller of period ``dt`` (s) runs them: a position or orientation
    task given no gain gets min(100, 1/dt) 1/s (dead-beat at 10 ms and longer periods)."""
    import dataclasses

    from .tasks import OrientationTask, PositionTask
    from .tasks.position import gain_at_period

    out = []
    for task in tasks:
        if isinstance(task, PositionTask | OrientationTask) and not task.gain_given:
            task = dataclasses.replace(task, gain=gain_at_period(task, dt))
        out.append(task)
    return out


def limited_problem(
    config, tasks, damping, t, limits, *, dt=0.01, qd_prev=None, obst=None, predicted=None
):
    """The QP of one step in plain numpy: (A, b, lo, hi, C, c_lo, joint relaxations) for
    minimise 1/2 x^T A x - b^T x s.t. lo <= x <= hi, C x >= c_lo (the tasks weighed as
    :func:`qp_tasks` says; the damper rows corrected by ``predicted``, see
    :func:`solve_limited`)."""
    from .limits import (
        JointAccelerationLimit,
        JointPositionLimit,
        JointVelocityLimit,
        ObstacleLimit,
        SelfCollisionLimit,
        joint_interval,
    )
    from .limits.damper import Damper
    from .limits.obstacles import obstacle_rows
    from .limits.self_collision import self_rows

    robot = config.robot
    n = robot.n
    A, b, _ = assemble(config, tasks_at_period(qp_tasks(tasks, limits), dt), damping, t)
    qd_prev = np.zeros(n) if qd_prev is None else np.asarray(qd_prev, float)
    by = {type(lim): lim.at_period(dt) if isinstance(lim, Damper) else lim for lim in limits}
    pos = by.get(JointPositionLimit)
    acc = by.get(JointAccelerationLimit)
    posargs = None
    if pos is not None:
        posargs = (*pos.resolve(robot), pos.form, pos.gain, pos.zone)
    vel = by[JointVelocityLimit].resolve(robot) if JointVelocityLimit in by else None
    acc = acc.resolve(robot) if acc is not None else None
    lo, hi, jrel = joint_interval(config.q, qd_prev, dt, posargs, vel, acc)
    C = np.zeros((0, n))
    c_lo = np.zeros(0)
    m = robot.bodies.shape[0]
    no = 0 if obst is None else len(obst)
    if ObstacleLimit in by and obst is not None and len(obst):
        lim = by[ObstacleLimit]
        Co, lo_o, info = obstacle_rows(config, obst, lim)
        if predicted is not None:
            lo_o = np.array([
                lim.corrected(lo_o[r], d, predicted[j * no + k], dt)
                for r, (j, k, d) in enumerate(info)
            ])  # fmt: skip
        C, c_lo = np.vstack([C, Co]), np.concatenate([c_lo, lo_o])
    if SelfCollisionLimit in by:
        lim = by[SelfCollisionLimit]
        Cs, lo_s, info = self_rows(config, lim)
        if predicted is not None:
            slot = {(int(a), int(b)): p for p, (a, b) in enumerate(robot.self_pairs)}
            lo_s = np.array([
                lim.corrected(lo_s[r], d, predicted[m * no + slot[(a, b)]], dt)
                for r, (a, b, d) in enumerate(info)
            ])  # fmt: skip
        C, c_lo = np.vstack([C, Cs]), np.concatenate([c_lo, lo_s])
    return A, b, lo, hi, C, c_lo, jrel


def solve_levels(
    config: Configuration,
    tasks,
    damping,
    t: float = 0.0,
    *,
    limits=None,
    dt: float = 0.01,
    obst: np.ndarray | None = None,
    tol: float = 1e-9,
):
    """Plain-numpy reference of the strict priorities (``priority=`` on the tasks): the
    levels solved one after another, each under the task rates of the levels above and, with
    ``limits``, under the hard limits (solved with daqp through qpsolvers: test oracles, not
    dependencies of the library). Level l minimises 1/2 q_dot^T (A_l + W_v) q_dot - b_l^T
    q_dot subject to the task rates of the levels above: without limits by the KKT system of
    B q_dot = B x_{l-1}, B an orthonormal basis (numpy's eigh) of the range of the stacked
    tasks above (eigenvalues above ``tol`` of the largest); with limits over x_{l-1} + N z,
    N numpy's basis of the null space, under the hard limits (daqp). The first level is the
    damped solve or the QP of :func:`solve_limited`. Returns (q_dot, levels solved)."""
    import qpsolvers

    n = config.robot.n
    given = sorted({int(getattr(tk, "priority", 0)) for tk in tasks} or {0})
    if limits is not None:
        tasks = tasks_at_period(qp_tasks(tasks, limits), dt)
        _, _, lo, hi, C, c_lo, _ = limited_problem(
            config, tasks, damping, t, limits, dt=dt, obst=obst
        )
    else:
        tasks = tasks_at_period(tasks, dt)
    levels = [[tk for tk in tasks if int(getattr(tk, "priority", 0)) == p] for p in given]
    Wv = damping.matrix(config.jacobian, getattr(damping, "length", None)
                        or config.robot.characteristic_length)  # fmt: skip
    from .damping import FixedDamping

    zero = FixedDamping(0.0)  # the levels' tasks alone; W_v is added to each level below
    x = None
    S = np.zeros((n, n))
    solved = 0
    for li, lev in enumerate(levels):
        A, b, _ = assemble(config, lev, zero, t)
        H = A + Wv
        kw = dict(solver="daqp", primal_tol=1e-12, dual_tol=1e-12)
        N = None
        if li > 0:
            w, V = np.linalg.eigh(S)
            N = V[:, w <= tol * max(np.abs(w).max(), 1e-300)]
            if N.shape[1] == 0:
                break
        if limits is None:
            if N is None:
                x = np.linalg.solve(H, b)
            else:  # the equality-constrained least squares, by its KKT system
                B = V[:, w > tol * max(np.abs(w).max(), 1e-300)].T
                K = np.block([[H, B.T], [B, np.zeros((B.shape[0],) * 2)]])
                x = np.linalg.solve(K, np.concatenate([b, B @ x]))[:n]
        elif N is None:
            G = -C if C.shape[0] else None
            h = -c_lo if C.shape[0] else None
            x = qpsolvers.solve_qp(H, -b, G, h, lb=lo, ub=hi, **kw)
            if x is None:
                raise DivergenceError("the first level's QP is infeasible")
        else:  # in the coordinates of the freedom left, x + N z (daqp calls the equality
            # form degenerate where active bounds depend on the rows above)
            r = N.shape[1]
            Gz = np.vstack([N, -N, -C @ N]) if C.shape[0] else np.vstack([N, -N])
            hz = np.concatenate(
                [np.maximum(hi - x, 0.0) + 1e-12, np.maximum(x - lo, 0.0) + 1e-12]
                + ([np.maximum(C @ x - c_lo, 0.0) + 1e-12] if C.shape[0] else [])
            )
            fin = np.isfinite(hz)
            z = qpsolvers.solve_qp(N.T @ H @ N, N.T @ (H @ x - b), Gz[fin], hz[fin], **kw)
            if z is None:
                break
            x = x + N @ z.reshape(r)
        S = S + A
        solved += 1
    return x, solved
