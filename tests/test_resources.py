"""What a run needs of the machine, checked before it starts (issue 24): the step's
workspace in memory (3,000 obstacles once ended in a 30 GiB MemoryError traceback), and the
log's room on disk, with ``--log-every`` to keep every N-th step."""

from __future__ import annotations

import re

import numpy as np
import pytest

import redundancy as rd
import redundancy.resources as res
from redundancy.cli import main
from redundancy.outputs.log import LogWriter, read_log
from redundancy.reproduce import scenario_dir
from redundancy.verify import verify


def _controller(n_obstacles: int, solver: str) -> rd.Controller:
    robot = rd.robots.panda()
    rng = np.random.default_rng(0)
    far = [
        rd.MovingObstacle(rd.geometry.Sphere(rng.uniform(-2, 2, 3) + [0, 0, 4], 0.02), 0.03)
        for _ in range(n_obstacles)
    ]
    T0 = robot.fk(robot.home)
    path = rd.Path.linear(T0[:3, 3], T0[:3, :3], T0[:3, 3], T0[:3, :3], 1.0)
    return rd.Controller(robot, [rd.PositionTask(path), rd.ObstacleTask(far)], solver=solver)


def _nbytes(ctrl: rd.Controller) -> int:
    return ctrl._buf.nbytes + ctrl._idx.nbytes


@pytest.mark.parametrize("solver", ["qp", "wdls"])
def test_the_checked_estimate_is_what_is_allocated(monkeypatch, solver):
    seen = []
    real = res.check_workspace
    monkeypatch.setattr(
        "redundancy.controller.check_workspace", lambda nb, *a: (seen.append(nb), real(nb, *a))
    )
    ctrl = _controller(40, solver)
    assert seen == [_nbytes(ctrl)]


def test_wdls_workspace_grows_linearly_with_the_obstacles():
    # the relaxed QP's dense scratch (n + rows)^2 is only laid out under solver="qp"
    w_small, w_big = _nbytes(_controller(100, "wdls")), _nbytes(_controller(1000, "wdls"))
    q_small, q_big = _nbytes(_controller(100, "qp")), _nbytes(_controller(1000, "qp"))
    assert w_big / w_small < 11 and q_big / q_small > 50, (w_small, w_big, q_small, q_big)
    big = _controller(3000, "wdls")  # was 11.7 GB of scratch
    assert _nbytes(big) < 50e6
    q = big.robot.home.copy()
    qd = big.step(q, 0.0)  # the far obstacles are out of reach: the arm holds its pose
    assert np.all(np.isfinite(qd)) and np.linalg.norm(qd) < 1e-9


def test_a_workspace_larger_than_memory_is_one_line_naming_the_obstacles(monkeypatch):
    monkeypatch.setattr(res, "available_memory", lambda: 500 * 1024**2)
    with pytest.raises(rd.exceptions.ResourceError) as exc:
        _controller(600, "qp")
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith("obstacles: 600 on 9 bodies need a")
    robot = rd.robots.panda()
    rows = 600 * robot.bodies.shape[0] + robot.self_pairs.shape[0]
    # the leading term: four dense (n + rows)^2 arrays of float64 (H and C, and the QP's own)
    need = 32 * (robot.n + rows) ** 2 / res.GIB
    said = float(re.search(r"need a ([0-9.]+) GiB", msg).group(1))
    assert abs(said - need) <= 0.05 + 0.02 * need, (said, need)
    assert f"dense in its {rows} rows" in msg and "0.5 GiB of memory is available" in msg
    assert "solver='wdls'" in msg
    _controller(600, "wdls")  # linear: fits


