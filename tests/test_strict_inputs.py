"""Nothing nonsensical accepted (issue 14): booleans are not numbers, a body is not paired
with itself, an SOI is larger than its obstacle, the start is inside the joint limits, gains
keep explicit Euler stable, and every error is one ``field: problem`` line."""

import copy
import re
import tomllib
import warnings

import numpy as np
import pytest

import redundancy as rd
from redundancy._validate import as_array, as_scalar
from redundancy.geometry import Capsule, Cylinder, Obstacle, Sphere
from redundancy.model.files import load_robot_file
from redundancy.reproduce import scenario_dir
from redundancy.scenario import build_scenario

BASE = tomllib.loads((scenario_dir() / "fig3_13abc.toml").read_text())  # units = "mm"
OBST = tomllib.loads((scenario_dir() / "soca_on.toml").read_text())
PANDA_ROBOT = (rd.__file__.rsplit("/", 1)[0]) + "/data/robots/panda.toml"


def edited(base, path, value):
    raw = copy.deepcopy(base)
    node = raw
    for k in path[:-1]:
        node = node[k] if isinstance(node, list) else node.setdefault(k, {})
    node[path[-1]] = value
    return raw


def one_line(call, pattern, error=rd.RedundancyError):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning before the error
        with pytest.raises(error) as info:
            call()
    msg = str(info.value)
    assert "\n" not in msg and re.search(pattern, msg), msg
    return msg


# ------------------------------------------------------------------ booleans
@pytest.mark.parametrize("value", [True, [0.5, True], [[1.0, 0.0], [np.True_, 1.0]],
                                   np.array([True, False]), [np.array([True]), [1.0]]])
def test_as_array_refuses_booleans(value):
    one_line(lambda: as_array(value, "x"), r"^x: must be numeric", rd.InputError)


@pytest.mark.parametrize("value", [True, False, np.True_])
def test_as_scalar_refuses_booleans(value):
    one_line(lambda: as_scalar(value, "x"), r"^x: must be a number", rd.InputError)


@pytest.mark.parametrize("path, value, field", [
    (["obstacles", 0, "center"], [0.5, 0.0, True], r"obstacles\[0\]\.center"),
    (["path", "start", "position"], [61.8, True, 1127.1], r"path\.start\.position"),
    (["tasks", "position", "weight"], [1.0, False, 1.0], r"tasks\.position\.weight"),
    (["initial", "q"], [0.0, 0.0, 0.0, True, 0.0, 0.0, 0.0], r"initial\.q"),
    (["damping", "value"], True, r"damping\.value"),
])
def test_scenario_bools_inside_arrays(path, value, field):
    base = OBST if path[0] == "obstacles" else BASE
    one_line(lambda: build_scenario(edited(base, path, value)), "^" + field + ": must be",
             rd.ScenarioError)


def test_robot_file_bool_in_dh(tmp_path):
    data = tomllib.loads(open(PANDA_ROBOT).read())
    line = next(ln for ln in open(PANDA_ROBOT).read().splitlines() if ln.startswith("d = "))
    vals = data["dh"]["d"]
    bad = "d = [true" + ", ".join([""] + [repr(float(v)) for v in vals[1:]]) + "]"
    f = tmp_path / "r.toml"
    f.write_text(open(PANDA_ROBOT).read().replace(line, bad, 1))
    one_line(lambda: load_robot_file(f), r"^dh\.d: must be numbers", rd.ModelError)


def test_from_dh_refuses_bool_entries():
    one_line(lambda: rd.Robot.from_dh([0.3, True, 0.3], [0, 0, 0], [0, 0, 0]), r"^a: ",
             rd.ModelError)


# ------------------------------------------------------------------ self pairs
def test_self_pair_of_a_body_with_itself(tmp_path):
    arm = rd.robots.panda()
    one_line(lambda: arm.with_self_pairs(add=[(2, 2)]), r"^self_pairs: pairs body 2 with itself")
    text = open(PANDA_ROBOT).read()
    assert "[self_pairs]" in text
    f = tmp_path / "r.toml"
    f.write_text(text.replace("[self_pairs]", "[self_pairs]\ninclude = [[3, 3]]", 1))
    one_line(lambda: load_robot_file(f), r"^self_pairs\.include\[0\]: pairs body 3 with itself",
             rd.ModelError)


