"""Scenario files: every kind of mistake is a one-line error naming the field; the CLI exits
non-zero without a traceback; interrupted or diverging runs keep their log."""

import copy
import tomllib

import numpy as np
import pytest

import redundancy as rd
from redundancy.cli import main
from redundancy.outputs.log import read_log, write_log
from redundancy.reproduce import scenario_dir
from redundancy.scenario import build_scenario

BASE = tomllib.loads((scenario_dir() / "fig3_13abc.toml").read_text())


def broken(edit):
    raw = copy.deepcopy(BASE)
    edit(raw)
    return raw


def _set(path, value):
    def edit(raw):
        node = raw
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = value

    return edit


def _del(path):
    def edit(raw):
        node = raw
        for k in path[:-1]:
            node = node[k]
        del node[path[-1]]

    return edit


CASES = [
    ("unknown top-level key", _set(["colour"], "red"), r"^colour: unknown key$"),
    (
        "unknown nested key",
        _set(["tasks", "position", "wieght"], 1.0),
        r"^tasks\.position\.wieght: unknown key$",
    ),
    (
        "negative weight",
        _set(["tasks", "position", "weight"], -1.0),
        r"^tasks\.position\.weight: must be >= 0",
    ),
    ("wrong type", _set(["dt"], "fast"), r"^dt: must be a number"),
    ("non-finite", _set(["dt"], float("nan")), r"^dt: must be finite"),
    ("non-positive step", _set(["dt"], 0.0), r"^dt: must be > 0"),
    (
        "wrong shape",
        _set(["path", "start", "position"], [1.0, 2.0]),
        r"^path\.start\.position: must have shape \(3,\)",
    ),
    (
        "not a rotation",
        _set(["path", "start", "rotation"], [[1, 0, 0], [0, 1, 0], [0, 0, 2]]),
        r"path\.start\.rotation: not a rotation matrix",
    ),
    ("unknown robot", _set(["robot"], "r2d2"), r"^robot: unknown robot 'r2d2'"),
    ("unknown choice", _set(["damping", "mode"], "magic"), r"^damping\.mode: must be one of"),
    ("bad units", _set(["units"], "inch"), r"^units: must be one of"),
    ("missing robot", _del(["robot"]), r"^robot: missing$"),
    (
        "time not increasing",
        _set(["path", "waypoints"], [{"time": 1.0}, {"time": 0.5}]),
        r"^path\.waypoints\[1\]\.time: must increase",
    ),
    (
        "unreachable target",
        _set(["path", "waypoints"], [{"time": 1.0, "position": [9000.0, 0.0, 0.0]}]),
        r"^path\.waypoints\[0\]\.position: out of reach",
    ),
    ("wrong initial q", _set(["initial"], {"q": [0.0, 1.0]}), r"^initial\.q: must have shape"),
    (
        "obstacle task without obstacles",
        _set(["tasks", "obstacles"], {"weight": 1.0}),
        r"^tasks\.obstacles: no \[\[obstacles\]\]",
    ),
    (
        "bad obstacle kind",
        _set(["obstacles"], [{"kind": "cube", "radius": 1.0}]),
        r"^obstacles\[0\]\.kind: must be one of",
    ),
    (
        "negative radius",
        _set(["obstacles"], [{"kind": "sphere", "radius": -1.0, "center": [0, 0, 0]}]),
        r"^obstacles\[0\]\.radius: must be >= 0",
    ),
    (
        "task weight shape",
        _set(["tasks", "position", "weight"], [1.0, 2.0]),
        r"^tasks\.position: position weight: must be a scalar or have shape \(3,\)",
    ),
    (
        "joint index",
        _set(["tasks", "joint_limits"], {"joints": [9], "weight": 1.0}),
        r"^tasks\.joint_limits\.joints: must list whole numbers 1\.\.7",
    ),
]


