"""Tests that kill realistic one-line bugs no other test noticed (issue 14; scripts/mutate.py,
docs/testing.md). Each compares against an independent reference: a closed form, numpy's
SVD, finite differences of the logged run, or the plain-numpy task solve."""

import tomllib

import numpy as np
import pytest

import redundancy as rd
from redundancy.compiled.pose import SEG, desired_into
from redundancy.reference import pose as rpose
from redundancy.reproduce import scenario_dir
from redundancy.scenario import build_scenario
from redundancy.tasks.schedule import smoothstep


@pytest.fixture(scope="module")
def arm():
    return rd.robots.rediestro()


def _smooth(x):
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)  # the schedule's closed form, written out here


# ------------------------------------------------------------------ joint-limit task
@pytest.mark.parametrize("side", ["lower", "upper"])
def test_joint_limit_rate_closed_form_on_both_sides(arm, side):
    """Alone with W_v = d I, the JLA task gives A = d I + w e_i e_i^T, b_i = w K depth, so
    q_dot_i = w K depth / (d + w) with depth = (edge - q_i) and w = w_max s(|depth| / beta);
    the other joints stay still. Upper side: depth < 0, the joint is pushed down."""
    lo, hi, beta, wmax, K, d = arm.home - 0.5, arm.home + 0.5, 0.2, 40.0, 3.0, 2.0
    task = rd.JointLimitTask(lo, hi, beta, wmax, K)
    ctrl = rd.Controller(arm, [task], rd.FixedDamping(d))
    i = 2
    q = arm.home.copy()
    if side == "lower":
        q[i] = lo[i] + 0.05  # 0.15 rad into the 0.2 rad zone
        depth = lo[i] + beta - q[i]
    else:
        q[i] = hi[i] - 0.05
        depth = hi[i] - beta - q[i]
    assert (depth > 0) == (side == "lower") and abs(abs(depth) - 0.15) < 1e-12
    w = wmax * _smooth(abs(depth) / beta)
    expect = np.zeros(arm.n)
    expect[i] = w * K * depth / (d + w)
    qd = ctrl.step(q, 0.0).copy()
    ref = rd.solve(rd.Configuration(arm, q), [task], rd.FixedDamping(d))
    for got in (qd, ref):
        assert np.allclose(got, expect, rtol=0, atol=1e-13), (side, got, expect)
    assert np.sign(qd[i]) == (1 if side == "lower" else -1)
    (con,) = ctrl.active()
    assert np.isclose(con.h, depth, atol=1e-15) and np.isclose(con.w, w, rtol=1e-14)


def test_shipped_upper_limit_scenario_stays_inside(runs):
    """panda_jla_on drives a joint towards its upper limit: with the task on it stays below."""
    raw = tomllib.loads((scenario_dir() / "panda_jla_on.toml").read_text())
    s = build_scenario(raw, base_dir=scenario_dir())
    (jl,) = [t for t in s.controller.tasks if isinstance(t, rd.JointLimitTask)]
    cols = runs("panda_jla_on")
    for i in np.flatnonzero(jl.weight > 0):
        q = cols[f"q{i + 1}"]
        assert q.max() <= jl.upper[i] and q.min() >= jl.lower[i], i


# ------------------------------------------------------------------ damping
def _position_closed_form(arm, q, t, path, W, K, D):
    """q_dot = (J_P^T W J_P + D)^-1 J_P^T W (v_d + K (p_d - p)) for a position task alone."""
    J = arm.jacobian(q)[:3]
    pd, _, vd, _ = path(t)
    e = pd - arm.fk(q)[:3, 3]
    Wm = np.diag(W)
    return np.linalg.solve(J.T @ Wm @ J + D, J.T @ Wm @ (vd + K * e))


def _moving_path(arm):
    T0 = arm.fk(arm.home)
    return rd.Path.linear(T0[:3, 3], T0[:3, :3], T0[:3, 3] + [0.1, -0.2, 0.05], T0[:3, :3], 2.0)


