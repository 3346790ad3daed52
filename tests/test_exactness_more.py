"""More quantities held to an independent reference rather than only checked to be safe
(issue 24, "Tests that would not notice a bug", second pass; tests/test_exactness.py has the
first four). Each test below names the quantity, what the tests checked of it before, and
the reference it is now compared with; scripts/mutate.py has a one-line mutant for each
that the test kills (docs/testing.md, "Mutation run").

* the joint position limit's damper form (never exercised): its bound gain room / zone,
  per joint and side, and the arm closing its room by exactly 1 - dt gain / zone a step;
* the Gerschgorin lower bound (only ever checked to be a lower bound, and 0 on every
  shipped run): equal to lambda_min where the bound is tight; cond_scaled (never checked):
  numpy's SVD;
* the QP's multipliers and ``n_limits`` (never checked), and which pairs got a damper row:
  daqp's duals on the same QP (the relaxed one too), the numpy rows' pairs;
* the dampers' prediction d + dt d_dot (checked to 1 mm, and fed to the reference from the
  controller's own state): the numpy rows' d + dt (r q_dot + u^T v), to rounding;
* ``redundancy verify`` on an edited ``dmin_obstacle`` / ``dmin_self`` (never tried);
* the summary's extremes (only ``> 0``): the extremes of log.csv;
* the LimitWarning's self-penetration depth (only the obstacle's was checked): the log's.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

import redundancy as rd
from redundancy.limits import joint_interval

DT = 0.01


# ------------------------------------------------------------ (a) position limit, damper form
def test_position_limit_damper_form_holds_its_formula_and_is_used_whole():
    """JointPositionLimit(form="damper", gain=xi, zone=z): inside the zone the joint's bound
    is xi room / z (room to the limit less the margin), outside it only the speed limit;
    joint 1 is driven at its upper limit and joint 2 at its lower one, so both sides bind.
    Every step: the compiled interval is min(v, xi room / z) (and its mirror), equal to the
    numpy twin's; the arm takes the whole bound, so inside the zone the room shrinks by
    exactly the factor 1 - dt xi / z a step (the damper's closed form), never reaching 0."""
    robot = rd.robots.panda()
    xi, zone, margin = 0.5, 0.2, 0.05
    lim = rd.JointPositionLimit(form="damper", gain=xi, zone=zone, margin=margin)
    ctrl = rd.Controller(robot, [rd.JointTask([0, 1], [robot.upper[0] + 1.0,
                                                       robot.lower[1] - 1.0],
                                              weight=1e3, gain=10.0)],
                         rd.FixedDamping(1.0), solver="qp",
                         limits=[lim, rd.JointVelocityLimit()])  # fmt: skip
    v = robot.velocity
    q = robot.home.copy()
    q[0] = robot.upper[0] - margin - 0.6
    q[1] = robot.lower[1] + margin + 0.6
    posargs = (*lim.resolve(robot), "damper", xi, zone)
    inside = {0: 0, 1: 0}
    for k in range(250):
        qd = ctrl.step(q, k * DT).copy()
        rows = ctrl.limit_rows()[: robot.n]
        up = robot.upper[0] - margin - q[0]  # room of joint 1 to its upper limit
        dn = q[1] - (robot.lower[1] + margin)  # room of joint 2 to its lower limit
        assert up > 0.0 and dn > 0.0, (k, up, dn)
        want_hi = min(v[0], xi * up / zone) if up < zone else v[0]
        want_lo = max(-v[1], -xi * dn / zone) if dn < zone else -v[1]
        assert rows[0].upper == pytest.approx(want_hi, rel=1e-12), (k, rows[0], up)
        assert rows[1].lower == pytest.approx(want_lo, rel=1e-12), (k, rows[1], dn)
        lo, hi, rel = joint_interval(q, np.zeros(robot.n), DT, posargs, v, None)
        np.testing.assert_allclose([r.lower for r in rows], lo, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose([r.upper for r in rows], hi, rtol=1e-12, atol=1e-15)
        assert not rel.any()
        assert qd[0] == pytest.approx(want_hi, rel=1e-9)  # the arm takes the whole bound
        assert qd[1] == pytest.approx(want_lo, rel=1e-9)
        q_next = q + DT * qd
        for i, room, room_next in ((0, up, robot.upper[0] - margin - q_next[0]),
                                   (1, dn, q_next[1] - (robot.lower[1] + margin))):
            if room < zone and xi * room / zone < v[i]:
                inside[i] += 1
                assert room_next == pytest.approx(room * (1.0 - DT * xi / zone), rel=1e-9)
        q = q_next
    assert min(inside.values()) >= 100  # both sides spent most of the run in the zone


# ------------------------------------------------------------ (b) Gerschgorin, cond_scaled
def _tight(rng, m=6):
    """A symmetric S whose Gerschgorin bound equals its smallest eigenvalue: D ((a + b) I -
    b 1 1^T) D, D a random diagonal of signs; lambda_min = a - (m - 1) b (eigenvector D 1),
    the disc of every row reaching down to exactly there. Positive definite: a > (m-1) b."""
    b = rng.uniform(0.05, 1.0)
    a = (m - 1) * b + rng.uniform(0.01, 2.0)
    D = np.diag(rng.choice([-1.0, 1.0], m))
    return D @ ((a + b) * np.eye(m) - b * np.ones((m, m))) @ D


def test_gerschgorin_bound_is_exact_where_it_is_tight():
    """The bound had only been checked to stay below lambda_min (tests/test_solver.py), and
    it is 0 on every step of the shipped fig3_14_gerschgorin run, so any smaller value
    passed. Where it is tight it must equal numpy's lambda_min: the compiled kernel, and
    the numpy twin's sigma_min (of a J built to have that Gram matrix, lengths scaled by L)
    and damping w = gain / sigma_min."""
    from redundancy.compiled.linalg import gerschgorin_lower

    rng = np.random.default_rng(24)
    L = 0.3
    for _ in range(20):
        S = _tight(rng)
        lam = np.linalg.eigvalsh(S)[0]
        assert lam > 0.0
        assert gerschgorin_lower(S) == pytest.approx(lam, rel=1e-12)
        Js = np.hstack([np.linalg.cholesky(S), np.zeros((6, 1))])  # Js Js^T = S
        J = np.vstack([Js[:3] * L, Js[3:]])
        for bound in ("gerschgorin", "svd"):
            damping = rd.VariableDamping(0.05, 0.0, 1e6, bound=bound)
            assert damping.sigma_min(J, L) == pytest.approx(np.sqrt(lam), rel=1e-12)
            assert damping.scalar(J, L) == pytest.approx(0.05 / np.sqrt(lam), rel=1e-12)


def test_cond_scaled_is_the_scaled_jacobians_condition_number():
    """cond_scaled (never checked): sigma_max / sigma_min of [J_P / L; J_O] by numpy's SVD,
    as cond is of [J_P; J_O]."""
    robot = rd.robots.panda()
    T0 = robot.fk(robot.home)
    path = rd.Path.hold(T0[:3, 3], T0[:3, :3])
    ctrl = rd.Controller(robot, [rd.PositionTask(path), rd.OrientationTask(path)],
                         rd.VariableDamping(0.05, 0.01, 50.0), diagnostics=True)  # fmt: skip
    L = robot.characteristic_length
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = robot.home + rng.normal(size=robot.n) * 0.4
        ctrl.step(q, 0.0)
        J = robot.jacobian(q)
        s = np.linalg.svd(np.vstack([J[:3] / L, J[3:]]), compute_uv=False)
        s1 = np.linalg.svd(J, compute_uv=False)
        assert s[0] / s[-1] > 2.0 and abs(s[0] / s[-1] - s1[0] / s1[-1]) > 0.1
        assert ctrl.value("cond_scaled") == pytest.approx(s[0] / s[-1], rel=1e-9)
        assert ctrl.value("cond") == pytest.approx(s1[0] / s1[-1], rel=1e-9)


# ------------------------------------------------------------ (c) multipliers, n_limits, rows
def _daqp_duals(A, b, lo, hi, C, c_lo):
    """The step's QP by daqp (qpsolvers): (x, multipliers in our sign convention, slacks).
    Ours: A x - b + [I; C]^T lam = 0, so a bound's lam is daqp's z_box and a row's (C x >=
    c_lo, given to daqp as -C x <= -c_lo) is -z. Infeasible: as redundancy.solver.solve_limited
    does, the least slacks first (``least_relaxation``), then the same QP with each relaxed
    row lowered by its slack (and the compiled step's 1e-12 m/s), solved by daqp here; its
    duals are then the step's multipliers, or None where daqp calls that set infeasible."""
    from redundancy.solver import least_relaxation

    qpsolvers = pytest.importorskip("qpsolvers")
    pytest.importorskip("daqp")
    m = C.shape[0]
    kw = dict(solver="daqp", primal_tol=1e-12, dual_tol=1e-12)

    def solve(rhs):
        prob = qpsolvers.Problem(A, -b, -C if m else None, -rhs if m else None, lb=lo, ub=hi)
        return qpsolvers.solve_problem(prob, **kw)

    sol = solve(c_lo)
    if sol.found:
        return sol.x, np.r_[sol.z_box, -sol.z if m else []], np.zeros(m)
    slack, _ = least_relaxation(lo, hi, C, c_lo)
    sol = solve(np.where(slack > 0.0, c_lo - slack - 1e-12, c_lo))
    if not sol.found:
        return None, None, slack
    return sol.x, np.r_[sol.z_box, -sol.z], slack


def test_multipliers_active_count_and_rows_equal_daqp_and_the_numpy_rows():
    """Each LimitRow's multiplier and ``n_limits`` (the limits active at the solution) had
    never been compared with anything, nor which pairs a damper row names. On crossing
    scenes with a tight speed limit (0.5 rad/s: about a third of the steps relaxed): every
    q_dot equals daqp's on the same QP (a relaxed step's: least slacks, then the objective);
    where no row was relaxed every multiplier equals daqp's dual and n_limits is the number
    of daqp's nonzero duals; the rows are the numpy rows' pairs, in order, with their
    distances."""
    from redundancy.limits.obstacles import obstacle_rows
    from redundancy.limits.self_collision import self_rows
    from redundancy.random_scenes import crossing_scene
    from redundancy.solver import limited_problem

    robot = rd.robots.panda()
    obs, slf = rd.ObstacleLimit(), rd.SelfCollisionLimit()
    limits = [rd.JointPositionLimit(), rd.JointVelocityLimit(np.full(robot.n, 0.5)),
              rd.JointAccelerationLimit(), obs, slf]  # fmt: skip
    damp = rd.FixedDamping(1.0)
    seen = {"steps": 0, "relaxed": 0, "relaxed compared": 0, "no daqp": 0, "joint": 0,
            "obstacle": 0, "self rows": 0}
    for seed in range(2):
        scene = crossing_scene(robot, seed, speed=(0.2, 0.4))
        ctrl = rd.Controller(robot, scene.tasks, damp, solver="qp", limits=limits)
        q = robot.home.copy()
        for k in range(150):
            t = k * DT
            ctrl.update_obstacles(t)
            prev, obst, pred = ctrl.qd.copy(), ctrl.obst.copy(), ctrl.predicted_distances(t)
            qd = ctrl.step(q, t).copy()
            cfg = rd.Configuration(robot, q)
            A, b, lo, hi, C, c_lo, _ = limited_problem(cfg, scene.tasks, damp, t, limits,
                                                       qd_prev=prev, obst=obst, predicted=pred)
            x, lam, slack = _daqp_duals(A, b, lo, hi, C, c_lo)
            rows = ctrl.limit_rows()
            seen["relaxed"] += slack.max(initial=0.0) > 0.0
            if x is None:  # daqp calls the relaxed set infeasible: no duals to compare
                seen["no daqp"] += 1
                q += DT * qd
                continue
            info = [("obstacle", j, kk, d) for j, kk, d in obstacle_rows(cfg, obst, obs)[2]]
            info += [("self", a, bb, d) for a, bb, d in self_rows(cfg, slf)[2]]
            assert [(r.kind, r.i, r.j) for r in rows[robot.n:]] == [i[:3] for i in info]
            np.testing.assert_allclose([r.value for r in rows[robot.n:]],
                                       [i[3] for i in info], rtol=0, atol=1e-12)
            assert np.max(np.abs(qd - x)) <= 1e-6 * max(1.0, float(np.max(np.abs(x))))
            # a relaxed step's rows are lowered to their least slacks, where the feasible set
            # is degenerate and the multipliers not unique: compare those where they are
            if slack.max(initial=0.0) == 0.0:
                scale = max(1.0, float(np.max(np.abs(lam))))
                mult = np.array([r.multiplier for r in rows])
                assert np.max(np.abs(mult - lam)) <= 1e-6 * scale, (seed, k, mult, lam)
                assert ctrl.value("n_limits") == np.count_nonzero(lam), (seed, k)
            seen["steps"] += 1
            seen["relaxed compared"] += slack.max(initial=0.0) > 0.0
            for r in rows:
                if r.kind != "self":
                    seen[r.kind] += r.multiplier != 0.0
            seen["self rows"] += sum(r.kind == "self" for r in rows)
            q += DT * qd
    # joint and obstacle limits active (the self rows built, not active), and the relaxed
    # QP's duals compared too
    assert seen["relaxed compared"] >= 30 and min(seen["joint"], seen["obstacle"]) >= 100, seen
    assert seen["no daqp"] <= seen["relaxed"] // 4, seen
    assert seen["self rows"] >= 100, seen


# ------------------------------------------------------------ (d) the dampers' prediction
def test_damper_prediction_is_d_plus_dt_d_dot_of_the_numpy_rows():
    """The prediction each step stores for the next one's correction had been checked to
    1 mm of the next distance only (test_damper_correction.py), and the reference QP is fed
    the controller's own (predicted_distances), so the twins cannot disagree on it. Against
    the numpy rows at the same q (r by finite differences, test_limits.py): every slot with
    a row predicts d + dt (r q_dot + u^T v), the obstacle's velocity fed forward, obstacle
    and self pairs alike, to rounding; every slot without a row is NaN."""
    from redundancy.limits.obstacles import obstacle_rows
    from redundancy.limits.self_collision import self_rows
    from redundancy.random_scenes import crossing_scene

    robot = rd.robots.panda()
    obs, slf = rd.ObstacleLimit(), rd.SelfCollisionLimit()
    limits = [rd.JointPositionLimit(), rd.JointVelocityLimit(), obs, slf]
    m = robot.bodies.shape[0]
    slot = {(int(a), int(b)): p for p, (a, b) in enumerate(robot.self_pairs)}
    seen = {"obstacle": 0, "self": 0, "feed_forward": 0.0}
    for seed in range(2):
        scene = crossing_scene(robot, seed, speed=(0.2, 0.4))
        ctrl = rd.Controller(robot, scene.tasks, rd.FixedDamping(1.0), solver="qp",
                             limits=limits)  # fmt: skip
        no = ctrl.obst.shape[0]
        q = robot.home.copy()
        for k in range(150):
            t = k * DT
            ctrl.update_obstacles(t)
            obst = ctrl.obst.copy()
            qd = ctrl.step(q, t).copy()
            pred = ctrl.predicted_distances(t + DT)
            cfg = rd.Configuration(robot, q)
            want = np.full(pred.shape, np.nan)
            Co, lo_o, info = obstacle_rows(cfg, obst, obs)
            for r, (j, kk, d) in enumerate(info):
                ff = float(obs.lower_bound(d)) - lo_o[r]  # u^T v, as the row carries it
                want[j * no + kk] = d + DT * (Co[r] @ qd + ff)
                seen["obstacle"] += 1
                seen["feed_forward"] = max(seen["feed_forward"], DT * abs(ff))
            Cs, _, sinfo = self_rows(cfg, slf)
            for r, (a, b, d) in enumerate(sinfo):
                want[m * no + slot[(a, b)]] = d + DT * (Cs[r] @ qd)
                seen["self"] += 1
            np.testing.assert_array_equal(np.isnan(pred), np.isnan(want))
            np.testing.assert_allclose(pred, want, rtol=0, atol=1e-14)
            q += DT * qd
    assert seen["obstacle"] >= 300 and seen["self"] >= 300, seen
    assert seen["feed_forward"] > 1e-3, seen  # the obstacle's motion counted: mm a step


# ------------------------------------------------------------ (e) verify, (f) the summary
@pytest.fixture(scope="module")
def moca_run(tmp_path_factory):
    """1.2 s of panda_moca_w1e4 (a ball coming at the elbow; variable damping here, so that
    W_v and cond_scaled move), run and verified once as ``redundancy run --verify`` does,
    no figures: 40 steps with the ball closer than exact_below, 81 farther, and the self
    pairs closer at every step."""
    pytest.importorskip("pinocchio")
    pytest.importorskip("coal")
    import redundancy.outputs.plots as plots
    from redundancy.cli import main
    from redundancy.reproduce import scenario_dir

    base = tmp_path_factory.mktemp("moca")
    text = (scenario_dir() / "panda_moca_w1e4.toml").read_text()
    text = text.replace("duration = 4.0", "duration = 1.2", 1)
    text = text.replace('mode = "fixed"\nvalue = 1.0',
                        'mode = "variable"\ngain = 0.05\nminimum = 0.01\nmaximum = 5.0', 1)
    assert 'mode = "variable"' in text
    f = base / "moca.toml"
    f.write_text(text)
    mp = pytest.MonkeyPatch()
    mp.setattr(plots, "plot_run", lambda *a, **k: [])
    try:
        code = main(["run", str(f), "--out", str(base / "run"), "--quiet", "--no-replay",
                     "--verify"])  # fmt: skip
    finally:
        mp.undo()
    assert code == 0
    report = json.loads((base / "run" / "verify.json").read_text())
    assert report["ok"], report["line"]
    d = report["distances"]
    assert d["obstacle"]["exact_steps"] >= 20 and d["obstacle"]["bounded_steps"] >= 20
    assert d["self"]["exact_steps"] >= 20
    return base / "run"


def _edit_log(out, column, pick, delta):
    """Add ``delta`` to ``column`` of log.csv at the 10th data row whose value satisfies
    ``pick``; returns the value before."""
    lines = (out / "log.csv").read_text().splitlines(keepends=True)
    head = lines[0].strip().split(",")
    col = head.index(column)
    data = [i for i, ln in enumerate(lines) if i > 0 and ln[:1].isdigit()
            and pick(float(ln.split(",")[col]))]  # fmt: skip
    assert len(data) >= 10
    row = lines[data[9]].rstrip("\n").split(",")
    old = float(row[col])
    row[col] = repr(old + delta)
    lines[data[9]] = ",".join(row) + "\n"
    (out / "log.csv").write_text("".join(lines))
    return old


@pytest.mark.parametrize("column, where", [("dmin_obstacle", "exact"),
                                           ("dmin_obstacle", "bounded"),
                                           ("dmin_self", "exact")])  # fmt: skip
def test_verify_disagrees_on_an_edited_distance(moca_run, tmp_path, capsys, column, where):
    """One logged smallest distance raised by 10 um (five times the tolerance): where it is
    exact (below exact_below) coal's distance differs by 10 um; where the log holds a lower
    bound it now exceeds coal's. Either must make verify disagree, for the obstacle column
    and the self column alike, with the kinematics, Euler and the other column agreeing."""
    from test_exactness import _copy, _disagrees

    out = _copy(moca_run, tmp_path)
    exact = 0.1  # the controller's exact_below (m)
    pick = (lambda d: d < exact - 0.01) if where == "exact" else (lambda d: d > exact + 0.01)
    _edit_log(out, column, pick, 1e-5)
    r = _disagrees(out, capsys)
    kind, other = ("obstacle", "self") if column == "dmin_obstacle" else ("self", "obstacle")
    d = r["distances"]
    if where == "exact":
        assert d[kind]["max_abs_diff_m"] == pytest.approx(1e-5, rel=1e-3)
        assert d[kind]["bound_violations"] == 0
    else:
        assert d[kind]["bound_violations"] == 1 and d[kind]["max_abs_diff_m"] <= 1e-9
    assert d[other]["max_abs_diff_m"] <= 1e-9 and d[other]["bound_violations"] == 0
    assert r["kinematics"]["max_position_diff_m"] <= 1e-9 and r["euler_max_residual_rad"] <= 1e-12


def test_summary_extremes_are_the_logs(moca_run):
    """summary.json's extremes had only been checked to be positive (test_examples.py):
    each must be the extreme of its column over every row of log.csv, the final values its
    last row."""
    from redundancy.outputs.log import read_log

    s = json.loads((moca_run / "summary.json").read_text())
    log = read_log(moca_run / "log.csv")
    n = rd.robots.panda().n

    def col(name):
        v = np.asarray(log[name], float)
        return v[~np.isnan(v)]

    assert s["steps"] == len(log["t"]) == 121
    for key, name, f in [("max_ep_norm_m", "ep_norm", np.max), ("max_eo_norm_rad", "eo_norm",
                         np.max), ("max_cond", "cond", np.max),
                         ("max_cond_scaled", "cond_scaled", np.max), ("max_wv", "wv", np.max),
                         ("min_dmin_obstacle_m", "dmin_obstacle", np.min),
                         ("min_dmin_self_m", "dmin_self", np.min),
                         ("max_qd_norm", "qd_norm", np.max)]:  # fmt: skip
        assert col(name).size and s[key] == float(f(col(name))), (key, s[key])
    assert s["q_min_rad"] == [float(col(f"q{i + 1}").min()) for i in range(n)]
    assert s["q_max_rad"] == [float(col(f"q{i + 1}").max()) for i in range(n)]
    assert s["final_ep_norm_m"] == float(log["ep_norm"][-1])
    assert s["final_eo_norm_rad"] == float(log["eo_norm"][-1])
    # the columns move and differ, so a wrong column or the wrong extreme shows
    assert abs(col("dmin_obstacle").min() - col("dmin_self").min()) > 1e-3
    assert col("wv").min() < col("wv").max()
    assert np.count_nonzero(np.array(s["q_min_rad"]) < np.array(s["q_max_rad"])) >= 3
    assert s["penetration"] is False and s["joint_limit_passes"] == []


# ------------------------------------------------------------ (g) the LimitWarning's numbers
def test_self_penetration_warning_gives_the_self_depth():
    """The LimitWarning's depth had been checked for an obstacle only
    (test_limit_warning.py). sca_off drives REDIESTRO's hand into its own links (no
    obstacles): one warning, giving the deepest self overlap of the log to 0.1 mm, and no
    obstacle part."""
    from redundancy.reproduce import scenario_dir

    sc = rd.load_scenario(scenario_dir() / "sca_off.toml")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = sc.run()
    caught = [w for w in caught if issubclass(w.category, rd.LimitWarning)]
    depth = float(np.nanmin(res.columns["dmin_self"]))
    assert res.completed and depth < -0.005
    assert len(caught) == 1
    msg = str(caught[0].message)
    assert f"the arm penetrated (self {1e3 * depth:.1f} mm)" in msg, msg
    assert "obstacle" not in msg
