"""Strict priorities: the compiled levels against the daqp reference ``rd.solve_levels``
(WDLS and QP), a lower level never touching a higher one, conflicting levels, the count of
levels solved, and the single-level controller of the book."""

import numpy as np
import pytest

import redundancy as rd
from redundancy.limits import default_limits

W = 1e-2  # fixed damping (1/rad^2 units of the tasks' weights)


@pytest.fixture(scope="module")
def panda():
    return rd.robots.panda()


def _q(robot, rng, spread=0.5):
    return np.clip(robot.home + rng.uniform(-spread, spread, robot.n),
                   robot.lower + 0.1, robot.upper - 0.1)  # fmt: skip


def _small(rng, scale):
    """A 4x4 pose within ``scale`` (m; rad about a random axis) of the identity."""
    a = rng.normal(size=3)
    phi = rng.uniform(1e-3, 1.0) * scale
    k = a / np.linalg.norm(a)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    D = np.eye(4)
    D[:3, :3] = np.eye(3) + np.sin(phi) * K + (1 - np.cos(phi)) * K @ K
    D[:3, 3] = rng.uniform(-scale, scale, 3)
    return D


def _stack(robot, q, rng, scale):
    """2-3 levels: a frame or position task at 0, another at 1, maybe a posture at 2."""
    c = rd.Configuration(robot, q)
    k0 = int(rng.integers(5, robot.n + 1))
    k1 = int(rng.integers(3, 5))
    off = rng.uniform(-0.05, 0.05, 3)
    if rng.random() < 0.5:
        top = rd.FrameTask(link=k0, offset=off, position_weight=1e5, priority=0)
        top.set_target(top.frame(c) @ _small(rng, scale))
    else:
        top = rd.PositionTask(target=np.zeros(3), link=k0, offset=off, weight=1e5)
        top.set_target(top.frame(c)[:3, 3] + rng.uniform(-scale, scale, 3))
    if rng.random() < 0.5:
        mid = rd.PositionTask(target=c.frames[k1][:3, 3] + rng.uniform(-scale, scale, 3),
                              link=k1, weight=1e4, priority=1)  # fmt: skip
    else:
        mid = rd.OrientationTask(target=c.frames[k1] @ _small(rng, scale), link=k1,
                                 weight=10.0, gain=30.0, priority=1)  # fmt: skip
    tasks = [top, mid]
    if rng.random() < 0.75:
        tasks.append(rd.PostureTask(weight=rng.uniform(0.5, 2.0), gain=5.0, priority=2))
    return tasks


def _task_rates(tasks, c, qd, level_of=0):
    """J q_dot (stacked) of the tasks at ``level_of``."""
    rows = [tk.terms(c, 0.0).J @ qd for tk in tasks if tk.priority == level_of]
    return np.concatenate(rows)


def _residual(tasks, c, qd, t=0.0):
    """sqrt(sum w (J q_dot - x_r)^2) over ``tasks``, the gain a 10 ms controller gives."""
    s = 0.0
    for tk in rd.solver.tasks_at_period(tasks, 0.01):
        tt = tk.terms(c, t)
        s += float(np.sum(tt.weight * (tt.J @ qd - tt.rate) ** 2))
    return np.sqrt(s)


