"""The weighted damped least-squares solve (eqs. 3.3.7-3.3.9) and its linear algebra."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import redundancy as rd
from redundancy.compiled.linalg import cholesky_solve, gerschgorin_lower, sym_eigvals
from redundancy.tasks.base import TaskTerms


class ConstTask:
    """A task with fixed rows, for testing the solver alone."""

    def __init__(self, J, rate, weight):
        self.J, self.rate, self.weight = J, rate, weight

    def terms(self, config, t):
        return TaskTerms(self.J, self.rate, self.weight)


def config():
    robot = rd.robots.rediestro()
    return rd.Configuration(robot, robot.home)


def test_single_task_equals_damped_pseudo_inverse():
    rng = np.random.default_rng(0)
    cfg = config()
    for _ in range(20):
        J = rng.normal(size=(6, 7))
        x = rng.normal(size=6)
        w = rng.uniform(0.1, 10, 6)
        lam = rng.uniform(0.01, 5)
        qd = rd.solve(cfg, [ConstTask(J, x, w)], rd.FixedDamping(lam))
        # the same minimiser written on the row side: Jw^T (Jw Jw^T + lam I)^-1 xw
        Jw = np.sqrt(w)[:, None] * J
        ref = Jw.T @ np.linalg.solve(Jw @ Jw.T + lam * np.eye(6), np.sqrt(w) * x)
        assert np.allclose(qd, ref, atol=1e-10)


def test_vanishing_damping_recovers_exact_solution():
    rng = np.random.default_rng(1)
    cfg = config()
    J = rng.normal(size=(6, 7))
    x = rng.normal(size=6)
    exact = np.linalg.pinv(J) @ x
    errs = [
        np.linalg.norm(rd.solve(cfg, [ConstTask(J, x, np.ones(6))], rd.FixedDamping(lam)) - exact)
        for lam in (1e-3, 1e-5, 1e-7)
    ]
    # the damped solution converges to J^+ x linearly in the damping
    assert 70 < errs[0] / errs[1] < 130 and 70 < errs[1] / errs[2] < 130
    assert errs[2] < 1e-4
    assert np.allclose(
        J @ rd.solve(cfg, [ConstTask(J, x, np.ones(6))], rd.FixedDamping(1e-9)), x, atol=1e-6
    )


def test_rank_deficient_without_damping_is_a_clear_error():
    cfg = config()
    J = np.zeros((3, 7))
    J[:, :3] = np.eye(3)
    try:
        rd.solve(cfg, [ConstTask(J, np.ones(3), np.ones(3))], rd.FixedDamping(0.0))
    except rd.DivergenceError as exc:
        assert "positive definite" in str(exc)
    else:
        raise AssertionError("expected DivergenceError")


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 10**6), st.floats(1e-3, 1e3))
def test_gerschgorin_never_exceeds_smallest_eigenvalue(seed, scale):
    rng = np.random.default_rng(seed)
    J = rng.normal(size=(6, 7)) * scale
    S = J @ J.T
    assert gerschgorin_lower(S) <= np.linalg.eigvalsh(S)[0] * (1 + 1e-12) + 1e-12 * scale**2


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 10**6))
def test_jacobi_eigenvalues_match_numpy(seed):
    rng = np.random.default_rng(seed)
    J = rng.normal(size=(6, 7))
    S = J @ J.T
    w = np.zeros(6)
    sym_eigvals(S.copy(), w, np.zeros(18))
    assert np.allclose(w, np.linalg.eigvalsh(S), rtol=1e-10, atol=1e-12)
    # rank-deficient and repeated eigenvalues too
    for M in (J[:3].T @ J[:3], np.eye(6) * 2.0, np.diag([1.0, 1, 2, 2, 3, 3])):
        m = M.shape[0]
        w = np.zeros(m)
        sym_eigvals(M.copy(), w, np.zeros(3 * m))
        assert np.allclose(w, np.linalg.eigvalsh(M), rtol=1e-10, atol=1e-12)


def test_cholesky_solve_matches_numpy_and_rejects_indefinite():
    rng = np.random.default_rng(2)
    B = rng.normal(size=(7, 7))
    A = B @ B.T + 0.1 * np.eye(7)
    b = rng.normal(size=7)
    x = np.zeros(7)
    assert cholesky_solve(A.copy(), b, x)
    assert np.allclose(x, np.linalg.solve(A, b), atol=1e-10)
    assert not cholesky_solve(-A, b, x)


def test_variable_damping_grows_near_singularity():
    robot = rd.robots.rediestro()
    d = rd.VariableDamping(gain=0.5, maximum=20.0)
    J_good = robot.jacobian(robot.home)
    J_sing = robot.jacobian(np.zeros(7))  # stretched-out configuration
    L = robot.characteristic_length
    assert d.sigma_min(J_sing, L) < d.sigma_min(J_good, L)
    assert d.scalar(J_sing, L) > d.scalar(J_good, L)
    s = np.linalg.svd(np.vstack([J_good[:3] / L, J_good[3:]]), compute_uv=False)[-1]
    assert np.isclose(d.sigma_min(J_good, L), s, rtol=1e-9)
