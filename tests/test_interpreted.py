"""The interpreted first run (redundancy.compiled.interpreted and warmup): the compiled
layer's own source run by the interpreter gives the compiled kernels' results, and on a cold
cache a program steps at once on it while a background process compiles, then switches."""

from __future__ import annotations

import inspect
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import redundancy as rd
from redundancy.compiled import interpreted
from redundancy.compiled.distance import CAPSULE, CYLINDER, SPHERE, prim_distance


def _readme_controller(robot, solver="qp"):
    T0 = robot.fk(robot.home)
    path = rd.Path.linear(T0[:3, 3], T0[:3, :3], T0[:3, 3] + [0.1, 0.2, -0.1], T0[:3, :3], 2.0)
    ball = rd.MovingObstacle(rd.geometry.Sphere([0.3, 0.4, 0.5], 0.07), soi_margin=0.03,
                             motion=rd.Linear([0.0, -0.2, 0.0]))  # fmt: skip
    tasks = [rd.PositionTask(path), rd.OrientationTask(path),
             rd.JointLimitTask(robot.lower, robot.upper, buffer=0.15),
             rd.ObstacleTask([ball], schedule="smooth"),
             rd.SelfCollisionTask(margin=0.04)]  # fmt: skip
    return rd.Controller(robot, tasks, rd.VariableDamping(0.5, 20.0), solver=solver)


def _cylinder_controller():
    """REDIESTRO (flat cylinders: the GJK/EPA code) past a standing cylinder, WDLS, JLA."""
    robot = rd.robots.rediestro()
    T0 = robot.fk(robot.home)
    path = rd.Path.linear(T0[:3, 3], T0[:3, :3], T0[:3, 3] + [0.15, -0.1, 0.1], T0[:3, :3], 1.5)
    p = T0[:3, 3] + [0.12, -0.05, 0.0]
    post = rd.MovingObstacle(rd.geometry.Cylinder(p - [0, 0, 0.3], p + [0, 0, 0.3], 0.05),
                             soi_margin=0.1)  # fmt: skip
    tasks = [rd.PositionTask(path), rd.OrientationTask(path),
             rd.JointLimitTask(robot.lower, robot.upper), rd.ObstacleTask([post]),
             rd.SelfCollisionTask()]  # fmt: skip
    return rd.Controller(robot, tasks, rd.FixedDamping(0.05), diagnostics=True)


def _stack_controller():
    """The README's QP scene with a task stack on three levels: two frame tasks (links 3 and
    5) and a posture task below the pose (the task table and the lower levels' code)."""
    robot = rd.robots.panda()
    base = _readme_controller(robot, "qp")
    F = robot.frames(robot.home)
    extra = [rd.FrameTask(target=F[3], link=3, position_weight=1e4, priority=1),
             rd.FrameTask(target=F[5], link=5, position_weight=1e4, priority=1),
             rd.PostureTask(priority=2)]  # fmt: skip
    return rd.Controller(robot, base.tasks + extra, base.damping, solver="qp")


def _twin_run(ctrl, q0, steps, dt=0.01):
    """Step the compiled controller and the interpreted step on a copy of its buffers from
    the same start; returns the largest difference of q_dot and of every output."""
    tw_step = interpreted.module("step").step
    tw_move = interpreted.module("motion").move_all
    buf, idx = ctrl._buf.copy(), ctrl._idx.copy()
    obst = ctrl.obst.copy()  # the twin's obstacles, moved by the twin's own motion kernel
    q, q2 = q0.copy(), q0.copy()
    n = ctrl.robot.n
    out = slice(int(idx[12]), int(idx[12]) + ctrl.out.size)  # I_OUT
    ob = slice(int(idx[9]), int(idx[9]) + ctrl.obst.size)  # I_OBST
    worst_qd = worst_out = 0.0
    for k in range(steps):
        t = dt * k
        ctrl.update_obstacles(t)
        qd = ctrl.step(q, t).copy()
        if ctrl._motions is not None and obst.size:
            interpreted.call(tw_move, obst, *ctrl._motions, t, np.zeros(8))
            buf[ob] = obst.ravel()
        status = interpreted.call(tw_step, buf, idx, q2, t)
        assert status == 0
        qd2 = buf[out][:n]
        scale = 1.0 + np.max(np.abs(qd))
        worst_qd = max(worst_qd, float(np.max(np.abs(qd - qd2))) / scale)
        a, b = ctrl._buf[out], buf[out]
        same_nan = np.isnan(a) == np.isnan(b)
        assert same_nan.all(), f"step {k}: NaN in one output only"
        fin = np.isfinite(a) & np.isfinite(b)
        assert np.array_equal(a[~fin & ~np.isnan(a)], b[~fin & ~np.isnan(b)])  # same infinities
        worst_out = max(worst_out, float(np.max(np.abs(a[fin] - b[fin]) / (1 + np.abs(a[fin])))))
        q += dt * qd
        q2 += dt * qd2
    return worst_qd, worst_out, float(np.max(np.abs(q - q2)))