def _levels_z(c, tasks, limits):
    """The levels below the first in the coordinates z of the freedom left, x = x_0 + N z
    (N: null space of the tasks above), each QP solved with daqp: where rd.solve_levels'
    equality-constrained form is degenerate (active bounds dependent on the equalities),
    daqp calls a feasible level infeasible. Returns (q_dot, levels solved)."""
    import qpsolvers

    from redundancy.solver import assemble, limited_problem

    n = c.robot.n
    zero = type("NoDamping", (), {"matrix": lambda self, J, L: np.zeros((n, n))})()
    prios = sorted({tk.priority for tk in tasks})
    lev = [[tk for tk in rd.solver.tasks_at_period(tasks, 0.01) if tk.priority == p]
           for p in prios]  # fmt: skip
    x = rd.solve_limited(c, lev[0], rd.FixedDamping(W), 0.0, limits)[0]
    _, _, lo, hi, C, c_lo, _ = limited_problem(c, tasks, rd.FixedDamping(W), 0.0, limits)
    S = assemble(c, lev[0], zero, 0.0)[0]
    solved = 1
    for tl in lev[1:]:
        w, V = np.linalg.eigh(S)
        N = V[:, w <= 1e-9 * np.abs(w).max()]
        if N.shape[1] == 0:
            break
        A, b, _ = assemble(c, tl, zero, 0.0)
        H = A + W * np.eye(n)
        G = np.vstack([N, -N, -C @ N])
        h = np.concatenate([np.maximum(hi - x, 0), np.maximum(x - lo, 0),
                            np.maximum(C @ x - c_lo, 0)]) + 1e-12  # fmt: skip
        z = qpsolvers.solve_qp(N.T @ H @ N, N.T @ (H @ x - b), G, h, solver="daqp",
                               primal_tol=1e-12, dual_tol=1e-12)  # fmt: skip
        if z is None:
            break
        x = x + N @ z
        S = S + A
        solved += 1
    return x, solved


MODES = [("wdls", None), ("qp", "velocity"), ("qp", "default")]


@pytest.mark.parametrize("solver, lim", MODES)
def test_levels_equal_the_reference(panda, solver, lim):
    robot = panda
    rng = np.random.default_rng({"wdls": 1, "velocity": 2, "default": 3}[lim or solver])
    limits = {None: None, "velocity": [rd.JointVelocityLimit()],
              "default": default_limits(robot, False)}[lim]  # fmt: skip
    at_limit = 0
    degenerate = 0
    trials = 10
    solved_all = 0
    for trial in range(trials):
        q = _q(robot, rng)
        scale = (3e-4, 1e-3, 3e-3, 1e-2, 3e-2)[trial % 5]
        tasks = _stack(robot, q, rng, scale)
        ctrl = rd.Controller(robot, tasks, rd.FixedDamping(W), solver=solver, limits=limits)
        assert ctrl.n_levels == len({tk.priority for tk in tasks})
        qd = ctrl.step(q, 0.0).copy()
        c = rd.Configuration(robot, q)
        ref, nsolved = rd.solve_levels(c, tasks, rd.FixedDamping(W), 0.0, limits=limits)
        if limits is not None:
            zref, zsolved = _levels_z(c, tasks, limits)
            assert np.abs(qd - zref).max() < 1e-8 * max(1.0, np.abs(zref).max())
            assert ctrl.levels_solved == zsolved
            if nsolved < zsolved:  # rd.solve_levels' daqp failure (see test below)
                degenerate += 1
                continue
        err = np.abs(qd - ref).max()
        assert err < 1e-8 * max(1.0, np.abs(ref).max()), (trial, err, qd, ref)
        assert ctrl.levels_solved == nsolved
        solved_all += nsolved == ctrl.n_levels
        if limits is not None:
            at_limit += int(np.any(np.abs(qd) >= robot.velocity * (1 - 1e-9)))
            assert np.all(np.abs(qd) <= robot.velocity * (1 + 1e-9))
        # the reported residuals are the levels' own
        for lv, p in enumerate(sorted({tk.priority for tk in tasks})):
            mine = _residual([tk for tk in tasks if tk.priority == p], c, qd)
            assert ctrl.residuals[lv] == pytest.approx(mine, rel=1e-9, abs=1e-9)
    assert solved_all > 0
    assert degenerate <= 2
    if limits is not None:
        assert 0 < at_limit < trials, "the speed limits are active in some trials, not all"