def test_cli_refuses_a_scenario_that_would_not_fit_in_memory(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(res, "available_memory", lambda: 1024)  # 1 KiB: less than any step needs
    text = (scenario_dir() / "fig3_17_w1e-5_qp.toml").read_text()
    (tmp_path / "s.toml").write_text(text)
    code = main(["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.count("\n") == 0, err
    assert err.startswith("error: obstacles: 1 on ") and "of memory is available (" in err, err
    assert "characters)" not in err  # not cut


def _write(every: int, steps: int, chunk: int, tmp_path):
    w = LogWriter(tmp_path / f"log{every}.csv", every=every)
    w.start(["t", "x"])
    rows = np.column_stack([np.arange(steps) * 0.1, np.arange(steps) ** 2.0])
    tags = [f"a{k}" for k in range(steps)]
    for k0 in range(0, steps, chunk):
        w.write(rows[k0 : k0 + chunk], tags[k0 : k0 + chunk], k0)
        w.write(rows[k0 : k0 + chunk], tags[k0 : k0 + chunk], k0)  # a repeat adds nothing
    w.finish()
    return read_log(tmp_path / f"log{every}.csv"), (tmp_path / f"log{every}.csv").read_text()


@pytest.mark.parametrize("every,steps,chunk", [(1, 23, 5), (3, 23, 5), (4, 21, 4), (7, 5, 2)])
def test_log_every_keeps_every_nth_step_and_the_last(tmp_path, every, steps, chunk):
    log, text = _write(every, steps, chunk, tmp_path)
    kept = sorted(set(range(0, steps, every)) | {steps - 1})
    assert np.array_equal(log["x"], np.array(kept, float) ** 2)
    assert list(log["active"]) == [f"a{k}" for k in kept]
    tail = f"# complete: {steps} steps" + (f" (every {every}th step logged)" if every > 1 else "")
    assert text.rstrip().endswith(tail)


def test_log_every_must_be_a_positive_integer(tmp_path):
    for bad in (0, -1, 1.5, True):
        with pytest.raises(rd.exceptions.InputError, match="every: must be an integer"):
            LogWriter(tmp_path / "x.csv", every=bad)


def test_a_log_larger_than_the_free_disk_is_refused_before_the_run(monkeypatch, tmp_path, capsys):
    text = (scenario_dir() / "panda_track.toml").read_text()
    (tmp_path / "s.toml").write_text(text)
    sc = rd.scenario.load_scenario(tmp_path / "s.toml")
    steps = rd.simulation.step_count(sc.duration, sc.dt)
    cols = len(rd.simulation.log_names(sc.robot.n))
    full = res.log_bytes(steps, cols)
    monkeypatch.setattr(res, "free_disk", lambda path: full // 20)
    out = tmp_path / "o"
    code = main(["run", str(tmp_path / "s.toml"), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.count("\n") == 0, err
    assert f"log.csv: {steps} steps need about {res.gib(full)} of log" in err, err
    assert "--log-every 100" in err, err  # the first that fits in half the free space
    assert not (out / "log.csv").exists() or "# complete" not in (out / "log.csv").read_text()
    # as offered: every 100th step fits, runs, and verify says what it could check
    code = main(["run", str(tmp_path / "s.toml"), "--out", str(out), "--quiet",
                 "--log-every", "100"])  # fmt: skip
    assert code == 0
    log = read_log(out / "log.csv")
    assert len(log["t"]) == len(set(range(0, steps, 100)) | {steps - 1})


def test_verify_checks_euler_only_between_consecutive_steps(tmp_path, capsys):
    pytest.importorskip("pinocchio")
    pytest.importorskip("coal")
    text = (scenario_dir() / "panda_track.toml").read_text()
    (tmp_path / "s.toml").write_text(text)
    for every in (1, 50):
        out = tmp_path / f"o{every}"
        assert main(["run", str(tmp_path / "s.toml"), "--out", str(out), "--quiet",
                     "--no-replay", "--log-every", str(every)]) == 0  # fmt: skip
        report = verify(out, write=False)
        n = report["steps_checked"]
        assert report["ok"], report["line"]
        assert report["euler_pairs_checked"] == (n - 1 if every == 1 else 0)
        assert ("Euler not checked" in report["line"]) == (every > 1)
