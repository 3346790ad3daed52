"""``redundancy sweep``: the same rows on a LocalCluster as in-process, resume after a kill
with every run exactly once, one-line errors for a dead scheduler and malformed sweep
files, a failing run recorded without stopping the sweep, and the run plan itself."""

import functools
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from redundancy.cli import main
from redundancy.scenario import build_scenario
from redundancy.sweep.plan import _seg_dist, arm_points, expand
from redundancy.sweep.spec import check_values, parse_sweep

SRC = str(Path(__file__).resolve().parents[1] / "src")

TINY = """
base = "fig3_17_w1e-2"
[set]
duration = {duration}
[grid]
"tasks.obstacles.weight" = [1e-5, 1e-2]
"obstacles[0].motion.velocity" = {{ values = [200.0, 600.0, 1000.0], set = "magnitude" }}
"""


KILL = """
base = "fig3_17_w1e-2"
[grid]
"tasks.obstacles.weight" = [1e-5, 1e-2]
"obstacles[0].motion.velocity" = { linspace = [100, 1000, 30], set = "magnitude" }
"""


def write(tmp_path, text, name="sweep.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def rows(out):
    t = pq.read_table(Path(out) / "runs.parquet").drop_columns(["wall_time"])
    return t.to_pylist()


def test_local_cluster_rows_equal_serial_rows(tmp_path):
    sweep = write(tmp_path, TINY.format(duration=1.0))
    a, b = tmp_path / "serial", tmp_path / "dask"
    opts = ["--quiet", "--no-plots"]
    assert main(["sweep", str(sweep), "--out", str(a), "--workers", "0", *opts]) == 0
    assert main(["sweep", str(sweep), "--out", str(b), "--workers", "2", *opts]) == 0
    ra, rb = rows(a), rows(b)
    assert len(ra) == 6 and all(r["status"] == "ok" for r in ra)
    assert "LocalCluster, 2 worker processes" in (b / "summary.md").read_text()
    assert ra == rb
    # the swept values really reached the runs: a faster ball comes closer sooner
    d = {(r["tasks.obstacles.weight"], r["|obstacles[0].motion.velocity|"]): r for r in ra}
    assert d[(1e-5, 1000.0)]["min_obstacle_distance"] < d[(1e-5, 200.0)]["min_obstacle_distance"]


def test_killed_sweep_resumes_with_every_run_once(tmp_path):
    sweep = write(tmp_path, KILL)
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    cmd = [sys.executable, "-m", "redundancy", "sweep", str(sweep), "--out", str(out)]
    cmd += ["--workers", "0", "--chunk-size", "1", "--quiet"]  # Dask: the lost-worker test
    proc = subprocess.Popen(cmd, env=env, start_new_session=True, stderr=subprocess.DEVNULL)
    parts = out / "parts"
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if parts.is_dir() and len(list(parts.glob("part-*.parquet"))) >= 5:
                break
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # no chance to clean up
        proc.wait()
    done = len(list(parts.glob("part-*.parquet")))
    assert 5 <= done < 60, "the sweep was not killed half-way"
    assert not (out / "runs.parquet").exists()
    argv = ["sweep", str(sweep), "--out", str(out), "--workers", "0", "--quiet", "--no-plots"]
    assert main(argv) == 0
    keys = [r["key"] for r in rows(out)]
    planned = [r["key"] for r in expand(parse_sweep(sweep))]
    assert len(planned) == 60
    assert sorted(keys) == sorted(planned)  # every run exactly once
    assert f"skipped (already finished): {done}" in (out / "summary.md").read_text()


def _one_line_error(capsys, argv):
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert err.startswith("error: ") and "\n" not in err, err
    return err


def test_scheduler_with_nothing_listening_fails_fast(tmp_path, capsys):
    sweep = write(tmp_path, TINY.format(duration=0.1))
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there now
    t0 = time.monotonic()
    argv = ["sweep", str(sweep), "--out", str(tmp_path / "o")]
    err = _one_line_error(capsys, [*argv, "--scheduler", f"tcp://127.0.0.1:{port}"])
    assert f"127.0.0.1:{port}" in err and "no scheduler listening" in err
    assert time.monotonic() - t0 < 30
    err = _one_line_error(capsys, [*argv, "--scheduler", "nonsense"])
    assert "--scheduler" in err


GOOD = 'base = "fig3_17_w1e-2"\n'


@pytest.mark.parametrize(
    "text, field",
    [
        (GOOD + "speed = 1\n", "speed: unknown key"),
        ('base = "no_such_scenario"\n', "base:"),
        (GOOD + '[grid]\n"tasks.obstacles.wieght" = [1.0]\n', 'grid."tasks.obstacles.wieght"'),
        (GOOD + '[grid]\n"tasks.obstacles.weight" = [1.0, -1]\n', 'grid."tasks.obstacles.weight"'),
        (GOOD + '[grid]\n"obstacles[3].radius" = [1.0]\n', 'grid."obstacles[3].radius"'),
        (GOOD + '[grid]\n"obstacles[0].motion.velocity" = [1.0]\n', "motion.velocity"),
        (GOOD + '[grid]\n"a..b" = [1.0]\n', 'grid."a..b"'),
        (GOOD + '[grid]\n"dt" = { logspace = [0, 1, 3] }\n', 'grid."dt".logspace'),
        (GOOD + '[grid]\n"dt" = { linspace = [1, 2, 3], values = [1] }\n', 'grid."dt"'),
        (GOOD + '[random]\n"dt" = { uniform = [0.02, 0.01] }\n', 'random."dt".uniform'),
        (GOOD + "samples = 0\n", "samples"),
        (GOOD + "samples = 3\n", "samples"),
        (GOOD + "[scenes]\nobstacle = 4\nspeed = [1, 2]\n", "scenes.obstacle"),
        (GOOD + "[scenes]\nspeed = [1, 2]\nvelocity_low = [0, 0, 0]\n", "scenes"),
        (GOOD + '[report]\nmetrics = ["nope"]\n', "report.metrics"),
        (GOOD + '[report.book]\n"dt" = [1]\n', 'report.book."dt"'),
        (GOOD + '[grid]\n"dt" = [0.01]\n[report]\naxes = ["duration"]\n', "report.axes"),
        (GOOD + '[set]\n"tasks.obstacles.gain" = -1\n', "tasks.obstacles.gain"),
        (GOOD + "[grid\n", "not valid TOML"),
    ],
)
def test_malformed_sweep_is_a_one_line_error_naming_the_field(tmp_path, capsys, text, field):
    sweep = write(tmp_path, text)
    out = tmp_path / "o"
    err = _one_line_error(capsys, ["sweep", str(sweep), "--out", str(out), "--workers", "0"])
    assert field in err, err
    assert not (out / "parts").exists() or not list((out / "parts").iterdir())  # no run


def test_a_failing_run_is_recorded_and_the_sweep_goes_on(tmp_path):
    # duration 0.005 s < dt passes the loader but the simulator refuses it: a run failure
    sweep = write(tmp_path, GOOD + '[grid]\n"duration" = [0.5, 0.005, 0.3]\n')
    out = tmp_path / "o"
    assert main(["sweep", str(sweep), "--out", str(out), "--workers", "0", "--quiet"]) == 0
    r = {x["duration"]: x for x in rows(out)}
    assert r[0.005]["status"] == "failed" and "dt" in r[0.005]["error"]
    assert r[0.5]["status"] == "ok" and r[0.5]["steps"] == 51
    assert r[0.3]["status"] == "ok" and r[0.3]["steps"] == 31
    assert "Failed runs" in (out / "summary.md").read_text()
    # a rerun has nothing left to do
    assert main(["sweep", str(sweep), "--out", str(out), "--workers", "0", "--quiet"]) == 0
    assert len(rows(out)) == 3


def test_plan_grid_samples_repeats_and_scenes(tmp_path):
    sweep = write(
        tmp_path,
        GOOD
        + "samples = 4\nrepeats = 2\nseed = 7\n"
        + '[grid]\n"tasks.obstacles.weight" = { logspace = [1e-6, 1e-1, 21] }\n'
        + '[random]\n"tasks.obstacles.gain" = { log_uniform = [0.5, 2.0] }\n'
        + "[scenes]\nbox_low = [-900, -900, 0]\nbox_high = [900, 900, 1000]\n"
        + "speed = [100, 300]\nclearance = 100\n",
    )
    spec = parse_sweep(sweep)
    check_values(spec, build_scenario)
    runs = expand(spec)
    assert len(runs) == 21 * 4 * 2
    assert len({r["key"] for r in runs}) == len(runs)  # a repeat is a run of its own
    assert runs[0]["scenario"] == runs[1]["scenario"] and runs[1]["repeat"] == 1
    ws = sorted({r["values"]["tasks.obstacles.weight"] for r in runs})
    assert 1e-2 in ws and 1e-4 in ws and 1e-5 in ws  # the book's weights are grid points
    # the same samples at every grid point
    by_sample = {}
    for r in runs:
        v = (
            r["seed"],
            r["values"]["tasks.obstacles.gain"],
            tuple(r["values"]["obstacles[0].center"]),
        )
        by_sample.setdefault(r["sample"], set()).add(v)
    assert all(len(s) == 1 for s in by_sample.values()) and len(by_sample) == 4
    base = build_scenario(spec.base, spec.base_dir)
    pts = arm_points(spec, base)
    for r in runs[: 4 * 2]:  # the 4 samples (shared by every grid point)
        ob = r["scenario"]["obstacles"][0]
        c, v = np.array(ob["center"]), np.array(ob["motion"]["velocity"])
        assert np.all(c >= [-900, -900, 0]) and np.all(c <= [900, 900, 1000])
        assert _seg_dist(c, pts) >= 100 + ob["radius"] + ob["soi_margin"]
        assert 100 <= np.linalg.norm(v) <= 300
        # aimed at the arm: the line of flight passes through its links (1 mm steps)
        ts = np.arange(0, (np.linalg.norm(c) + 3000) / np.linalg.norm(v), 1 / np.linalg.norm(v))
        assert min(_seg_dist(c + t * v, pts) for t in ts) < 1.0
        assert 0.5 <= r["scenario"]["tasks"]["obstacles"]["gain"] <= 2.0
    # the same file gives the same plan (the resume keys are stable)
    assert [r["key"] for r in expand(parse_sweep(sweep))] == [r["key"] for r in runs]


def _dies_once(scenario, seed, base_dir, marker):
    """A run function whose worker process dies on the first W_c = 1e-2 run it meets."""
    import os
    from pathlib import Path

    from redundancy.sweep.runner import run_one

    if scenario["tasks"]["obstacles"]["weight"] == 1e-2 and not Path(marker).exists():
        Path(marker).write_text("died")
        os._exit(1)
    return run_one(scenario, seed, base_dir)


def test_a_lost_worker_loses_no_finished_row(tmp_path):
    import cloudpickle

    from redundancy.sweep.runner import chunks, execute, local_cluster
    from redundancy.sweep.store import Store

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # workers cannot import tests
    spec = parse_sweep(write(tmp_path, TINY.format(duration=0.3)))
    runs = expand(spec)
    marker = tmp_path / "died"
    store = Store(tmp_path / "out")
    cluster, client = local_cluster(2)
    try:
        fn = functools.partial(_dies_once, marker=str(marker))
        res = execute(chunks(runs, 1), store, client, run_fn=fn)
    finally:
        client.close()
        cluster.close()
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    assert marker.exists()  # a worker really died mid-chunk
    keys = store.read().column("key").to_pylist()
    assert res["lost"] == 0 and sorted(keys) == sorted(r["key"] for r in runs)