@pytest.mark.parametrize("solver, lim", MODES[:2])
def test_lower_levels_leave_the_top_level_alone(panda, solver, lim):
    robot = panda
    rng = np.random.default_rng(7)
    limits = [rd.JointVelocityLimit()] if lim else None
    for trial in range(6):
        q = _q(robot, rng)
        tasks = _stack(robot, q, rng, (1e-3, 1e-2)[trial % 2])
        tasks.append(rd.PostureTask(reference=_q(robot, rng), gain=5.0, priority=2))
        alone = rd.Controller(robot, tasks[:1], rd.FixedDamping(W), solver=solver, limits=limits)
        full = rd.Controller(robot, tasks, rd.FixedDamping(W), solver=solver, limits=limits)
        qa = alone.step(q, 0.0).copy()
        qf = full.step(q, 0.0).copy()
        assert full.levels_solved == full.n_levels == 3
        assert np.abs(qf - qa).max() > 1e-4, "the lower levels do change q_dot"
        r0 = alone.residuals[0]
        assert full.residuals[0] == pytest.approx(r0, rel=1e-9, abs=1e-12)
        c = rd.Configuration(robot, q)
        Ja = _task_rates(tasks, c, qa)
        Jf = _task_rates(tasks, c, qf)
        np.testing.assert_allclose(Jf, Ja, rtol=0, atol=1e-9 * max(1.0, np.abs(Ja).max()))


@pytest.mark.parametrize("solver", ["wdls", "qp"])
def test_a_conflicting_lower_level_is_relaxed(panda, solver):
    robot = panda
    q = panda.home + 0.2
    c = rd.Configuration(robot, q)
    p = c.frames[-1][:3, 3]
    hi = rd.PositionTask(target=p + [0.01, 0.0, 0.0], weight=1e5)
    lo = rd.PositionTask(target=p + [0.0, 0.01, 0.0], weight=1e5, priority=1)
    limits = [rd.JointVelocityLimit()] if solver == "qp" else None
    one = rd.Controller(robot, [hi], rd.FixedDamping(W), solver=solver, limits=limits)
    two = rd.Controller(robot, [hi, lo], rd.FixedDamping(W), solver=solver, limits=limits)
    q1 = one.step(q, 0.0).copy()
    q2 = two.step(q, 0.0).copy()
    assert two.n_levels == 2 and two.levels_solved == 2  # freedom left, but not for lo
    assert two.residuals[0] == pytest.approx(one.residuals[0], rel=1e-9)
    # the lower task alone would move the tip along y; under hi it cannot
    r_lo = _residual([lo], c, q2)
    assert r_lo > 1e-3 * np.sqrt(1e5) * 100 * 0.01  # most of its 1 m/s stays unmet
    assert two.residuals[1] == pytest.approx(r_lo, rel=1e-9)
    np.testing.assert_allclose(c.jacobian[:3] @ q2, c.jacobian[:3] @ q1, rtol=0, atol=1e-9)
    # against the same tasks on one level, which trade the two off
    flat = rd.Controller(robot, [hi, rd.PositionTask(target=lo.target, weight=1e5)],
                         rd.FixedDamping(W), solver=solver, limits=limits)  # fmt: skip
    flat.step(q, 0.0)
    assert flat.n_levels == 1
    assert _residual([hi], c, flat.qd) > 10 * two.residuals[0]


def test_levels_solved_when_no_freedom_is_left(panda):
    robot = panda
    rng = np.random.default_rng(9)
    q = _q(robot, rng)
    c = rd.Configuration(robot, q)
    frame = rd.FrameTask(target=c.frames[-1] @ _small(rng, 0.01), position_weight=1e5)
    pos = rd.PositionTask(target=c.frames[4][:3, 3] + 0.01, link=4, weight=1e4)
    post = rd.PostureTask(gain=5.0, priority=1)
    cases = [
        # 6 + 3 rows at level 0 on 7 joints: nothing left for the posture
        ([frame, pos, post], 2, 1),
        # 6 rows at level 0 leave one dimension: the position task at 1 uses it, none is left
        ([frame, rd.PositionTask(target=pos.target, link=4, weight=1e4, priority=1),
          rd.PostureTask(priority=2)], 3, 2),
        # a JointTask on every joint leaves nothing
        ([rd.JointTask(list(range(robot.n)), q + 0.01), post], 2, 1),
        # one 3-D task leaves 4 dimensions: every level solved
        ([pos, post], 2, 2),
    ]
    for solver in ("wdls", "qp"):
        for tasks, nlev, nsolved in cases:
            limits = [rd.JointVelocityLimit()] if solver == "qp" else None
            ctrl = rd.Controller(robot, tasks, rd.FixedDamping(W), solver=solver, limits=limits)
            qd = ctrl.step(q, 0.0).copy()
            assert (ctrl.n_levels, ctrl.levels_solved) == (nlev, nsolved), (solver, tasks)
            assert ctrl.value("levels_solved") == nsolved
            ref, rs = rd.solve_levels(c, tasks, rd.FixedDamping(W), 0.0, limits=limits)
            assert rs == nsolved
            np.testing.assert_allclose(qd, ref, rtol=0, atol=1e-8 * max(1, np.abs(ref).max()))
            if nsolved < nlev:  # the unsolved level did not move q_dot
                top = [tk for tk in tasks if tk.priority < nsolved]
                alone = rd.Controller(robot, top, rd.FixedDamping(W), solver=solver,
                                      limits=limits)  # fmt: skip
                np.testing.assert_allclose(qd, alone.step(q, 0.0), rtol=1e-12, atol=1e-12)