@pytest.mark.parametrize(
    "make",
    [
        lambda: _readme_controller(rd.robots.panda(), "qp"),
        lambda: _readme_controller(rd.robots.panda(), "wdls"),
        _cylinder_controller,
        _stack_controller,
    ],
    ids=["readme-qp", "readme-wdls", "rediestro-cylinder", "stack-qp"],
)
def test_interpreted_step_equals_the_compiled_step(make):
    # the twin really is interpreted (a loader that handed back numba's kernels would pass)
    for mod, name in (("step", "step"), ("stages.obstacles", "obstacle_distances"),
                      ("qp", "solve_qp"), ("views", "view2")):  # fmt: skip
        assert inspect.isfunction(getattr(interpreted.module(mod), name)), (mod, name)
    ctrl = make()
    worst_qd, worst_out, dq = _twin_run(ctrl, ctrl.robot.home.copy(), 120)
    assert worst_qd < 1e-9 and worst_out < 1e-9 and dq < 1e-9, (worst_qd, worst_out, dq)
    # the scene did something: the limits or the obstacle rows took part
    assert ctrl.value("n_active") + ctrl.value("n_limits") >= 1 or ctrl.value("dmin_obstacle") < 0.2


def test_interpreted_distance_equals_the_compiled_kernel():
    """Every pair kind, the GJK/EPA cylinder pairs included, overlapping or apart."""
    tw = interpreted.module("distance").prim_distance
    assert inspect.isfunction(tw) and inspect.isfunction(interpreted.module("distance")._gjk_epa)
    rng = np.random.default_rng(3)
    kinds = (SPHERE, CAPSULE, CYLINDER)
    worst, overlapping = 0.0, 0
    for _ in range(300):
        rows = []
        for _side in range(2):
            p0 = rng.uniform(-0.2, 0.2, 3)
            kind = kinds[rng.integers(3)]
            p1 = p0 if kind == SPHERE else p0 + rng.normal(0, 0.15, 3)
            rows.append(np.r_[kind, p0, p1, rng.uniform(0.02, 0.12)])
        a, b = rows
        o1, o2 = np.zeros(10), np.zeros(10)
        h1 = prim_distance(a, b, o1)
        h2 = interpreted.call(tw, a, b, o2)
        worst = max(worst, abs(h1 - h2), float(np.max(np.abs(o1 - o2))))
        overlapping += h1 < 0
    assert worst < 1e-9, worst
    assert 20 < overlapping < 280  # both sides of contact were tried


def test_an_intrinsic_without_a_python_twin_is_named():
    def _new_intrinsic(typingctx, n):
        return None

    with pytest.raises(ImportError, match="_new_intrinsic"):
        interpreted._intrinsic(_new_intrinsic)


COLD = textwrap.dedent(
    """
    import json, subprocess, sys, time
    import numpy as np
    import redundancy as rd
    from redundancy.compiled import warmup
    sys.path.insert(0, {tests!r})
    from test_interpreted import _readme_controller
    t0 = time.perf_counter()
    robot = rd.robots.panda()
    ctrl = _readme_controller(robot)
    q = robot.home.copy()
    qs = []
    for k in range(60):
        ctrl.update_obstacles(0.01 * k)
        q += 0.01 * ctrl.step(q, 0.01 * k)
        qs.append(q.copy())
    first = time.perf_counter() - t0
    interp = warmup.interpreting()
    # a second program meanwhile: it waits for this compile instead of starting its own
    code = "from redundancy.compiled import warmup as w; print(w.TWIN, w._tw['proc'] is None)"
    other = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout
    while warmup.interpreting() and time.perf_counter() - t0 < 800:
        time.sleep(0.5)
    switched = ctrl._kern is None and not warmup.interpreting()
    ctrl.step(q, 0.6)
    compiled = ctrl._kern is not None
    while warmup.run_pending() and time.perf_counter() - t0 < 900:
        time.sleep(0.5)  # leave no compile behind
    print(json.dumps({{"qs": np.array(qs).tolist(), "interp": interp, "other": other.split(),
                      "switched": switched, "compiled": compiled, "first": first,
                      "pending": warmup.run_pending()}}))
    """
)