# ------------------------------------------------------------------ SOI
def test_scenario_soi_no_larger_than_its_obstacle():
    one_line(lambda: build_scenario(edited(OBST, ["obstacles", 0, "soi_margin"], 0.0)),
             r"^obstacles\[0\] \('ball'\)\.soi_margin: must be > 0", rd.ScenarioError)


@pytest.mark.parametrize("shape, soi, ok", [
    (Sphere([0, 0, 0], 0.1), Sphere([0, 0, 0], 0.1), False),  # equal
    (Sphere([0, 0, 0], 0.1), Sphere([0, 0, 0], 0.05), False),  # smaller
    (Sphere([0, 0, 0], 0.1), Sphere([0.15, 0, 0], 0.2), False),  # larger but off centre
    (Sphere([0, 0, 0], 0.1), Sphere([0.05, 0, 0], 0.2), True),
    (Capsule([0, 0, 0], [0, 0, 1], 0.1), Capsule([0, 0, 0], [0, 0, 1], 0.1), False),
    (Capsule([0, 0, 0], [0, 0, 1], 0.1), Capsule([0, 0, -0.1], [0, 0, 1.1], 0.2), True),
    (Cylinder([0, 0, 0], [0, 0, 1], 0.1), Cylinder([0, 0, 0], [0, 0, 1], 0.1), False),
    (Cylinder([0, 0, 0], [0, 0, 1], 0.1), Capsule([0, 0, 0], [0, 0, 1], 0.2), True),
])
def test_explicit_soi_must_enclose_the_obstacle(shape, soi, ok):
    if ok:
        assert Obstacle(shape, soi_shape=soi).soi == soi
    else:
        one_line(lambda: Obstacle(shape, soi_shape=soi), r"^Obstacle\.soi_shape: must enclose",
                 rd.InputError)


def test_avoided_obstacle_without_soi_margin():
    ball = rd.MovingObstacle(Sphere([0.3, 0.4, 0.5], 0.07), name="ball")
    one_line(lambda: rd.ObstacleTask([ball], 1e4), r"^obstacle 0 \('ball'\): its SOI must be",
             rd.InputError)
    rd.ObstacleTask([ball], 0.0)  # measured only: fine


# ------------------------------------------------------------------ initial q, gains
def test_initial_q_outside_the_limits_names_the_joint():
    arm = rd.robots.rediestro()
    q = np.degrees(arm.home).tolist()
    q[2] = np.degrees(arm.lower[2]) - 5.0
    one_line(lambda: build_scenario(edited(BASE, ["initial"], {"q_deg": q})),
             r"^initial\.q: joint 3 \(q3\) starts at .* outside the robot's lower limit",
             rd.ScenarioError)


def test_initial_q_outside_the_task_limits():
    raw = edited(BASE, ["tasks", "joint_limits"],
                 {"weight": 1.0, "joints": [4], "lower_deg": [-170, -170, -170, 170, -170, -170,
                                                              -170]})  # fmt: skip
    one_line(lambda: build_scenario(raw), r"^initial\.q: joint 4 .* tasks\.joint_limits' lower",
             rd.ScenarioError)


def test_no_shipped_scenario_starts_outside_its_limits():
    """The rule is an error, not a warning, because no shipped scenario breaks it."""
    for f in sorted(scenario_dir().glob("*.toml")):
        s = rd.load_scenario(f)
        assert s.robot.within_limits(s.q0), f.name


@pytest.mark.parametrize("task, extra", [
    ("position", {"weight": 1.0}), ("orientation", {"weight": 1.0}),
    ("joint_limits", {"weight": 1.0}), ("self_collision", {"weight": 1.0, "margin": 10.0}),
    ("obstacles", {"weight": 1.0}),
])
def test_gain_times_dt_at_least_two_is_refused(task, extra):
    raw = copy.deepcopy(OBST)
    raw["tasks"][task] = {**extra, "gain": 250.0}  # 250 1/s * 0.01 s = 2.5
    msg = one_line(lambda: build_scenario(raw), rf"^tasks\.{task}\.gain: gain \* dt = ",
                   rd.ScenarioError)
    assert "unstable" in msg
    raw["tasks"][task]["gain"] = 199.0  # K dt = 1.99: stable
    build_scenario(raw)
    raw["dt"] = 0.02  # the same gain at a longer step
    one_line(lambda: build_scenario(raw), rf"^tasks\.{task}\.gain: ", rd.ScenarioError)


