"""The command line's rough edges (issue 24): the help text, output paths, the penetration
warning's unit, a subnormal dt, and Ctrl-C while the package still imports."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

import redundancy as rd
from redundancy.cli import main
from redundancy.reproduce import scenario_dir

SRC = str(Path(rd.__file__).resolve().parents[1])
COMMANDS = ("run", "verify", "reproduce", "view", "sweep")


def test_help_is_plain_text_and_lists_every_command_on_one_line():
    env = dict(os.environ, PYTHONPATH=SRC, COLUMNS="80")
    res = subprocess.run([sys.executable, "-m", "redundancy.cli", "--help"], env=env,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    text = res.stdout
    assert "``" not in text and ":func:" not in text, text
    lines = text.splitlines()
    for cmd in COMMANDS:
        row = [ln for ln in lines if ln.split()[:1] == [cmd] and ln.startswith("    ")]
        assert len(row) == 1, (cmd, text)
        assert len(row[0].split()) >= 3, (cmd, row)  # the name and a summary on the same line


def _fake_run(monkeypatch, summary):
    import redundancy.outputs.artifacts as art
    import redundancy.scenario as scen

    monkeypatch.setattr(scen, "load_scenario", lambda path: SimpleNamespace(name="fake"))
    monkeypatch.setattr(art, "prepare_dir", lambda out: Path(out))
    result = SimpleNamespace(write_error=None, steps=10, completed=True, stop_reason=None)
    monkeypatch.setattr(art, "run_logged", lambda sc, out, progress, log_every: result)
    base = {"max_ep_norm_m": 1e-3, "max_eo_norm_rad": 0.0, "max_relaxed": 0.0,
            "joint_limit_passes": [], "penetration": False}
    monkeypatch.setattr(art, "write_run", lambda *a, **k: {**base, **summary})


def test_penetration_warning_gives_mm_to_a_tenth(monkeypatch, capsys, tmp_path):
    _fake_run(monkeypatch, {"penetration": True, "min_dmin_obstacle_m": -0.030682710142692193,
                            "min_dmin_self_m": 0.0123456789})
    code = main(["run", "x.toml", "--out", str(tmp_path), "--quiet"])
    out = capsys.readouterr().out
    assert code == 1
    assert "min obstacle distance -30.7 mm, min self distance 12.3 mm" in out, out


def test_output_paths_have_no_doubled_slash(monkeypatch, capsys, tmp_path):
    import redundancy.reproduce as rep

    monkeypatch.setattr(rep, "reproduce", lambda out, only, progress: {"files": [], "rows": []})
    assert main(["reproduce", "--out", f"{tmp_path}/figures/"]) == 0
    out = capsys.readouterr().out
    assert f"{tmp_path}/figures/summary.md" in out and "//" not in out, out
    _fake_run(monkeypatch, {})
    assert main(["run", "x.toml", "--out", f"{tmp_path}/runs/", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "//" not in out and f"-> {tmp_path}/runs" in out, out


def test_subnormal_dt_is_one_line_naming_dt(tmp_path, capsys):
    text = (scenario_dir() / "panda_track.toml").read_text()
    f = tmp_path / "tiny_dt.toml"
    f.write_text(text.replace("dt = 0.01", "dt = 5e-324", 1))
    code = main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet", "--no-replay"])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("error: dt: ") and err.count("\n") == 1, err
    assert "OverflowError" not in err and "infinity" not in err, err


def _numpy_loaded(pid: int) -> bool:
    try:
        return "numpy" in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


@pytest.mark.parametrize("module", ["redundancy", "redundancy.cli"])
def test_ctrl_c_while_importing_exits_130_with_one_line(tmp_path, module):
    """SIGINT once the child imports numpy (read from /proc, so a slow machine is waited
    for; 0.2 s without /proc), long before numba and the package have finished importing."""
    env = dict(os.environ, PYTHONPATH=SRC)
    scenario = scenario_dir() / "panda_track.toml"
    argv = [sys.executable, "-m", module, "run", str(scenario), "--out", str(tmp_path / "o"),
            "--quiet", "--no-replay"]
    proc = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    if Path("/proc/self/maps").exists():
        end = time.monotonic() + 60
        while not _numpy_loaded(proc.pid) and proc.poll() is None and time.monotonic() < end:
            time.sleep(0.002)
    else:  # pragma: no cover
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, (proc.returncode, err)
    assert "Traceback" not in err and err == "error: interrupted: SIGINT\n", err


def test_penetration_warning_leaves_out_a_pair_kind_the_run_lacks(monkeypatch, capsys, tmp_path):
    # a run with no obstacle has +inf as its obstacle distance: "inf mm" says nothing
    _fake_run(monkeypatch, {"penetration": True, "min_dmin_obstacle_m": float("inf"),
                            "min_dmin_self_m": -0.0202})
    assert main(["run", "x.toml", "--out", str(tmp_path), "--quiet"]) == 1
    out = capsys.readouterr().out
    assert "(min self distance -20.2 mm)" in out and "inf" not in out, out


def test_the_readme_minimal_scenario_runs_clean(tmp_path, capsys):
    """The README's first scenario file: exit 0, no warning, and it reaches its waypoint."""
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    block = re.search(r"```toml\n(.*?)```", readme, re.S).group(1)
    (tmp_path / "demo.toml").write_text(block)
    code = main(["run", str(tmp_path / "demo.toml"), "--out", str(tmp_path / "out"), "--quiet"])
    cap = capsys.readouterr()
    assert code == 0, cap
    assert "warning" not in (cap.out + cap.err).lower(), cap
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert not summary["joint_limit_passes"] and not summary["penetration"]
    assert summary["max_ep_norm_m"] < 1e-3 and summary["max_eo_norm_rad"] < 1e-2, summary