def test_one_priority_is_the_books_single_level(panda):
    robot = panda
    rng = np.random.default_rng(11)
    q = _q(robot, rng)
    c = rd.Configuration(robot, q)
    tasks = [rd.FrameTask(target=c.frames[-1] @ _small(rng, 0.01), position_weight=1e5),
             rd.PositionTask(target=c.frames[4][:3, 3] + 0.01, link=4, weight=1e4),
             rd.PostureTask(gain=5.0)]  # fmt: skip
    ctrl = rd.Controller(robot, tasks, rd.FixedDamping(W))
    assert ctrl.n_levels == 1 and ctrl.residuals.shape == (1,)
    qd = ctrl.step(q, 0.0).copy()
    assert ctrl.levels_solved == 1
    np.testing.assert_allclose(qd, rd.solve(c, tasks, rd.FixedDamping(W), 0.0), rtol=1e-9)
    assert ctrl.residuals[0] == pytest.approx(_residual(tasks, c, qd), rel=1e-9)
    # the book's main task alone, with speed limits (one level only)
    path = rd.Path.hold(c.frames[-1][:3, 3] + 0.01, c.frames[-1][:3, :3])
    book = rd.Controller(robot, [rd.PositionTask(path), rd.OrientationTask(path)],
                         rd.FixedDamping(W), speed_limits=True)  # fmt: skip
    assert book.n_levels == 1
    # the given priorities are compressed to consecutive levels
    gap = [rd.PositionTask(target=c.frames[-1][:3, 3], priority=1),
           rd.PostureTask(priority=3)]  # fmt: skip
    assert rd.Controller(robot, gap, rd.FixedDamping(W)).n_levels == 2
    assert rd.Controller(robot, gap[:1], rd.FixedDamping(W)).n_levels == 1
    with pytest.raises(rd.InputError, match="speed_limits"):
        rd.Controller(robot, gap, rd.FixedDamping(W), speed_limits=True)


def test_reference_solves_a_level_with_bounds_dependent_on_the_levels_above(panda):
    robot = panda
    q = np.array([0.48785284, -1.03982875, 0.0988832, -2.42032535, -0.2685977, 1.1361737,
                  0.45412654])  # fmt: skip
    c = rd.Configuration(robot, q)
    tasks = [rd.PositionTask(target=[0.03296888, 0.10833839, 0.7335762], link=5,
                             offset=[-0.04119783, -0.0349261, -0.04553485], weight=1e5),
             rd.PositionTask(target=[-0.19825053, -0.07508522, 0.55500347], link=3, weight=1e4,
                             priority=1),
             rd.PostureTask(weight=0.83, gain=5.0, priority=2)]  # fmt: skip
    limits = [rd.JointVelocityLimit()]
    ctrl = rd.Controller(robot, tasks, rd.FixedDamping(W), solver="qp", limits=limits)
    qd = ctrl.step(q, 0.0).copy()
    assert ctrl.levels_solved == 3
    assert np.abs(qd[5:]).max() > 1.0, "the posture level uses the wrist joints"
    zref, zs = _levels_z(c, tasks, limits)
    assert zs == 3 and np.abs(qd - zref).max() < 1e-8 * max(1.0, np.abs(zref).max())
    ref, ns = rd.solve_levels(c, tasks, rd.FixedDamping(W), 0.0, limits=limits)
    assert ns == 3
