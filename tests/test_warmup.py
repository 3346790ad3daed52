"""First run on a cold numba cache: the distance kernel is compiled by a child process on the
second core, the parent compiles the other leaf kernels meanwhile with the step's own
argument types, then loads the child's result from the cache (redundancy.compiled.warmup)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import redundancy as rd
from redundancy.compiled import warmup

COLD_RUN = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    import redundancy as rd
    from redundancy.compiled import warmup, distance, kinematics, linalg, qp
    started = warmup._bg["started"]
    robot = rd.robots.panda()
    T0 = robot.fk(robot.home)
    path = rd.Path.linear(T0[:3, 3], T0[:3, :3], T0[:3, 3] + [0.1, 0.1, 0.0], T0[:3, :3], 1.0)
    ball = rd.MovingObstacle(rd.geometry.Sphere([0.3, 0.4, 0.5], 0.07), soi_margin=0.03,
                             motion=rd.Linear([0.0, -0.2, 0.0]))
    ctrl = rd.Controller(robot, [rd.PositionTask(path), rd.OrientationTask(path),
                                 rd.ObstacleTask([ball], weight=1e4),
                                 rd.SelfCollisionTask(margin=0.04, weight=1e4)],
                         rd.VariableDamping(0.5, 20.0), solver="qp")
    q = robot.home.copy()
    for k in range(3):
        q += 0.01 * ctrl.step(q, 0.01 * k)
    st = distance._pair_distance.stats
    leaves = {f.py_func.__name__: len(f.signatures) for f in (
        qp.solve_qp, kinematics.kinematics_into, kinematics.point_row_into,
        linalg.cholesky_solve, linalg.sym_eigvals)}
    print(json.dumps({"started": started, "hits": sum(st.cache_hits.values()),
                      "misses": sum(st.cache_misses.values()), "leaves": leaves,
                      "left": warmup._bg["proc"] is not None,
                      "cold_after": warmup.cache_is_cold(),
                      "finite": bool(np.all(np.isfinite(q)))}))
    """
)


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="the child needs a second core")
def test_cold_cache_compiles_the_distance_kernel_in_a_child(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env.pop("REDUNDANCY_BACKGROUND_COMPILE", None)
    run = subprocess.run(
        [sys.executable, "-c", COLD_RUN], env=env, capture_output=True, text=True, timeout=900
    )
    assert run.returncode == 0, run.stderr[-2000:]
    res = json.loads(run.stdout.strip().splitlines()[-1])
    assert res["started"], "no child was started on a cold cache"
    # the parent loaded the child's distance kernel from the cache, never compiled it
    assert res["hits"] >= 1 and res["misses"] == 0, res
    # the leaf kernels compiled ahead carry the step's argument types: no second version
    assert all(v == 1 for v in res["leaves"].values()), res["leaves"]
    assert not res["left"] and res["finite"]
    assert "compiling the control kernels" in run.stderr
    for stage in ("1/3 kinematics", "2/3 distance kernel", "3/3 the control step"):
        assert stage in run.stderr, run.stderr  # progress while it compiles
    # warmup finds what numba wrote (its own locator): a second run starts no child
    assert not res["cold_after"], "the step's cache was written where warmup does not look"
    code = "from redundancy.compiled import warmup as w; print(w._bg['started'], w.cache_is_cold())"
    again = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert again.returncode == 0 and again.stdout.split() == ["False", "False"], again


def test_no_child_when_turned_off_or_cached():
    env = dict(os.environ, REDUNDANCY_BACKGROUND_COMPILE="0")
    code = "from redundancy.compiled import warmup; print(warmup._bg['started'])"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.strip() == "False", out.stderr
    rd.geometry.distance(rd.geometry.Sphere([0, 0, 0], 0.1), rd.geometry.Sphere([1, 0, 0], 0.1))
    assert not warmup.start_background()  # the kernel is cached now: nothing to start
    warmup.distance_ready()  # no child: returns at once
    assert warmup._bg["proc"] is None


def test_kernels_cached_from_older_sources_are_dropped(tmp_path):
    """A cached kernel holds its callees from other files, which numba does not re-check:
    any change of the compiled layer's sources empties the cache (once)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), REDUNDANCY_BACKGROUND_COMPILE="0")
    code = (
        "from redundancy.compiled import warmup as w; d = w._cache_dirs(); "
        "print(d[0], d[1], w.drop_stale_caches())"
    )

    def run() -> list[str]:
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, timeout=120)  # fmt: skip
        assert out.returncode == 0, out.stderr
        return out.stdout.split()

    top, stages, _ = run()  # the import itself stamped the (empty) cache
    stale = [Path(top) / "step.step-57.py311.nbi", Path(stages) / "pose.pose_rows-9.py311.nbc"]
    for f in stale:
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text("old")
    assert run()[2] == "0" and all(f.exists() for f in stale)  # same sources: kept
    (Path(top) / "redundancy-sources.sha1").write_text("an older version")
    assert run()[2] == "0"  # the import dropped them before the call
    assert not any(f.exists() for f in stale)
    assert (Path(top) / "redundancy-sources.sha1").read_text() == warmup.sources_stamp()


def test_a_first_distance_query_says_it_compiles(tmp_path):
    """Without the child (one core, or turned off), the first distance query of a process on
    a cold cache compiles the kernel visibly; the next process, cached, prints nothing."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), REDUNDANCY_BACKGROUND_COMPILE="0")
    code = (
        "import redundancy as rd; S = rd.geometry.Sphere; "
        "print(rd.geometry.distance(S([0, 0, 0], 0.1), S([1, 0, 0], 0.2)).distance)"
    )

    def run() -> subprocess.CompletedProcess:
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, timeout=600)  # fmt: skip
        assert out.returncode == 0, out.stderr[-2000:]
        assert abs(float(out.stdout.split()[-1]) - 0.7) < 1e-12
        return out

    first = run()
    assert "compiling the distance kernel" in first.stderr
    assert "distance kernel compiled in" in first.stderr
    assert "compiling" not in run().stderr
