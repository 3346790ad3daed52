"""``redundancy verify``: a logged run re-computed with pinocchio (kinematics) and coal
(distances) agrees with the run; a tampered log does not.

Every shipped scenario is run for its first 0.5 s (the whole set in full would add about a
minute to the suite), streamed to a log as ``redundancy run`` does, and verified at every
logged step; one scenario is run in full through ``redundancy run --verify``.
"""

import dataclasses
import json

import numpy as np
import pytest

pytest.importorskip("pinocchio")
pytest.importorskip("coal")

import redundancy as rd  # noqa: E402
from redundancy.cli import main  # noqa: E402
from redundancy.outputs.artifacts import prepare_dir, run_logged, scene, write_trace  # noqa: E402
from redundancy.outputs.log import atomic_write  # noqa: E402
from redundancy.reproduce import scenario_dir  # noqa: E402
from redundancy.verify import verify  # noqa: E402

SHIPPED = sorted(p.stem for p in scenario_dir().glob("*.toml"))


def test_shipped_scenarios_match_the_repository_copies():
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1] / "scenarios"
    if repo.is_dir():
        assert sorted(p.stem for p in repo.glob("*.toml")) == SHIPPED
        for name in SHIPPED:
            assert (repo / f"{name}.toml").read_text() == (
                scenario_dir() / f"{name}.toml"
            ).read_text()


def test_verify_every_shipped_scenario(tmp_path):
    worst = {"kin": 0.0, "dist": 0.0, "exact": 0}
    for name in SHIPPED:
        sc = rd.load_scenario(scenario_dir() / f"{name}.toml")
        sc = dataclasses.replace(sc, duration=min(sc.duration, 0.5))
        out = prepare_dir(tmp_path / name)
        res = run_logged(sc, out)
        atomic_write(out / "scene.json", json.dumps(scene(sc)))
        write_trace(res, out / "trace.npz")
        r = verify(out)
        assert r["ok"], (name, r["line"])
        k, d = r["kinematics"], r["distances"]
        assert k["max_position_diff_m"] <= 1e-9 and k["max_frame_diff"] <= 1e-9, name
        assert k["frames_checked"] == len(res)
        for key in ("obstacle", "self"):
            assert d[key]["max_abs_diff_m"] <= 1e-6 and d[key]["bound_violations"] == 0, name
            worst["exact"] += d[key]["exact_steps"]
        assert r["euler_max_residual_rad"] <= 1e-12
        worst["kin"] = max(worst["kin"], k["max_position_diff_m"])
    assert worst["exact"] > 100  # the distance comparison was exercised


def test_run_verify_cli_and_a_tampered_log(tmp_path, capsys):
    out = tmp_path / "sca"
    code = main(["run", str(scenario_dir() / "sca_on.toml"), "--out", str(out), "--quiet",
                 "--no-replay", "--verify"])
    text = capsys.readouterr().out
    assert code == 0 and "agrees" in text, text
    report = json.loads((out / "verify.json").read_text())
    assert report["ok"] and report["steps_checked"] == 301
    # move the logged end effector by 1 um at one step: verify must notice
    lines = (out / "log.csv").read_text().splitlines(keepends=True)
    head = lines[0].strip().split(",")
    i = head.index("px")
    row = lines[150].split(",")
    row[i] = repr(float(row[i]) + 1e-6)
    lines[150] = ",".join(row)
    (out / "log.csv").write_text("".join(lines))
    assert main(["verify", str(out)]) == 1
    assert "DISAGREES" in capsys.readouterr().out
    assert not json.loads((out / "verify.json").read_text())["ok"]


@pytest.mark.parametrize(("name", "cylinder"), [("soca_off", True), ("panda_moca_w10", False)])
def test_verify_reports_penetrations(tmp_path, name, cylinder):
    """Both runs drive the arm into an unavoided ball. REDIESTRO's bodies are flat
    cylinders, where coal's overlap depth is not a reference (compared by sign, and said
    so); the Panda's are spheres and capsules, whose depths are compared too."""
    sc = rd.load_scenario(scenario_dir() / f"{name}.toml")
    out = prepare_dir(tmp_path / name)
    res = run_logged(sc, out)
    atomic_write(out / "scene.json", json.dumps(scene(sc)))
    write_trace(res, out / "trace.npz")
    r = verify(out)
    d = r["distances"]["obstacle"]
    assert np.nanmin(res.columns["dmin_obstacle"]) < -0.05  # a deep overlap
    assert r["ok"] and r["penetration"] and d["penetrating_steps"] > 0
    assert d["sign_disagreements"] == 0 and d["first_penetration_t"] is not None
    if cylinder:
        assert d["coal_depth_not_compared"] > 0 and any("EPA" in n for n in r["notes"])
    else:
        assert d["coal_depth_not_compared"] == 0 and d["max_depth_diff_m"] <= 1e-6


def test_verify_without_engines_is_one_line(monkeypatch, tmp_path, capsys):
    import builtins

    real = builtins.__import__

    def no_coal(name, *a, **k):
        if name == "coal":
            raise ImportError("No module named 'coal'", name="coal")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_coal)
    code = main(["verify", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("error: verify: needs pinocchio and coal")
    assert err.count("\n") == 1


def test_verify_of_a_directory_without_a_run(tmp_path, capsys):
    assert main(["verify", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "log.csv" in err