def test_per_joint_fixed_damping_is_applied_in_joint_order(arm):
    path = _moving_path(arm)
    W, K = np.array([50.0, 80.0, 120.0]), 4.0
    value = np.array([0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0])  # far from symmetric
    task = rd.PositionTask(path, W, K)
    ctrl = rd.Controller(arm, [task], rd.FixedDamping(value))
    q, t = arm.home + 0.05, 0.7
    expect = _position_closed_form(arm, q, t, path, W, K, np.diag(value))
    qd = ctrl.step(q, t).copy()
    ref = rd.solve(rd.Configuration(arm, q), [task], rd.FixedDamping(value), t)
    scale = np.abs(expect).max()
    assert np.allclose(qd, expect, rtol=0, atol=1e-11 * scale)
    assert np.allclose(ref, expect, rtol=0, atol=1e-11 * scale)
    assert np.isclose(ctrl.value("wv"), value.max())


@pytest.mark.parametrize("bound", ["svd"])  # the Gerschgorin bound gives w_max here
def test_variable_damping_floor_binds(arm, bound):
    """With a tiny gain c, c / sigma_min is far below the floor: W_v = minimum I exactly."""
    path = _moving_path(arm)
    W, K, floor = np.array([50.0, 80.0, 120.0]), 4.0, 3.0
    damping = rd.VariableDamping(1e-9, floor, 100.0, bound=bound)
    task = rd.PositionTask(path, W, K)
    ctrl = rd.Controller(arm, [task], damping)
    q, t = arm.home + 0.05, 0.7
    L = arm.characteristic_length
    J = arm.jacobian(q)
    smin = np.linalg.svd(np.vstack([J[:3] / L, J[3:]]), compute_uv=False)[-1]
    assert 1e-9 / smin < floor  # the floor is what binds
    expect = _position_closed_form(arm, q, t, path, W, K, floor * np.eye(arm.n))
    qd = ctrl.step(q, t).copy()
    assert ctrl.value("wv") == floor
    assert damping.scalar(J, L) == floor
    ref = rd.solve(rd.Configuration(arm, q), [task], damping, t)
    scale = np.abs(expect).max()
    assert np.allclose(qd, expect, rtol=0, atol=1e-11 * scale)
    assert np.allclose(ref, expect, rtol=0, atol=1e-11 * scale)


# ------------------------------------------------------------------ path lookup
def test_path_lookup_at_segment_boundaries():
    """At t = t_k exactly the next segment's rate is already on (closed form), compiled and
    numpy alike; just before it the previous segment's."""
    R = np.eye(3)
    times = [0.0, 1.0, 2.5, 3.0]
    pts = np.array([[0.0, 0, 0], [0.1, 0, 0], [0.1, 0.3, 0], [0.1, 0.3, -0.2]])
    path = rd.Path.waypoints(times, pts, [R] * 4)
    pd, Rd, vd, wd = np.empty(3), np.empty((3, 3)), np.empty(3), np.empty(3)
    assert path.segments.shape == (3, SEG)
    for k in range(1, 3):
        v_next = (pts[k + 1] - pts[k]) / (times[k + 1] - times[k])
        v_prev = (pts[k] - pts[k - 1]) / (times[k] - times[k - 1])
        for t, v in ((times[k], v_next), (np.nextafter(times[k], -1.0), v_prev)):
            desired_into(path.segments, t, pd, Rd, vd, wd)
            assert np.allclose(vd, v, rtol=0, atol=1e-12), (k, t, vd, v)
            assert np.allclose(pd, pts[k], atol=1e-12)
            assert np.allclose(rpose.desired(path.segments, t)[2], v, rtol=0, atol=1e-12)
    desired_into(path.segments, 3.0, pd, Rd, vd, wd)  # the end: at rest
    assert np.allclose(vd, 0.0) and np.allclose(pd, pts[-1])


# ------------------------------------------------------------------ logged runs
def test_logged_run_is_explicit_euler_with_dt(arm):
    """q_{k+1} - q_k = dt q_dot_k on the log itself (0.5 % off is a wrong step)."""
    path = _moving_path(arm)
    ctrl = rd.Controller(arm, [rd.PositionTask(path, 100.0, 5.0)], rd.FixedDamping(1.0))
    dt = 0.01
    res = rd.simulate(ctrl, arm.home, 0.2, dt)
    q = np.stack([res.columns[f"q{i + 1}"] for i in range(arm.n)], axis=1)
    qd = np.stack([res.columns[f"qd{i + 1}"] for i in range(arm.n)], axis=1)
    assert len(q) == 21 and np.abs(qd).max() > 1e-3
    assert np.allclose(np.diff(res.t), dt, rtol=0, atol=1e-15)
    assert np.allclose(np.diff(q, axis=0), dt * qd[:-1], rtol=0, atol=1e-14)


