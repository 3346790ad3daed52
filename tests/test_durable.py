"""Nothing lost: the log is streamed and ends with a marker whatever stops the run.

Fault injection runs ``redundancy run`` in a child process (a 600 s Panda run, 60 001
steps) and stops it with SIGINT (once and twice), SIGTERM and SIGHUP at seeded random
moments, some while a log chunk is written (chunks of 20 rows make writes frequent), with
a file-size limit (RLIMIT_FSIZE) and a memory limit (RLIMIT_AS); each must leave a log that
is complete or marked, the documented exit code, and no traceback.
"""

import os
import random
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import redundancy as rd
from redundancy import simulation as sim
from redundancy.cli import main
from redundancy.exceptions import InputError
from redundancy.outputs.log import LogWriter, read_log
from redundancy.reproduce import scenario_dir

SRC = str(Path(rd.__file__).resolve().parents[1])

# one pytest-xdist worker runs the whole module: the fault-injection children run once, together
pytestmark = pytest.mark.xdist_group("test_durable")

DRIVER = """
import sys
import redundancy.simulation as s
chunk, samples = int(sys.argv[1]), int(sys.argv[2])
s.LOG_CHUNK = chunk
if samples:
    s.simulate.__kwdefaults__["max_samples"] = samples
import redundancy.scenario as sc
if sys.argv[3] == "slow-start":
    import time
    real = sc.load_scenario
    def slow(path):
        open(sys.argv[5] + ".ready", "w").close()
        time.sleep(30)
        return real(path)
    sc.load_scenario = slow
from redundancy.cli import main
sys.exit(main(["run", sys.argv[4], "--out", sys.argv[5], "--quiet", "--no-replay"]))
"""


def long_scenario(tmp_path, duration=600.0) -> Path:
    text = (scenario_dir() / "panda_track.toml").read_text()
    f = tmp_path / "long.toml"
    f.write_text(text.replace("dt = 0.01", f"dt = 0.01\nduration = {duration}", 1))
    return f