# ------------------------------------------------------------------ primitives, paths
@pytest.mark.parametrize("make", [lambda r: Capsule([0, 0, 0], [0, 0, 1], r),
                                  lambda r: Cylinder([0, 0, 0], [0, 0, 1], r),
                                  lambda r: Sphere([0, 0, 0], r)])
def test_negative_radius_from_python(make):
    one_line(lambda: make(-0.01), r"^(Capsule|Cylinder|Sphere)\.radius: must be >= 0",
             rd.InputError)
    assert make(0.0).radius == 0.0


@pytest.mark.parametrize("t", [np.nan, np.inf, -np.inf])
def test_path_refuses_non_finite_times(t):
    R = np.eye(3)
    one_line(lambda: rd.Path.waypoints([0.0, t], [[0, 0, 0], [0, 0, 1]], [R, R]), r"^times: ",
             rd.InputError)
    one_line(lambda: rd.Path.linear([0, 0, 0], R, [0, 0, 1], R, 1.0)(t), r"^t: must be finite",
             rd.InputError)


# ------------------------------------------------------------------ message form
def test_oversized_value_is_cut():
    msg = one_line(lambda: build_scenario(edited(BASE, ["dt"], "x" * 100_000)), r"^dt: ",
                   rd.ScenarioError)
    assert len(msg) < 160
    msg = one_line(lambda: build_scenario(edited(BASE, ["tasks", "position", "weight"],
                                                 ["1"] * 50_000)), r"^tasks\.position\.weight")
    assert len(msg) < 160


def test_deeply_nested_file_is_one_line_error(tmp_path):
    f = tmp_path / "deep.toml"
    f.write_text('robot = "rediestro"\nduration = 1.0\nx = ' + "[" * 600 + "]" * 600 + "\n")
    one_line(lambda: rd.load_scenario(f), r"^deep\.toml: nested too deeply", rd.ScenarioError)
    one_line(lambda: load_robot_file(f), r"^deep\.toml: nested too deeply", rd.ModelError)
    from redundancy.sweep.spec import parse_sweep

    sweep = tmp_path / "sweep.toml"
    sweep.write_text(f'base = "{f}"\n')  # the sweep reads its base the same way
    one_line(lambda: parse_sweep(sweep), r"^deep\.toml: nested too deeply", rd.ScenarioError)


def test_misspelt_key_gets_a_suggestion(tmp_path):
    raw = copy.deepcopy(BASE)
    raw["tasks"]["postion"] = raw["tasks"].pop("position")
    one_line(lambda: build_scenario(raw),
             r"^tasks\.postion: unknown key \(did you mean 'position'\?\)$", rd.ScenarioError)
    raw = edited(BASE, ["duraton"], 2.0)
    one_line(lambda: build_scenario(raw), r"^duraton: unknown key \(did you mean 'duration'\?\)$")
    f = tmp_path / "r.toml"
    f.write_text(open(PANDA_ROBOT).read().replace("\nvelocity = ", "\nvelocty = ", 1))
    one_line(lambda: load_robot_file(f),
             r"^limits\.velocty: unknown key \(did you mean 'velocity'\?\)$", rd.ModelError)


@pytest.mark.parametrize("task", ["obstacles", "self_collision"])
def test_misspelt_required_key_is_named_not_missing(task):
    raw = copy.deepcopy(OBST)
    raw["tasks"].setdefault(task, {"weight": 1.0, "margin": 10.0})
    raw["tasks"][task]["wieght"] = raw["tasks"][task].pop("weight")
    one_line(lambda: build_scenario(raw),
             rf"^tasks\.{task}\.wieght: unknown key \(did you mean 'weight'\?\)$",
             rd.ScenarioError)
    del raw["tasks"][task]["wieght"]  # nothing like it: then it is missing
    one_line(lambda: build_scenario(raw), rf"^tasks\.{task}\.weight: missing$", rd.ScenarioError)


def test_weight_overflow_names_the_field_without_a_warning():
    for path in (["tasks", "position", "weight"], ["tasks", "obstacles", "weight"]):
        raw = edited(OBST | {"units": "mm"}, path, 1e308)
        one_line(lambda raw=raw, p=path: build_scenario(raw),
                 "^" + re.escape(".".join(map(str, path))) + r": too large", rd.ScenarioError)


def test_speed_limits_key_is_accepted():
    """Regression: ``speed_limits`` was read after the unknown-key check and always refused."""
    s = build_scenario(edited(BASE, ["speed_limits"], True))
    assert s.controller is not None