def test_logged_sigma_min_is_the_scaled_jacobians(arm):
    path = _moving_path(arm)
    damping = rd.VariableDamping(0.05, 0.01, 50.0)
    ctrl = rd.Controller(arm, [rd.PositionTask(path, 100.0, 5.0)], damping)
    res = rd.simulate(ctrl, arm.home + 0.1, 0.05, 0.01)
    L = arm.characteristic_length
    for k in range(len(res)):
        q = np.array([res.columns[f"q{i + 1}"][k] for i in range(arm.n)])
        J = arm.jacobian(q)
        s = np.linalg.svd(np.vstack([J[:3] / L, J[3:]]), compute_uv=False)
        assert np.isclose(res.columns["sigma_min"][k], s[-1], rtol=1e-9, atol=0)
        w = min(max(0.05 / s[-1], 0.01), 50.0)
        assert np.isclose(res.columns["wv"][k], w, rtol=1e-9)


# ------------------------------------------------------------------ orientation, sin form
def test_orientation_sin_form_twin_and_closed_form(arm):
    """The default e_O = k sin(phi) = 1/2 sum_i n_i x n_d,i (book eq. 3.3.6), compiled and
    numpy, against the cross-product form computed here."""
    T0 = arm.fk(arm.home)
    Rz = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])
    path = rd.Path.linear(T0[:3, 3], T0[:3, :3], T0[:3, 3], T0[:3, :3] @ Rz, 2.0)
    tasks = [rd.PositionTask(path, [100.0, 200.0, 300.0], 5.0),
             rd.OrientationTask(path, [5.0, 10.0, 20.0], 4.0)]  # form="sin", the default
    assert tasks[1].form == "sin"
    ctrl = rd.Controller(arm, tasks, rd.FixedDamping(np.linspace(0.5, 2.0, arm.n)))
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, t = arm.home + rng.normal(size=arm.n) * 0.2, rng.uniform(0.2, 1.8)
        qd = ctrl.step(q, t).copy()
        cfg = rd.Configuration(arm, q)
        ref = rd.solve(cfg, tasks, rd.FixedDamping(np.linspace(0.5, 2.0, arm.n)), t)
        assert np.allclose(qd, ref, rtol=0, atol=1e-12 * max(1.0, np.abs(ref).max()))
        R, Rd = arm.fk(q)[:3, :3], path(t)[1]
        e = 0.5 * sum(np.cross(R[:, i], Rd[:, i]) for i in range(3))
        assert np.linalg.norm(e) > 1e-2
        assert np.allclose(ctrl.orientation_error, e, atol=1e-14)
        assert np.allclose(tasks[1].error(cfg, t), e, atol=1e-14)


# ------------------------------------------------------------------ scenario conversions
def test_mm_weights_scale_by_1e6_and_lengths_by_1e3():
    raw = tomllib.loads((scenario_dir() / "soca_on.toml").read_text())
    assert raw["units"] == "mm"
    s = build_scenario(raw)
    pos = next(t for t in s.controller.tasks if isinstance(t, rd.PositionTask))
    obs = next(t for t in s.controller.tasks if isinstance(t, rd.ObstacleTask))
    assert np.allclose(pos.weight, raw["tasks"]["position"]["weight"] * 1e6, rtol=1e-15)
    assert np.isclose(obs.weight, raw["tasks"]["obstacles"]["weight"] * 1e6, rtol=1e-15)
    ob = raw["obstacles"][0]
    assert np.allclose(obs.obstacles[0].row[1:4], np.array(ob["center"]) * 1e-3, rtol=1e-15)
    assert np.isclose(obs.obstacles[0].soi_row[7], (ob["radius"] + ob["soi_margin"]) * 1e-3)


def test_gain_dt_boundary_is_refused_at_exactly_two():
    """K dt = 2 exactly is the first unstable gain (|1 - K dt| = 1 never decays)."""
    raw = tomllib.loads((scenario_dir() / "fig3_13abc.toml").read_text())
    raw["tasks"]["position"]["gain"] = 200.0  # 200 * 0.01 == 2.0 exactly in binary
    assert 200.0 * raw["dt"] == 2.0
    with pytest.raises(rd.ScenarioError, match=r"^tasks\.position\.gain: "):
        build_scenario(raw)


def test_smoothstep_matches_closed_form():
    for x in np.linspace(-0.5, 1.5, 41):
        assert smoothstep(x) == pytest.approx(_smooth(x), abs=1e-15)