@pytest.mark.skipif(sys.platform == "win32", reason="the compile lock needs flock")
def test_a_cold_first_run_steps_at_once_then_switches_to_the_compiled_kernels(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env["REDUNDANCY_FIRST_RUN"] = "interpret"
    env.pop("REDUNDANCY_BACKGROUND_COMPILE", None)
    code = COLD.format(tests=os.path.dirname(__file__))
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=1200)  # fmt: skip
    assert run.returncode == 0, run.stderr[-3000:]
    res = json.loads(run.stdout.strip().splitlines()[-1])
    assert res["interp"], "a cold cache did not run interpreted"
    assert res["other"] == ["True", "True"], res["other"]  # one compile for both programs
    assert res["switched"] and res["compiled"] and not res["pending"], res
    assert "meanwhile the same kernels run in the interpreter" in run.stderr
    assert "compiled from here on" in run.stderr
    # the interpreted steps are the compiled steps' (this process: compiled, cached)
    ctrl = _readme_controller(rd.robots.panda())
    q = ctrl.robot.home.copy()
    for k, q_cold in enumerate(res["qs"]):
        ctrl.update_obstacles(0.01 * k)
        q += 0.01 * ctrl.step(q, 0.01 * k)
        assert np.max(np.abs(q - q_cold)) < 1e-9, k
    # the next program finds the kernels cached: compiled from the start, nothing said
    again = subprocess.run(
        [sys.executable, "-c", "from redundancy.compiled import warmup as w; "
         "import redundancy as rd; rd.robots.panda(); print(w.TWIN, w.interpreting())"],
        env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert again.returncode == 0 and again.stdout.split() == ["False", "False"], again
    assert "redundancy:" not in again.stderr, again.stderr


class _Proc:
    """A child process as far as warmup looks at it: its exit code, None while it runs."""

    def __init__(self, rc):
        self.rc = rc

    def poll(self):
        return self.rc


def _twin_state(monkeypatch, proc):
    from redundancy.compiled import warmup as w

    for key, value in dict(proc=proc, t0=1.0, next=0.0, said=True, retried=False).items():
        monkeypatch.setitem(w._tw, key, value)
    monkeypatch.setattr(w, "TWIN", True)
    monkeypatch.setattr(w, "_compiling", lambda: False)
    return w


def test_a_background_compile_that_dies_is_retried_once_then_compiled_here(monkeypatch, capsys):
    w = _twin_state(monkeypatch, _Proc(1))  # it died before the kernels were cached
    monkeypatch.setattr(w, "_ready_cached", lambda: False)
    spawned = []
    monkeypatch.setattr(w, "_start_child", lambda: spawned.append(_Proc(None)) or spawned[-1])
    fn, compiled = w.kernel("distance", "prim_distance")
    assert not compiled and len(spawned) == 1  # started once more; interpreted meanwhile
    a, b = np.r_[SPHERE, 0, 0, 0, 0, 0, 0, 0.1], np.r_[SPHERE, 1, 0, 0, 1, 0, 0, 0.2]
    assert abs(fn(a, b, np.zeros(10)) - 0.7) < 1e-12
    w._tw["next"] = 0.0
    assert w.interpreting()  # the second one runs
    spawned[0].rc = 1
    w._tw["next"] = 0.0
    assert not w.interpreting() and not w.TWIN  # it died too: compiled (here) from now on
    assert len(spawned) == 1
    assert "did not finish" in capsys.readouterr().err
    assert w.kernel("distance", "prim_distance") == (prim_distance, True)


def test_the_switch_comes_when_the_kernels_are_cached(monkeypatch, capsys):
    w = _twin_state(monkeypatch, _Proc(None))  # still compiling (the whole-run kernel)
    cached = {"now": False}
    monkeypatch.setattr(w, "_ready_cached", lambda: cached["now"])
    assert w.interpreting()
    cached["now"] = True
    assert w.interpreting()  # polled at most every 0.2 s
    w._tw["next"] = 0.0
    assert not w.interpreting()
    assert "compiled from here on" in capsys.readouterr().err
    assert w.run_pending()  # the child still runs: simulate steps one by one meanwhile


def test_an_unknown_first_run_mode_is_named_and_the_default_taken(monkeypatch, capsys):
    from redundancy.compiled import warmup as w

    monkeypatch.setenv("REDUNDANCY_FIRST_RUN", "compiled")
    assert w._first_run_mode() == "interpret"
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "REDUNDANCY_FIRST_RUN" in err[0] and "'compiled'" in err[0], err
    monkeypatch.setenv("REDUNDANCY_FIRST_RUN", "compile")
    assert w._first_run_mode() == "compile" and not capsys.readouterr().err
