"""Every example runs (briefly: REDUNDANCY_EXAMPLE_SECONDS), writes its replay, and the arm
examples keep clear of the ball and of themselves while tracking; the tour notebook runs."""

import json
import runpy
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
ARMS = ["ur5", "xarm7", "kinova", "panda", "tiago_arm"]


@pytest.fixture
def short(monkeypatch, tmp_path):
    monkeypatch.setenv("REDUNDANCY_EXAMPLE_SECONDS", "1.5")
    monkeypatch.syspath_prepend(str(EXAMPLES))
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize("arm", ARMS)
def test_arm_example_runs_and_writes_a_replay(arm, short, monkeypatch, capsys):
    pytest.importorskip("pinocchio")  # stands for example-robot-data's dependencies
    from redundancy import robots
    from redundancy.exceptions import ModelError

    try:
        robots.example_robot_data_dir()
    except ModelError:
        pytest.skip("example-robot-data is not installed")
    monkeypatch.setattr(sys, "argv", [f"{arm}.py", "--out", str(short / arm)])
    runpy.run_path(str(EXAMPLES / f"{arm}.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert f"{arm}: 151 steps" in out
    html = (short / arm / "replay.html").read_text()
    assert "<html" in html.lower() and len(html) > 10_000
    s = json.loads((short / arm / "summary.json").read_text())
    assert s["steps"] == 151
    assert s["min_dmin_obstacle_m"] > 0.0 and s["min_dmin_self_m"] > 0.0
    assert s["max_ep_norm_m"] < 0.08  # m; the 6-DOF arms give way to the ball


def test_realtime_loop_example_runs(short, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["realtime_loop.py", "--seconds", "0.2"])
    runpy.run_path(str(EXAMPLES / "realtime_loop.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "200 steps at 1000 Hz" in out


def test_tour_notebook_runs(short, monkeypatch, tmp_path_factory):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    tmp = tmp_path_factory.mktemp("tour_tmp")
    monkeypatch.setenv("TMPDIR", str(tmp))  # the kernel's tempfile folder
    nb = nbformat.read(EXAMPLES / "tour.ipynb", as_version=4)
    nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(short)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    assert any("image/png" in o.get("data", {}) for o in outputs)  # a plot inline
    # it leaves nothing in its working directory: the replay goes to a temporary folder
    assert sorted(p.name for p in short.iterdir()) == [], list(short.iterdir())
    assert len(list(tmp.glob("*/replay.html"))) == 1


def test_mypy_passes_on_the_examples(monkeypatch):
    """The package's type hints (py.typed) are precise enough for user code like the
    examples."""
    api = pytest.importorskip("mypy.api")
    root = EXAMPLES.parent
    monkeypatch.setenv("MYPYPATH", str(root / "src"))
    out, err, code = api.run([str(EXAMPLES), "--cache-dir", str(root / ".mypy_cache")])
    assert code == 0, out + err