def start(tmp_path, scenario, *, chunk=20, samples=0, mode="run", preexec=None):
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=SRC)
    proc = subprocess.Popen(
        [sys.executable, "-c", DRIVER, str(chunk), str(samples), mode, str(scenario), str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        preexec_fn=preexec,
    )
    return proc, out


def wait_for(path: Path, proc, timeout=120.0, size=1):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if path.exists() and path.stat().st_size >= size:
            return
        if proc.poll() is not None:
            raise AssertionError(f"child ended early: {proc.returncode} {proc.stderr.read()}")
        time.sleep(0.01)
    proc.kill()
    raise AssertionError(f"{path} never appeared")


def finish(proc, timeout=120):
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise
    assert "Traceback" not in err, err
    return proc.returncode, out, err


def check_stopped_log(out: Path, dt=0.01) -> dict:
    log = read_log(out / "log.csv")
    assert log.status == "stopped", log.status
    t = log["t"]
    assert len(t) > 0 and np.allclose(np.diff(t), dt)  # whole rows, none lost or doubled
    assert not list(out.glob("*.part"))  # no file left half-written under its temp name
    return log


def _fsize(limit):
    def apply():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return apply


def _as_limit():
    lim = 2 << 30
    resource.setrlimit(resource.RLIMIT_AS, (lim, lim))


def _signals(proc, out, sigs, rng, size):
    wait_for(out / "log.csv", proc, size=size)  # the loop is writing chunks
    time.sleep(rng.uniform(0.0, 0.3))
    for k, sig in enumerate(sigs):
        if k:
            time.sleep(rng.uniform(0.0, 0.05))  # while the first one is being handled
        proc.send_signal(sig)


def _case(name, base):
    """Start one child, inject its fault, return (exit code, stderr, out dir)."""
    tmp = base / name
    tmp.mkdir()
    rng = random.Random(f"durable-{name}")
    scen = long_scenario(tmp)
    if name in ("SIGINT", "SIGTERM", "SIGHUP"):
        proc, out = start(tmp, scen)
        _signals(proc, out, [getattr(signal, name)], rng, 5000)
    elif name.startswith("SIGINT x2"):
        proc, out = start(tmp, scen, chunk=5)
        _signals(proc, out, [signal.SIGINT, signal.SIGINT], rng, 3000)
    elif name == "SIGINT x2 writing":  # the second one while the outputs are written
        proc, out = start(tmp, scen)
        _signals(proc, out, [signal.SIGINT], rng, 5000)
        wait_for(out / "summary.json", proc, size=1)
        time.sleep(rng.uniform(0.0, 0.2))
        proc.send_signal(signal.SIGINT)
    elif name == "start-up":
        proc, out = start(tmp, scen, mode="slow-start")
        wait_for(Path(str(out) + ".ready"), proc, size=0)
        proc.send_signal(signal.SIGTERM)
    elif name == "RLIMIT_FSIZE":
        proc, out = start(tmp, scen, chunk=100, preexec=_fsize(400_000))
    else:  # RLIMIT_AS: 1e7 steps kept in full need about 14 GB, more than the 2 GB allowed
        proc, out = start(tmp, long_scenario(tmp, 1e5), samples=10_000_000, preexec=_as_limit)
    code, _, err = finish(proc)
    return code, err, out


CASES = ["SIGINT", "SIGTERM", "SIGHUP", "SIGINT x2 a", "SIGINT x2 b", "SIGINT x2 writing",
         "start-up", "RLIMIT_FSIZE", "RLIMIT_AS"]


@pytest.fixture(scope="module")
def faults(tmp_path_factory):
    """Every fault-injection child, run at the same time (each mostly waits)."""
    from concurrent.futures import ThreadPoolExecutor

    base = tmp_path_factory.mktemp("faults")
    with ThreadPoolExecutor(len(CASES)) as pool:
        futures = {c: pool.submit(_case, c, base) for c in CASES}
    return {c: f.result() for c, f in futures.items()}


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM", "SIGHUP"])
def test_a_signal_stops_the_run_and_keeps_a_marked_log(faults, sig):
    import json

    code, err, out = faults[sig]
    assert code == 128 + getattr(signal, sig), err
    log = check_stopped_log(out)
    assert "interrupted" in log.reason
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == len(log["t"]) and summary["completed"] is False


@pytest.mark.parametrize("case", ["SIGINT x2 a", "SIGINT x2 b", "SIGINT x2 writing"])
def test_a_second_ctrl_c_never_cuts_a_file(faults, case):
    import json

    code, err, out = faults[case]
    assert code == 130, err
    check_stopped_log(out)
    if (out / "summary.json").exists():  # written whole or not at all
        json.loads((out / "summary.json").read_text())
    if (out / "scene.json").exists():
        json.loads((out / "scene.json").read_text())
    for png in out.glob("*.png"):  # each plot whole: PNG signature ... IEND chunk
        data = png.read_bytes()
        assert data.startswith(b"\x89PNG") and data.endswith(b"IEND\xaeB`\x82"), png


def test_interrupt_during_start_up_is_one_line_and_143(faults):
    code, err, out = faults["start-up"]
    assert code == 143 and err.startswith("error: interrupted: SIGTERM"), err
    assert err.strip().count("\n") == 0


def test_file_size_limit_names_the_file_and_marks_the_log(faults):
    code, err, out = faults["RLIMIT_FSIZE"]
    assert code == 2, err
    assert err.startswith("error: ") and "log.csv" in err and err.strip().count("\n") == 0
    log = read_log(out / "log.csv", allow_incomplete=True)
    assert log.status in ("stopped", "incomplete")  # marked, or no marker: never "complete"
    if log.status == "stopped":
        assert "cannot write" in log.reason
    assert len(log["t"]) > 100 and np.allclose(np.diff(log["t"]), 0.01)


def test_memory_limit_is_one_line_and_the_log_is_marked(faults):
    code, err, out = faults["RLIMIT_AS"]
    assert code == 2 and err.startswith("error: memory:"), err
    assert err.strip().count("\n") == 0
    log = read_log(out / "log.csv")
    assert log.status == "stopped" and "memory" in log.reason


def test_keyboard_interrupt_in_process_start_up(monkeypatch, tmp_path, capsys):
    import redundancy.scenario as scen

    def boom(path):
        raise KeyboardInterrupt

    monkeypatch.setattr(scen, "load_scenario", boom)
    code = main(["run", "x.toml", "--out", str(tmp_path), "--quiet"])
    err = capsys.readouterr().err
    assert code == 130 and err.startswith("error: interrupted") and err.count("\n") == 1


# ---------------------------------------------------------------- in process


@pytest.fixture
def no_plots(monkeypatch):
    """The CLI without its matplotlib figures (seconds per run; tested elsewhere)."""
    import redundancy.outputs.plots as plots

    monkeypatch.setattr(plots, "plot_run", lambda *a, **k: [])


def test_euler_step_on_a_logged_run(tmp_path, no_plots):
    """q_{k+1} - q_k = dt q_dot_k on the logged rows (17 digits: exact round trip)."""
    out = tmp_path / "run"
    assert main(["run", str(scenario_dir() / "sca_on.toml"), "--out", str(out),
                 "--quiet", "--no-replay"]) == 0
    log = read_log(out / "log.csv")
    assert log.complete and len(log["t"]) == 301
    q = np.column_stack([log[f"q{i}"] for i in range(1, 8)])
    qd = np.column_stack([log[f"qd{i}"] for i in range(1, 8)])
    dt = np.diff(log["t"])
    assert np.allclose(dt, 0.01, rtol=0, atol=1e-12)
    assert np.max(np.abs(q[1:] - q[:-1] - 0.01 * qd[:-1])) < 1e-12


def test_reader_refuses_a_log_without_a_marker(tmp_path):
    sc = rd.load_scenario(scenario_dir() / "fig3_12ab.toml")
    w = LogWriter(tmp_path / "log.csv")
    res = rd.simulate(sc.controller, sc.q0, 0.5, sc.dt, log=w)
    text = (tmp_path / "log.csv").read_text()
    assert text.endswith(f"# complete: {res.steps} steps\n")
    full = read_log(tmp_path / "log.csv")
    assert full.complete and len(full["t"]) == 51
    cut = text[: text.rindex("# complete")]
    cut = cut[: len(cut) - 40]  # a torn last row, as a killed process leaves it
    (tmp_path / "cut.csv").write_text(cut)
    with pytest.raises(InputError, match="incomplete log"):
        read_log(tmp_path / "cut.csv")
    part = read_log(tmp_path / "cut.csv", allow_incomplete=True)
    assert part.status == "incomplete" and len(part["t"]) == 50
    np.testing.assert_array_equal(part["q3"], full["q3"][:50])


def test_long_runs_keep_bounded_samples_and_exact_extremes(tmp_path):
    sc = rd.load_scenario(scenario_dir() / "sca_on.toml")
    ref = sc.run()
    w = LogWriter(tmp_path / "log.csv")
    res = rd.simulate(sc.controller, sc.q0, sc.duration, sc.dt, log=w, max_samples=40)
    assert res.steps == ref.steps == 301 and res.stride == 8 and len(res) <= 41
    assert res.t[-1] == ref.t[-1]  # the last step is always kept
    np.testing.assert_array_equal(res.columns["q2"], ref.columns["q2"][np.r_[0:301:8, 300]])
    for name in ("ep_norm", "dmin_obstacle", "qd_norm"):
        assert res.stats["max"][name] == np.nanmax(ref.columns[name])
        assert res.stats["min"][name] == np.nanmin(ref.columns[name])
    log = read_log(tmp_path / "log.csv")  # the streamed log has every step
    np.testing.assert_array_equal(log["q5"], ref.columns["q5"])


def _raw(**top):
    import tomllib

    raw = tomllib.loads((scenario_dir() / "fig3_13abc.toml").read_text())
    raw.update(top)
    return raw


@pytest.mark.parametrize(
    ("edit", "why"),
    [
        ({"gain": 1e6}, "exceeds the bound"),
        ({"gain": 1e30}, "exceeds the bound"),
        ({"dt": 10.0, "duration": 100.0}, "dt is too large"),
    ],
    ids=["gain 1e6", "gain 1e30", "dt 10 s"],
)
def test_blow_ups_stop_with_a_reason(edit, why):
    from redundancy.scenario import build_scenario

    raw = _raw(**{k: v for k, v in edit.items() if k != "gain"})
    if "gain" in edit:
        raw["tasks"]["position"]["gain"] = edit["gain"]
    try:
        res = build_scenario(raw).run()
    except rd.RedundancyError as exc:  # (rejected up front by a stricter input check)
        assert "gain" in str(exc) or "dt" in str(exc)
        return
    assert not res.completed and res.stop_reason.startswith("diverged") and why in res.stop_reason
    assert res.steps >= 1


def test_growth_test_fires_on_exponential_growth_only():
    g = sim._Growth(0.01)
    fired = [g.check(k, np.array([1e-3 * 1.1**k, 0.0])) for k in range(200)]
    assert max(fired) == 0  # the position error, x2.6 per window
    g = sim._Growth(0.01)
    lag = [g.check(k, np.array([0.5 * (1 - np.exp(-k / 10)), 0.0])) for k in range(500)]
    ramp = sim._Growth(0.01)
    lin = [ramp.check(k, np.array([0.01 * k, 0.0])) for k in range(500)]
    assert max(lag) == -1 and max(lin) == -1  # a lag or a target running away: bounded rate


def test_diverging_cli_run_exits_1_and_keeps_its_log(tmp_path, capsys, no_plots):
    text = (scenario_dir() / "fig3_13abc.toml").read_text()
    assert "gain = 10.0" in text
    f = tmp_path / "s.toml"
    f.write_text(text.replace("gain = 10.0", "gain = 1e6", 1))
    out = tmp_path / "o"
    code = main(["run", str(f), "--out", str(out), "--quiet", "--no-replay"])
    err = capsys.readouterr().err
    if code == 2:  # rejected up front (K dt >= 2): fine too
        assert err.startswith("error: ")
        return
    assert code == 1 and "diverged" in err
    log = read_log(out / "log.csv")
    assert log.status == "stopped" and "diverged" in log.reason


@pytest.mark.parametrize("name", ["fig3_13abc", "fig3_15_jla", "soca_on"])
def test_joint_limit_passes_are_reported(tmp_path, capsys, name, no_plots):
    import json

    out = tmp_path / name
    code = main(["run", str(scenario_dir() / f"{name}.toml"), "--out", str(out), "--quiet",
                 "--no-replay"])
    err = capsys.readouterr().err
    assert code == 0
    line = next(ln for ln in err.splitlines() if ln.startswith("warning: joint 3 "))
    assert "lower limit" in line and " deg (" in line and " rad)" in line
    s = json.loads((out / "summary.json").read_text())
    p3 = next(p for p in s["joint_limit_passes"] if p["joint"] == 3)
    log = read_log(out / "log.csv")
    lower = rd.robots.rediestro().lower[2]
    assert np.isclose(p3["by_rad"], lower - log["q3"].min(), rtol=0, atol=1e-12)
    assert np.isclose(p3["by_deg"], np.degrees(p3["by_rad"]))
    assert s["max_joint_limit_pass_rad"] >= p3["by_rad"] > 0


# ---------------------------------------------------------------- one error format


def one_line(code, err, start="error: "):
    assert code == 2, (code, err)
    assert err.startswith(start) and err.count("\n") == 1, err


def test_deeply_nested_file_is_one_line(tmp_path, capsys):
    f = tmp_path / "deep.toml"
    f.write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")
    code = main(["run", str(f), "--out", str(tmp_path / "o"), "--quiet"])
    one_line(code, capsys.readouterr().err)


def test_memory_error_is_one_line(monkeypatch, tmp_path, capsys):
    import redundancy.scenario as scen

    def boom(path):
        raise MemoryError

    monkeypatch.setattr(scen, "load_scenario", boom)
    code = main(["run", "x.toml", "--out", str(tmp_path), "--quiet"])
    one_line(code, capsys.readouterr().err, "error: memory:")


def test_long_values_are_cut(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text(f'robot = "{"x" * 100_000}"\n')
    code = main(["run", str(f), "--out", str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err
    one_line(code, err)
    assert len(err) < 400 and "characters)" in err


def test_no_numpy_warning_before_an_error(tmp_path, capsys):
    text = (scenario_dir() / "fig3_13abc.toml").read_text()
    f = tmp_path / "s.toml"
    f.write_text(text.replace("weight = 10.0", "weight = 1e305", 1))  # x 1e6 overflows
    code = main(["run", str(f), "--out", str(tmp_path / "o"), "--quiet", "--no-replay"])
    err = capsys.readouterr().err
    one_line(code, err)
    assert "Warning" not in err


def test_unwritable_output_names_the_file(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text('robot = "panda"\nduration = 0.02\n[tasks.position]\nweight = 1.0\n')
    (tmp_path / "taken").write_text("")
    code = main(["run", str(f), "--out", str(tmp_path / "taken" / "sub"), "--quiet"])
    err = capsys.readouterr().err
    one_line(code, err)
    assert "taken" in err


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    from importlib.metadata import version

    assert capsys.readouterr().out.strip() == f"redundancy {version('redundancy')}"


def test_two_signals_inside_one_write_still_stop_the_run():
    """Both Ctrl-Cs of a double press land while a log chunk is being written: the first
    must still stop the run when the write ends (it used to be held until the outputs,
    so the run went on to the end and its log said "complete"), and the second stays
    held for the next checkpoint (skip the remaining files)."""
    from redundancy.outputs import signals

    with signals.handled():
        with pytest.raises(signals.Interrupted):
            with signals.deferred():
                signals._handler(signal.SIGINT, None)
                signals._handler(signal.SIGINT, None)
        with signals.deferred():  # the stopped log's marker: written whole, not cut
            pass
        with pytest.raises(signals.Interrupted):
            signals.checkpoint()
        signals.checkpoint()  # nothing held any more
        assert signals.received() == 2 and signals.first() == signal.SIGINT
    with signals.handled():  # one signal inside a write: raised at its end, nothing held
        with pytest.raises(signals.Interrupted):
            with signals.deferred():
                signals._handler(signal.SIGTERM, None)
        signals.checkpoint()