@pytest.mark.parametrize("label, edit, pattern", CASES, ids=[c[0] for c in CASES])
def test_malformed_scenarios(label, edit, pattern):
    with pytest.raises(rd.ScenarioError, match=pattern) as info:
        build_scenario(broken(edit))
    assert "\n" not in str(info.value)


def test_cli_bad_file_exits_2_with_one_line(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text('robot = "rediestro"\ndt = -1\n')
    assert main(["run", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.strip().count("\n") == 0 and err.startswith("error: dt: must be > 0")
    assert main(["run", str(tmp_path / "missing.toml"), "--quiet"]) == 2
    assert "not found" in capsys.readouterr().err
    f.write_text("robot = [unclosed")
    assert main(["run", str(f), "--quiet"]) == 2
    assert "not valid TOML" in capsys.readouterr().err


def test_cli_run_writes_log_with_the_required_columns(tmp_path):
    out = tmp_path / "run"
    assert (
        main(
            [
                "run",
                str(scenario_dir() / "fig3_12ab.toml"),
                "--out",
                str(out),
                "--quiet",
                "--no-replay",
            ]
        )
        == 0
    )
    log = read_log(out / "log.csv")
    for col in [
        "t",
        *[f"q{i}" for i in range(1, 8)],
        *[f"qd{i}" for i in range(1, 8)],
        "px",
        "py",
        "pz",
        "ep_norm",
        "eo_norm",
        "cond",
        "wv",
    ]:
        assert col in log
    assert len(log["t"]) == 201 and np.isclose(log["t"][-1], 2.0)
    # the logged position is the forward kinematics of the logged joints
    robot = rd.robots.rediestro()
    k = 137
    q = np.array([log[f"q{i}"][k] for i in range(1, 8)])
    assert np.allclose(robot.fk(q)[:3, 3], [log["px"][k], log["py"][k], log["pz"][k]], atol=1e-8)
    assert (out / "position_error.png").stat().st_size > 1000


def test_interrupted_run_keeps_its_log(monkeypatch, tmp_path):
    sc = rd.load_scenario(scenario_dir() / "fig3_12ab.toml")
    calls = {"n": 0}
    real = sc.controller.step

    def flaky(q, t):
        calls["n"] += 1
        if calls["n"] == 50:
            raise KeyboardInterrupt
        return real(q, t)

    monkeypatch.setattr(sc.controller, "step", flaky)
    res = sc.run()
    assert not res.completed and "interrupted" in res.stop_reason
    assert len(res) == 49
    write_log(res, tmp_path / "log.csv")
    text = (tmp_path / "log.csv").read_text()
    assert text.rstrip().endswith(res.stop_reason) and "# stopped" in text


def test_divergence_stops_with_reason():
    raw = broken(_set(["damping"], {"mode": "fixed", "value": 0.0}))
    raw["tasks"] = {"position": {"weight": 10.0, "gain": 1.0}}  # rank 3 of 7, no damping
    res = build_scenario(raw).run()
    assert not res.completed and "positive definite" in res.stop_reason and len(res) == 0


def test_target_out_of_reach_stops_the_run():
    raw = broken(_set(["max_position_error"], 1.0))  # 1 mm in this file's units
    raw["tasks"]["position"]["gain"] = 0.0
    raw["tasks"]["position"]["weight"] = 1e-4  # 100 per m^2, against a damping of 1000
    raw["damping"]["value"] = 1000.0
    res = build_scenario(raw).run()
    assert not res.completed and "out of reach" in res.stop_reason
    assert 1 < len(res) < 201


def test_dh_robot_in_a_scenario_runs():
    raw = {
        "robot": {"dh": {"a": [0.3, 0.3, 0.2], "d": [0, 0, 0], "alpha_deg": [0, 0, 0]}},
        "dt": 0.01,
        "duration": 1.0,
        "path": {"waypoints": [{"time": 0.5, "position": [0.5, 0.3, 0.0]}]},
        "tasks": {"position": {"weight": 1e4, "gain": 10.0}},
    }
    res = build_scenario(raw).run()
    assert res.completed and res.columns["ep_norm"][-1] < 0.01
