"""Bad input must give a one-line error naming the field or argument (a RedundancyError from
the API; ``error: ...`` on stderr and exit 2 from the CLI), never a traceback or a silently
wrong result.

Every test asserts the correct behaviour. Those named in ``KNOWN_VIOLATIONS`` still fail
and are marked ``xfail(strict=True)``: a fix turns them into an XPASS (a failure) until the
name is dropped from the set. Failures are reported without a Python traceback
(``pytest.fail(pytrace=False)``): formatting many expected tracebacks through numpy and numba
frames would cost seconds.
"""

import copy
import re
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

import redundancy as rd
from redundancy.cli import main
from redundancy.model.files import load_robot_file
from redundancy.model.urdf import load_urdf_robot
from redundancy.reproduce import scenario_dir
from redundancy.scenario import build_scenario

URDF_DIR = Path(__file__).parent / "data" / "urdf"
BASE = tomllib.loads((scenario_dir() / "fig3_13abc.toml").read_text())  # units = "mm"
OBST = tomllib.loads((scenario_dir() / "fig3_17_w1e-2.toml").read_text())
Z3 = [0.0, 0.0, 0.0]


# Violations the audit found that are not fixed yet: these tests are expected to fail
# (strict: a fix turns them into failures until the name is removed from this set).
KNOWN_VIOLATIONS: set[str] = set()
_REASONS: dict[str, str] = {}


def xfail(reason):
    """Record why a test was written (the audit's finding); see KNOWN_VIOLATIONS."""

    def mark(fn):
        _REASONS[fn.__name__] = reason
        return fn

    return mark


@pytest.fixture(autouse=True)
def _known_violation(request):
    if request.node.name in KNOWN_VIOLATIONS:
        reason = _REASONS.get(request.node.originalname, "known violation")
        request.applymarker(pytest.mark.xfail(strict=True, reason=reason))


def check(call, pattern=None, error=rd.RedundancyError, *, no_warnings=False):
    """Assert that ``call()`` raises ``error`` with a one-line message matching ``pattern``;
    return the message. Anything else fails the test with a one-line reason."""
    problem = ""
    with warnings.catch_warnings():
        warnings.simplefilter("error" if no_warnings else "ignore")
        try:
            call()
        except error as exc:
            msg = str(exc)
            if "\n" in msg:
                problem = f"multi-line message: {msg!r}"
            elif pattern is not None and not re.search(pattern, msg):
                problem = f"{pattern!r} not found in {type(exc).__name__}: {msg!r}"
            else:
                return msg
        except Exception as exc:  # a traceback for the user
            first = (str(exc).strip().splitlines() or [""])[0]
            problem = f"{type(exc).__name__} instead of {error.__name__}: {first[:200]}"
        else:
            problem = f"no {error.__name__} raised (the input was accepted)"
    pytest.fail(problem, pytrace=False)


def cli(argv, capsys):
    """(exit code, stderr) of the CLI; a traceback fails the test with a one-line reason."""
    problem = ""
    try:
        code = main(argv)
    except Exception as exc:
        problem = f"traceback: {type(exc).__name__}: {(str(exc).splitlines() or [''])[0]}"
    if problem:
        pytest.fail(problem, pytrace=False)
    return code, capsys.readouterr().err


def assert_one_line_error(code, err, start="error: "):
    assert code == 2, (code, err)
    assert err.startswith(start) and err.strip().count("\n") == 0, err


def edited(base, path, value):
    """A deep copy of scenario ``base`` with ``path`` (keys and list indices) set to ``value``."""
    raw = copy.deepcopy(base)
    node = raw
    for k in path[:-1]:
        node = node[k] if isinstance(node, list) else node.setdefault(k, {})
    node[path[-1]] = value
    return raw


@pytest.fixture(scope="module")
def arm():
    return rd.robots.rediestro()


@pytest.fixture
def pose(arm):
    T = arm.fk(arm.home)
    return T[:3, 3].copy(), T[:3, :3].copy()


@pytest.fixture
def ctrl(arm, pose):
    ball = rd.MovingObstacle(rd.geometry.Sphere([0.3, 0.4, 0.5], 0.07), soi_margin=0.03)
    tasks = [rd.PositionTask(rd.Path.hold(*pose), 1e7, 10.0), rd.ObstacleTask([ball], 1e4)]
    return rd.Controller(arm, tasks)


# ============================================================== scenarios: already correct
GOOD_SCENARIO_ERRORS = [
    ("number as string", BASE, ["dt"], "fast", r"^dt: must be a number"),
    ("nan in weight array", BASE, ["tasks", "position", "weight"], [1.0, float("nan"), 1.0],
     r"^tasks\.position\.weight: must be finite"),
    ("negative entry in weight array", BASE, ["tasks", "position", "weight"], [1.0, -1.0, 1.0],
     r"^tasks\.position\.weight: must be >= 0"),
    ("gain bool", BASE, ["tasks", "position", "gain"], True, r"^tasks\.position\.gain: must be"),
    ("weight table", BASE, ["tasks", "position", "weight"], {"a": 1},
     r"^tasks\.position\.weight: must be numbers"),
    ("waypoints a table", BASE, ["path", "waypoints"], {"time": 1.0},
     r"^path\.waypoints: must be an array of tables"),
    ("waypoint not a table", BASE, ["path", "waypoints"], [1],
     r"^path\.waypoints\[0\]: must be a table"),
    ("waypoint time missing", BASE, ["path", "waypoints"], [{"position": [0, 0, 1000.0]}],
     r"^path\.waypoints\[0\]\.time: missing$"),
    ("ragged rotation", BASE, ["path", "waypoints"],
     [{"time": 2.0, "rotation": [[1, 0, 0], [0, 1], [0, 0, 1]]}],
     r"^path\.waypoints\[0\]\.rotation: must be numbers"),
    ("rotation too deep", BASE, ["path", "waypoints"],
     [{"time": 2.0, "rotation": [[[1, 0, 0], [0, 1, 0], [0, 0, 1]]]}],
     r"^path\.waypoints\[0\]\.rotation: must have shape \(3, 3\)"),
    ("initial q nan", BASE, ["initial"], {"q": [0.0] * 6 + [float("nan")]},
     r"^initial\.q: must be finite"),
    ("zero duration", BASE, ["duration"], 0.0, r"^duration: must be > 0"),
    ("empty dh", BASE, ["robot"], {"dh": {"a": [], "d": [], "alpha": []}}, r"^robot\.dh\.a: "),
    ("motion a string", OBST, ["obstacles", 0, "motion"], "linear",
     r"^obstacles\[0\]\.motion: must be a table"),
    ("motion type unknown", OBST, ["obstacles", 0, "motion"], {"type": "circle"},
     r"^obstacles\[0\]\.motion\.type: must be one of"),
    ("obstacle centre string", OBST, ["obstacles", 0, "center"], "0,0,0",
     r"^obstacles\[0\]\.center: must be numbers"),
    ("periodic period zero", OBST, ["obstacles", 0, "motion"],
     {"type": "periodic", "amplitude": [1, 0, 0], "period": 0},
     r"^obstacles\[0\]\.motion\.period: must be > 0"),
    ("obstacle weight negative", OBST, ["tasks", "obstacles", "weight"], -1.0,
     r"^tasks\.obstacles\.weight: must be >= 0"),
]


@pytest.mark.parametrize("label, base, path, value, pattern", GOOD_SCENARIO_ERRORS,
                         ids=[c[0] for c in GOOD_SCENARIO_ERRORS])
def test_scenario_errors_that_already_name_the_field(label, base, path, value, pattern):
    check(lambda: build_scenario(edited(base, path, value)), pattern, rd.ScenarioError)


def test_cli_one_line_for_toml_nan_and_wrong_types(tmp_path, capsys):
    f = tmp_path / "s.toml"
    for body, start in [
        ('robot = "panda"\nduration = 1.0\n[tasks.position]\nweight = [1.0, nan, 1.0]\n',
         "error: tasks.position.weight: must be finite"),
        ("robot = 5\nduration = 1.0\n", "error: robot: must be a table"),
        ('robot = "panda"\nduration = 1.0\n[initial]\nq = [[0, 0, 0, 0, 0, 0, 0]]\n',
         "error: initial.q: must have shape (7,)"),
    ]:
        f.write_text(body)
        assert_one_line_error(*cli(["run", str(f), "--out", str(tmp_path / "o"), "--quiet"],
                                   capsys), start)


# ============================================================== scenarios: violations
STRINGY = [
    ("position as strings", ["path", "start", "position"], ["61.8", "231.4", "1127.1"],
     r"^path\.start\.position: "),
    ("weight as string", ["tasks", "position", "weight"], "10", r"^tasks\.position\.weight: "),
    ("weight as bool", ["tasks", "position", "weight"], True, r"^tasks\.position\.weight: "),
    ("initial q as strings", ["initial"], {"q": ["0"] * 7}, r"^initial\.q: "),
    ("damping value as string", ["damping", "value"], "1", r"^damping\.value: "),
    ("waypoint position bools", ["path", "waypoints"],
     [{"time": 2.0, "position": [True, False, True]}], r"^path\.waypoints\[0\]\.position: "),
]


@xfail("scenario.Table.array casts with np.asarray(dtype=float): strings and booleans are "
       "silently accepted as numbers")
@pytest.mark.parametrize("label, path, value, pattern", STRINGY, ids=[c[0] for c in STRINGY])
def test_scenario_strings_and_bools_are_not_numbers(label, path, value, pattern):
    check(lambda: build_scenario(edited(BASE, path, value)), pattern, rd.ScenarioError)


@xfail("the out-of-reach check in build_scenario reports the start pose as "
       "'path.waypoints[-1].position'")
def test_scenario_unreachable_start_names_path_start():
    raw = edited(BASE, ["path", "start", "position"], [9000.0, 0.0, 0.0])
    check(lambda: build_scenario(raw), r"^path\.start\.position: out of reach", rd.ScenarioError)


@xfail("build_scenario enumerates 'obstacles' without checking it is an array: TypeError for "
       "an int, 'obstacles[0]: must be a table' (a key of the table) for a table")
@pytest.mark.parametrize("value", [5, {"kind": "sphere", "radius": 1.0}], ids=["int", "table"])
def test_scenario_obstacles_not_an_array(value):
    check(lambda: build_scenario(edited(OBST, ["obstacles"], value)),
          r"^obstacles: must be an array of tables", rd.ScenarioError)


@xfail("damping.value of the wrong length reaches np.broadcast_to in Controller: ValueError")
@pytest.mark.parametrize("value", [[1.0, 2.0], [[1.0] * 7]], ids=["length 2", "2-D"])
def test_scenario_damping_value_shape(value):
    check(lambda: build_scenario(edited(BASE, ["damping", "value"], value)),
          r"^damping(\.value)?: ", rd.ScenarioError)


@xfail("joint_limits.buffer of the wrong shape reaches np.broadcast_to in JointLimitTask")
@pytest.mark.parametrize("key, value", [("buffer", [0.1, 0.2]), ("buffer", [[0.1] * 7]),
                                        ("buffer_deg", [10.0, 20.0])])
def test_scenario_joint_limit_buffer_shape(key, value):
    raw = edited(BASE, ["tasks", "joint_limits"], {"weight": 1.0, key: value})
    check(lambda: build_scenario(raw), r"^tasks\.joint_limits(\.buffer(_deg)?)?: ",
          rd.ScenarioError)


@xfail("joints = [] is an IndexError (float index array) in build_scenario")
def test_scenario_joint_limits_empty_joint_list():
    raw = edited(BASE, ["tasks", "joint_limits"], {"weight": 1.0, "joints": []})
    problem = ""
    try:
        build_scenario(raw)  # no joints at all: accepting it (a no-op task) is fine too
    except rd.ScenarioError as exc:
        assert str(exc).startswith("tasks.joint_limits.joints: ")
    except Exception as exc:
        problem = f"{type(exc).__name__}: {exc}"
    if problem:
        pytest.fail(problem, pytrace=False)


@xfail("joints = [true] passes isinstance(j, int) and silently means joint 1")
def test_scenario_joint_limits_bool_joint():
    raw = edited(BASE, ["tasks", "joint_limits"], {"weight": 1.0, "joints": [True]})
    check(lambda: build_scenario(raw), r"^tasks\.joint_limits\.joints: ", rd.ScenarioError)


@xfail("_pose never calls done() on [path.start]: a misspelt key is silently ignored")
def test_scenario_path_start_unknown_key():
    raw = edited(BASE, ["path", "start", "positon"], [0.0, 0.0, 1.0])
    check(lambda: build_scenario(raw), r"^path\.start\.positon: unknown key$", rd.ScenarioError)


@xfail("a finite weight that overflows in the mm -> SI conversion emits a RuntimeWarning and "
       "is reported as 'tasks.position: ... got a NaN or inf', not by its field")
def test_scenario_weight_overflowing_the_unit_conversion():
    raw = edited(BASE, ["tasks", "position", "weight"], 1e308)
    check(lambda: build_scenario(raw), r"^tasks\.position\.weight: ", rd.ScenarioError,
          no_warnings=True)


def _urdf_scenario(**robot):
    return {"robot": {"urdf": "arm.urdf", "base_link": "world", "tip_link": "tool",
                      "package_dirs": ["."], **robot}, "duration": 0.05}


def test_urdf_scenario_errors_already_correct():
    for robot, pattern in [({"urdf": 5}, r"^robot\.urdf: must be a string"),
                           ({"urdf": "gone.urdf"}, r"^robot: URDF file not found"),
                           ({"bodies": "x"}, r"^robot: bodies: must be a list of tables"),
                           ({"colour": "red"}, r"^robot\.colour: unknown key$")]:
        check(lambda robot=robot: build_scenario(_urdf_scenario(**robot), base_dir=URDF_DIR),
              pattern, rd.ScenarioError)


@xfail("scenario._robot uses package_dirs unchecked: an int or a list of ints is a TypeError, "
       "a string is split into one-letter directories")
@pytest.mark.parametrize("dirs", [5, [5], "meshes"], ids=["int", "list of int", "string"])
def test_scenario_urdf_package_dirs_type(dirs):
    check(lambda: build_scenario(_urdf_scenario(package_dirs=dirs), base_dir=URDF_DIR),
          r"^robot\.package_dirs: ", rd.ScenarioError)


@xfail("model/urdf._override_rows checks the shapes of p0/p1 but not that they are finite")
def test_urdf_body_override_nan_point():
    bodies = [{"link": "l1", "kind": "sphere", "center": [float("nan"), 0, 0], "radius": 0.1}]
    check(lambda: load_urdf_robot(URDF_DIR / "arm.urdf", "world", "tool",
                                  package_dirs=[URDF_DIR], bodies=bodies),
          r"bodies\[0\]", rd.ModelError)


@xfail("load_scenario reads with Path.read_text(): a non-UTF-8 file is a UnicodeDecodeError")
def test_scenario_not_utf8(tmp_path):
    f = tmp_path / "s.toml"
    f.write_bytes(b"\xff\xfe name = 1\n")
    check(lambda: rd.load_scenario(f), r"s\.toml", rd.ScenarioError)


@xfail("a scenario's robot .toml with a malformed key: load_robot_file raises ValueError, "
       "which scenario._robot does not wrap")
def test_scenario_with_broken_robot_file(tmp_path):
    (tmp_path / "r.toml").write_text('[dh]\na = "x"\nd = [0]\nalpha = [0]\n')
    (tmp_path / "s.toml").write_text('robot = "r.toml"\nduration = 1.0\n')
    check(lambda: rd.load_scenario(tmp_path / "s.toml"), r"^robot: .*dh\.a\b", rd.ScenarioError)


# ============================================================== robot files
BODIES = """
[[bodies]]
link = 0
kind = "capsule"
p0 = [0.0, 0.0, 0.0]
p1 = [0.0, 0.0, 0.1]
radius = 0.05

[[bodies]]
link = 3
kind = "sphere"
center = [0.0, 0.0, 0.0]
radius = 0.04
"""
DH = """
[dh]
a = [0.3, 0.3, 0.2]
d = [0.1, 0.0, 0.0]
alpha = [1.5707963, 0.0, 0.0]
"""
SELF = """
[self_pairs]
auto = true
skip_links = 1
"""
ROBOT = ("""\
name = "arm3"
tip = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1]]
characteristic_length = 0.3
#TOP
""" + DH + """
[limits]
lower = [-2.0, -2.0, -2.0]
upper = [2.0, 2.0, 2.0]
velocity = [1.0, 1.0, 1.0]

[home]
q = [0.1, 0.2, 0.3]
""" + SELF + BODIES)
TIP = "tip = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1]]"


def robot_file(tmp_path, edits):
    text = ROBOT
    for old, new in edits:
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    f = tmp_path / "r.toml"
    f.write_text(text)
    return f


def test_robot_file_template_loads(tmp_path):
    r = load_robot_file(robot_file(tmp_path, []))
    assert r.n == 3 and r.bodies.shape == (2, 9) and r.self_pairs.shape == (1, 2)


GOOD_ROBOT_ERRORS = [
    ("alpha missing", [("alpha = [1.5707963, 0.0, 0.0]\n", "")], r"^dh\.alpha: missing"),
    ("d short", [("d = [0.1, 0.0, 0.0]", "d = [0.1]")], r"^dh\.d: must have shape"),
    ("alpha nan", [("alpha = [1.5707963", "alpha = [nan")], r"^dh\.alpha: must be finite"),
    ("lower short", [("lower = [-2.0, -2.0, -2.0]", "lower = [-2.0]")], r"limits\.lower"),
    ("tip 3x3", [(TIP, "tip = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]")], r"^tip: "),
    ("body kind unknown", [('kind = "capsule"', 'kind = "box"')], r"^bodies\[0\]\.kind: "),
    ("unknown top-level key", [("#TOP", "colour = 1")], r"^colour: unknown key"),
]


@pytest.mark.parametrize("label, edits, pattern", GOOD_ROBOT_ERRORS,
                         ids=[c[0] for c in GOOD_ROBOT_ERRORS])
def test_robot_file_errors_already_correct(tmp_path, label, edits, pattern):
    f = robot_file(tmp_path, edits)
    check(lambda: load_robot_file(f), pattern, rd.ModelError)


BAD_ROBOT_FILES = [
    ("a a string", [("a = [0.3, 0.3, 0.2]", 'a = "x"')], "dh.a"),
    ("a a table", [("a = [0.3, 0.3, 0.2]", "a = { x = 1 }")], "dh.a"),
    ("a as strings", [("a = [0.3, 0.3, 0.2]", 'a = ["0.3", "0.3", "0.2"]')], "dh.a"),
    ("a missing", [("a = [0.3, 0.3, 0.2]\n", "")], "dh.a"),
    ("dh not a table", [(DH, ""), ("#TOP", "dh = 5")], "dh"),
    ("dh unknown key", [("[dh]\n", "[dh]\noffsets = [1.0, 1.0, 1.0]\n")], "dh.offsets"),
    ("limits misspelt key", [("upper = [2.0", "uper = [2.0")], "limits.uper"),
    ("lower nan", [("lower = [-2.0", "lower = [nan")], "limits.lower"),
    ("velocity negative", [("velocity = [1.0", "velocity = [-1.0")], "limits.velocity"),
    ("velocity nan", [("velocity = [1.0", "velocity = [nan")], "limits.velocity"),
    ("velocity a string", [("velocity = [1.0, 1.0, 1.0]", 'velocity = "fast"')],
     "limits.velocity"),
    ("home nan", [("q = [0.1", "q = [nan")], "home.q"),
    ("home unknown key", [("[home]\n", "[home]\nq_degs = 1\n")], "home.q_degs"),
    ("tip nan", [("[0, 0, 1, 0.1]", "[0, 0, nan, 0.1]")], "tip"),
    ("tip not rigid", [("[[1, 0, 0, 0], [0, 1, 0, 0]", "[[2, 0, 0, 0], [0, 1, 0, 0]")], "tip"),
    ("tip ragged", [("[[1, 0, 0, 0], [0, 1, 0, 0]", "[[1, 0, 0], [0, 1, 0, 0]")], "tip"),
    ("tip a string", [(TIP, 'tip = "x"')], "tip"),
    ("body kind a list", [('kind = "capsule"', "kind = [1]")], "bodies[0].kind"),
    ("body link a string", [("link = 0", 'link = "base"')], "bodies[0].link"),
    ("body link fractional", [("link = 0", "link = 0.5")], "bodies[0].link"),
    ("body radius negative", [("radius = 0.05", "radius = -0.05")], "bodies[0].radius"),
    ("body radius nan", [("radius = 0.05", "radius = nan")], "bodies[0].radius"),
    ("body radius a string", [("radius = 0.05", 'radius = "big"')], "bodies[0].radius"),
    ("body p0 a string", [("p0 = [0.0, 0.0, 0.0]", 'p0 = "x"')], "bodies[0].p0"),
    ("body p0 nan", [("p0 = [0.0, 0.0, 0.0]", "p0 = [nan, 0.0, 0.0]")], "bodies[0].p0"),
    ("capsule without p0", [("p0 = [0.0, 0.0, 0.0]\n", "")], "bodies[0].p0"),
    ("body unknown key", [("radius = 0.05", "radius = 0.05\ncolour = 1")], "bodies[0].colour"),
    ("bodies an int", [(BODIES, ""), ("#TOP", "bodies = 5")], "bodies"),
    ("bodies of ints", [(BODIES, ""), ("#TOP", "bodies = [1]")], "bodies[0]"),
    ("self_pairs an int", [(SELF, ""), ("#TOP", "self_pairs = 5")], "self_pairs"),
    ("skip_links a string", [("skip_links = 1", 'skip_links = "x"')], "self_pairs.skip_links"),
    ("exclude not pairs", [("skip_links = 1", "skip_links = 1\nexclude = [1, 2]")],
     "self_pairs.exclude"),
    ("include a triple", [("skip_links = 1", "skip_links = 1\ninclude = [[0, 1, 1]]")],
     "self_pairs.include"),
    ("auto a string", [("auto = true", 'auto = "no"')], "self_pairs.auto"),
    ("characteristic_length nan", [("characteristic_length = 0.3", "characteristic_length = nan")],
     "characteristic_length"),
    ("characteristic_length negative",
     [("characteristic_length = 0.3", "characteristic_length = -1.0")], "characteristic_length"),
    ("characteristic_length a string",
     [("characteristic_length = 0.3", 'characteristic_length = "x"')], "characteristic_length"),
]


@xfail("model/files.load_robot_file converts with bare np.asarray/float/int and checks few "
       "keys: tracebacks (ValueError, TypeError, AttributeError), errors that do not name the "
       "key, and NaN, negative or misspelt values silently accepted")
@pytest.mark.parametrize("label, edits, key", BAD_ROBOT_FILES,
                         ids=[c[0] for c in BAD_ROBOT_FILES])
def test_robot_file_errors_name_the_key(tmp_path, label, edits, key):
    f = robot_file(tmp_path, edits)
    check(lambda: load_robot_file(f), r"(?<![\w.])" + re.escape(key) + r"(?![\w.])",
          rd.ModelError)


@xfail("load_robot_file: a non-UTF-8 file or a directory is a UnicodeDecodeError / "
       "IsADirectoryError, not a ModelError")
@pytest.mark.parametrize("kind", ["not utf-8", "directory"])
def test_robot_file_unreadable(tmp_path, kind):
    f = tmp_path / "r.toml"
    if kind == "directory":
        f.mkdir()
    else:
        f.write_bytes(b"\xff\xfe name = 1\n")
    check(lambda: load_robot_file(f), r"r\.toml", rd.ModelError)


# ============================================================== Robot API
A3 = [0.3, 0.3, 0.2]


def test_robot_api_errors_already_correct(arm):
    for call, pattern in [
        (lambda: arm.fk([0.0] * 6), r"^q: must have shape \(7,\)"),
        (lambda: arm.fk([[0.0] * 7]), r"^q: must have shape \(7,\)"),
        (lambda: arm.jacobian([np.nan] * 7), r"^q: must be finite"),
        (lambda: arm.fk({"q": 1}), r"^q: must be numeric"),
        (lambda: arm.point_jacobian(arm.home, 8, Z3), r"^link: must be in 0\.\.7"),
        (lambda: arm.point_jacobian(arm.home, 1, [0, 0]), r"^point: must have shape"),
        (lambda: arm.bodies_world([0.0] * 3), r"^q: must have shape"),
        (lambda: rd.Robot.from_dh(A3, [0.0], Z3), r"^alpha: DH column has 1 entries"),
        (lambda: rd.Robot.from_dh(A3, Z3, [0, np.nan, 0]), r"^d: DH column has a non-finite"),
        (lambda: rd.Robot.from_dh(A3, Z3, Z3, lower=[1] * 3, upper=[0] * 3), r"lower limit"),
        (lambda: rd.robots.load("r2d2"), r"^unknown robot 'r2d2'"),
    ]:
        check(call, pattern)


BODY2 = np.array([[0, 0, 0, 0, 0, 0, 0, 0, 0.1], [3, 0, 0, 0, 0, 0, 0, 0, 0.1]])
BAD_FROM_DH = [
    ("a a string", dict(a="abc"), r"'a'|^a\b"),
    ("a a dict", dict(a={"a": 1}), r"'a'|^a\b"),
    ("a ragged", dict(a=[[0.1], [0.1, 0.2]]), r"'a'|^a\b"),
    ("a as strings", dict(a=["0.3"] * 3), r"'a'|^a\b"),
    ("lower a string", dict(lower="x"), "lower"),
    ("lower nan", dict(lower=[np.nan] * 3), "lower"),
    ("velocity negative", dict(velocity=[-1.0] * 3), "velocity"),
    ("velocity nan", dict(velocity=[np.nan] * 3), "velocity"),
    ("home nan", dict(home=[np.nan] * 3), "home"),
    ("base 3x3", dict(base=np.eye(3)), "base"),
    ("base a string", dict(base="x"), "base"),
    ("base nan", dict(base=np.full((4, 4), np.nan)), "base"),
    ("base not rigid", dict(base=2 * np.eye(4)), "base"),
    ("tip 5x5", dict(tip=np.eye(5)), "tip"),
    ("body kind 7", dict(bodies=np.array([[0, 7, 0, 0, 0, 0, 0, 0, 0.1]])), "bodies"),
    ("body radius negative", dict(bodies=np.array([[0, 0, 0, 0, 0, 0, 0, 0, -0.1]])), "bodies"),
    ("body nan", dict(bodies=np.array([[0, 0, np.nan, 0, 0, 0, 0, 0, 0.1]])), "bodies"),
    ("self_pairs flat", dict(bodies=BODY2, self_pairs=np.array([0, 1, 1])), "self_pairs"),
    ("characteristic_length nan", dict(characteristic_length=np.nan), "characteristic_length"),
    ("characteristic_length a string", dict(characteristic_length="x"),
     "characteristic_length"),
]


@xfail("Robot.from_dh / model.dh.dh_chain / Robot.__post_init__ convert with bare np.asarray "
       "and check shapes only: tracebacks, NaN limits, negative speeds, NaN or non-rigid "
       "base/tip and bad bodies accepted; a NaN home is reported as 'q'")
@pytest.mark.parametrize("label, kw, pattern", BAD_FROM_DH, ids=[c[0] for c in BAD_FROM_DH])
def test_from_dh_bad_arguments(label, kw, pattern):
    kw = dict(kw)
    a = kw.pop("a", A3)
    check(lambda: rd.Robot.from_dh(a, Z3, Z3, **kw), pattern)


@xfail("Robot.point_jacobian does int(link) unchecked: 'x', None, NaN are tracebacks; 1.5 and "
       "'1' are silently accepted")
@pytest.mark.parametrize("link", ["x", None, float("nan"), 1.5, "1"])
def test_point_jacobian_bad_link(arm, link):
    check(lambda: arm.point_jacobian(arm.home, link, Z3), r"^link: ", rd.InputError)


@xfail("_validate.as_array casts with np.asarray(dtype=float64): strings, booleans and complex "
       "numbers are silently taken as joint angles (every array argument of the API)")
@pytest.mark.parametrize("q", [["0"] * 7, [True] * 7, np.ones(7) * 1j], ids=["str", "bool", "c"])
def test_fk_rejects_non_real_q(arm, q):
    check(lambda: arm.fk(q), r"^q: ", rd.InputError)


@xfail("robots.load calls name.endswith unchecked: AttributeError for a non-string")
@pytest.mark.parametrize("name", [5, None])
def test_robots_load_non_string(name):
    check(lambda: rd.robots.load(name), None, rd.ModelError)


@xfail("Robot.with_self_pairs: a pair of strings or a triple is a ValueError traceback")
@pytest.mark.parametrize("pair", [("a", "b"), (0, 1, 2)])
def test_with_self_pairs_bad_pair(arm, pair):
    check(lambda: arm.with_self_pairs(add=[pair]))


# ============================================================== paths, tasks, motions
def test_path_and_task_errors_already_correct(arm, pose):
    p, R = pose
    path = rd.Path.hold(p, R)
    for call, pattern in [
        (lambda: rd.Path.linear(p, R, p, R, 0.0), r"^duration: must be > 0"),
        (lambda: rd.Path.linear(p, R, p, R, float("nan")), r"^duration: must be finite"),
        (lambda: rd.Path.linear(p, R, [np.nan, 0, 0], R, 1.0), r"^positions: must be finite"),
        (lambda: rd.Path.linear(p, R, p, 2 * np.eye(3), 1.0), r"^rotations\[1\]: not a rot"),
        (lambda: rd.Path.waypoints([1, 0], [p, p], [R, R]), r"^times: must hold"),
        (lambda: rd.PositionTask(path, [1, np.nan, 1]), r"^position weight: must be finite"),
        (lambda: rd.PositionTask(path, [1, -1, 1]), r"^position weight: must be >= 0"),
        (lambda: rd.PositionTask(path, 1.0, "1"), r"^position gain: must be a number"),
        (lambda: rd.OrientationTask(path, 1.0, 1.0, "cos"), r"^orientation form: must be"),
        (lambda: rd.JointLimitTask(arm.lower, arm.upper, 0.1, [1] * 6 + [np.nan]),
         r"^joint-limit weight: must be finite"),
        (lambda: rd.JointLimitTask(arm.upper, arm.lower, 0.1, 1.0), r"lower: must be < upper"),
        (lambda: rd.SelfCollisionTask(0.0), r"^self-collision margin: must be > 0"),
        (lambda: rd.ObstacleTask([], -1.0), r"^obstacle weight: must be >= 0"),
        (lambda: rd.FixedDamping([1.0, -1.0]), r"^damping value must be >= 0"),
        (lambda: rd.VariableDamping(1.0, 10.0, 5.0), r"^damping maximum must be >="),
        (lambda: rd.Linear([0, 0, np.nan]), r"^velocity: must be finite"),
        (lambda: rd.Waypoints([0, 1], [[0, 0, 0]]), r"^waypoint points: must have shape"),
        (lambda: rd.Periodic([1, 0, 0], 1, "x"), r"^phase: must be a number"),
        (lambda: rd.geometry.Sphere([0, 0, 0], -0.1), r"^Sphere\.radius: must be >= 0"),
        (lambda: rd.geometry.Capsule([0, 0, 0], [np.nan, 0, 0], 0.1), r"^Capsule\.p1: must be"),
        (lambda: rd.geometry.distance(np.zeros(8), rd.geometry.Sphere([0, 0, 0], 1)),
         r"^distance: a must be"),
        (lambda: rd.geometry.from_packed([3, 0, 0, 0, 0, 0, 0, 1]), r"^row\[0\] \(kind\)"),
        (lambda: rd.MovingObstacle([0, 0, 0]), r"^obstacle shape: row: must have shape"),
    ]:
        check(call, pattern, rd.InputError)


@xfail("Path.waypoints iterates 'rotations' unchecked: TypeError for None or an int")
@pytest.mark.parametrize("rotations", [None, 5])
def test_path_waypoints_rotations_not_a_sequence(rotations):
    check(lambda: rd.Path.waypoints([0.0, 1.0], [Z3, Z3], rotations), "rotations", rd.InputError)


@xfail("outside scenario files nothing checks a target against the arm's reach: Controller "
       "accepts a path 100 m away (UnreachableError is never raised anywhere) and simulate "
       "'completes' with |e_P| ~ 100 m")
def test_unreachable_target_in_controller(arm, pose):
    p, R = pose
    far = rd.Path.linear(p, R, p + 100.0, R, 2.0)
    check(lambda: rd.Controller(arm, [rd.PositionTask(far, 1e7, 10.0)]), None,
          rd.UnreachableError)


@xfail("Controller.set_target accepts a pose 100 m away from the base")
def test_unreachable_set_target(ctrl, pose):
    check(lambda: ctrl.set_target(pose[0] + 100.0, pose[1]), None, rd.UnreachableError)


@xfail("PositionTask/OrientationTask accept any 'path'; the Controller then fails with "
       "AttributeError: 'NoneType' object has no attribute 'segments'")
@pytest.mark.parametrize("task", [rd.PositionTask, rd.OrientationTask])
@pytest.mark.parametrize("path", [None, "path"])
def test_task_path_not_a_path(arm, task, path):
    check(lambda: rd.Controller(arm, [task(path, 1.0)]), "path", rd.InputError)


@xfail("OrientationTask(form=[...]) is a TypeError (unhashable list) in the membership test")
def test_orientation_form_a_list(pose):
    check(lambda: rd.OrientationTask(rd.Path.hold(*pose), 1.0, 1.0, ["sin"]), "form",
          rd.InputError)


@xfail("JointLimitTask: a buffer of the wrong length reaches np.broadcast_to (ValueError); "
       "lower='x' is a ValueError from np.asarray")
@pytest.mark.parametrize("kw", [dict(buffer=[0.1, 0.2]), dict(lower="x")], ids=["buf", "low"])
def test_joint_limit_task_bad_arrays(arm, kw):
    args = dict(lower=arm.lower, upper=arm.upper, buffer=0.1, weight=1.0)
    args.update(kw)
    check(lambda: rd.JointLimitTask(**args), "buffer" if "buffer" in kw else "lower",
          rd.InputError)


@xfail("MovingObstacle accepts any 'motion'; the Controller then fails with AttributeError "
       "('NoneType' object has no attribute 'offset')")
@pytest.mark.parametrize("motion", [None, "linear", [0.0, 0.0, 1.0]])
def test_moving_obstacle_motion_type(motion):
    check(lambda: rd.MovingObstacle(rd.geometry.Sphere(Z3, 0.1), motion=motion), "motion",
          rd.InputError)


@xfail("ObstacleTask does not check 'obstacles': None is silently no obstacle")
def test_obstacle_task_obstacles_none(arm):
    check(lambda: rd.Controller(arm, [rd.ObstacleTask(None, 1e4)]), "obstacle", rd.InputError)


def test_obstacle_task_takes_one_obstacle_or_bare_primitives(arm):
    """A single MovingObstacle, or plain primitives (standing obstacles, measured only: their
    SOI is the obstacle itself), are accepted."""
    ball = rd.MovingObstacle(rd.geometry.Sphere([0.3, 0.4, 0.5], 0.07), soi_margin=0.03)
    for value, weight in ((ball, 1e4), ([rd.geometry.Sphere([0.3, 0.4, 0.5], 0.07)], 0.0)):
        task = rd.ObstacleTask(value, weight)
        assert len(task.obstacles) == 1 and isinstance(task.obstacles[0], rd.MovingObstacle)


@xfail("motion.Linear compares t_start/t_stop unchecked: a string or None is a TypeError, "
       "t_start=-inf gives NaN offsets")
@pytest.mark.parametrize("t_start, t_stop", [("0", np.inf), (0.0, None), (-np.inf, 1.0)])
def test_linear_motion_times(t_start, t_stop):
    check(lambda: rd.Linear([0.0, 0.0, 1.0], t_start, t_stop), r"t_st", rd.InputError)


@xfail("geometry.pack(5) is a TypeError ('int' object is not iterable)")
def test_pack_not_a_sequence():
    check(lambda: rd.geometry.pack(5), "shapes", rd.InputError)


# ============================================================== Controller
def test_controller_errors_already_correct(arm, ctrl):
    jl3 = rd.JointLimitTask([-1.0] * 3, [1.0] * 3, 0.1, 1.0)
    for call, error, pattern in [
        (lambda: ctrl.step([0.0] * 6, 0.0), rd.InputError, r"^q: must have shape \(7,\)"),
        (lambda: ctrl.step(np.zeros(8), 0.0), rd.InputError, r"^q: must have shape \(7,\)"),
        (lambda: ctrl.step("x", 0.0), rd.InputError, r"^q: must be numeric"),
        (lambda: ctrl.step(np.full(7, np.nan), 0.0), rd.DivergenceError, r"q holds a NaN"),
        (lambda: ctrl.move_obstacle(1, np.zeros(3), np.zeros(3)), rd.InputError,
         r"^obstacle index must be in 0\.\.0"),
        (lambda: ctrl.move_obstacle(0, np.array([np.nan, 0, 0]), np.zeros(3)), rd.InputError,
         r"^position: must be finite"),
        (lambda: ctrl.move_obstacle(0, np.zeros(2), np.zeros(3)), rd.InputError,
         r"^position: must have shape"),
        (lambda: ctrl.set_obstacle(0, velocity=[0, 0]), rd.InputError, r"^velocity: must have"),
        (lambda: ctrl.set_obstacle(0, soi=[0, np.nan, 0, 0, 0, 0, 0, 1]), rd.InputError,
         r"^soi: must be finite"),
        (lambda: ctrl.update_obstacles(np.nan), rd.InputError, r"^t: must be finite"),
        (lambda: ctrl.set_target([0, 0], np.eye(3)), rd.InputError, r"^position: must have"),
        (lambda: rd.Controller(arm, ["position"]), rd.InputError, r"cannot run str"),
        (lambda: rd.Controller(arm, [], "fixed"), rd.InputError, r"^unknown damping str"),
        (lambda: rd.Controller(arm, [jl3]), rd.InputError, r"joint limits have 3 joints"),
    ]:
        check(call, pattern, error)


@xfail("Controller.__init__ uses robot.n / list(tasks) unchecked: AttributeError/TypeError")
@pytest.mark.parametrize("robot, tasks", [(None, []), ("rediestro", []), ("arm", None),
                                          ("arm", "single task")])
def test_controller_bad_robot_or_tasks(arm, pose, robot, tasks):
    robot = arm if robot == "arm" else robot
    if tasks == "single task":
        tasks = rd.PositionTask(rd.Path.hold(*pose), 1.0)
    check(lambda: rd.Controller(robot, tasks), None, rd.InputError)


@xfail("FixedDamping accepts any shape; Controller (and solve) then fail in np.broadcast_to")
@pytest.mark.parametrize("value", [[1.0, 2.0], np.eye(7)], ids=["length 2", "7x7"])
def test_fixed_damping_wrong_length(arm, value):
    check(lambda: rd.Controller(arm, [], rd.FixedDamping(value)), "damping value", rd.InputError)


@xfail("Controller.step skips validation for float64 ndarrays: a 2-D q reaches the numba "
       "kernel and raises a multi-line numba TypingError")
def test_step_2d_float64_q(ctrl):
    check(lambda: ctrl.step(np.zeros((1, 7)), 0.0), r"^q: must have shape \(7,\)", rd.InputError)


@xfail("Controller.step does float(t) unchecked: None / an array are TypeErrors, '0' accepted")
@pytest.mark.parametrize("t", [None, np.array([0.0]), "0"], ids=["None", "array", "str"])
def test_step_bad_time(ctrl, arm, t):
    check(lambda: ctrl.step(arm.home, t), r"^t: ", rd.InputError)


@xfail("Controller.move_obstacle: a 2-D float64 position reaches the numba kernel (multi-line "
       "TypingError); a fractional or string index is silently truncated by int(k)")
@pytest.mark.parametrize("k, p", [(0, np.zeros((1, 3))), (0.7, np.zeros(3)), ("0", np.zeros(3))],
                         ids=["2-D position", "index 0.7", "index '0'"])
def test_move_obstacle_bad_arguments(ctrl, k, p):
    check(lambda: ctrl.move_obstacle(k, p, np.zeros(3)), None, rd.InputError)


@xfail("Controller.set_obstacle compares/indexes with k unchecked: TypeError / IndexError")
@pytest.mark.parametrize("k", ["0", 0.5, None])
def test_set_obstacle_bad_index(ctrl, k):
    check(lambda: ctrl.set_obstacle(k, velocity=Z3), "obstacle index", rd.InputError)


@xfail("Controller.set_obstacle(shape=row) checks the shape (8,) only: an unknown kind or a "
       "negative radius is written into the step's buffer")
@pytest.mark.parametrize("row", [[5, 0, 0, 0, 0, 0, 0, 0.1], [0, 0, 0, 0, 0, 0, 0, -0.1]],
                         ids=["kind 5", "radius < 0"])
def test_set_obstacle_bad_shape_row(ctrl, row):
    check(lambda: ctrl.set_obstacle(0, shape=row), None, rd.InputError)


@xfail("Controller.value('bogus') is a bare KeyError")
def test_controller_value_unknown_name(ctrl):
    check(lambda: ctrl.value("bogus"), "bogus", rd.InputError)


@xfail("Controller.set_path('x') is AttributeError: 'str' object has no attribute 'segments'")
def test_controller_set_path_not_a_path(ctrl):
    check(lambda: ctrl.set_path("x"), "path", rd.InputError)


# ============================================================== solve, simulate
@xfail("solve(): a JointLimitTask for another robot is an IndexError (Controller checks it); "
       "Configuration(robot, 'x') a ValueError (np.asarray before the checked FK)")
@pytest.mark.parametrize("case", ["joint limits of 3 joints", "q a string"])
def test_numpy_solve_bad_inputs(arm, case):
    if case == "q a string":
        check(lambda: rd.Configuration(arm, "x"), r"^q: ", rd.InputError)
    else:
        jl = rd.JointLimitTask([-1.0] * 3, [1.0] * 3, 0.1, 1.0)
        check(lambda: rd.solve(rd.Configuration(arm, arm.home), [jl], rd.FixedDamping(1.0)),
              "joint", rd.InputError)


def test_simulate_errors_already_correct(ctrl, arm):
    for kw, pattern in [(dict(q0=arm.home[:3]), r"^q0: must have shape"),
                        (dict(duration=0.0), r"^duration: must be > 0"),
                        (dict(duration="1"), r"^duration: must be a number"),
                        (dict(dt=-0.01), r"^dt: must be > 0")]:
        args = dict(q0=arm.home, duration=0.05, dt=0.01)
        args.update(kw)
        check(lambda a=args: rd.simulate(ctrl, a["q0"], a["duration"], a["dt"]), pattern,
              rd.InputError)


@xfail("simulate allocates the whole log up front: a huge duration is a numpy MemoryError")
def test_simulate_huge_duration(ctrl, arm):
    check(lambda: rd.simulate(ctrl, arm.home, 1e12, 0.01), "duration", rd.InputError)


@xfail("simulate with dt > duration silently runs one step (t = 0 only) and reports completed")
def test_simulate_dt_longer_than_duration(ctrl, arm):
    check(lambda: rd.simulate(ctrl, arm.home, 0.1, 1.0), r"\bdt\b", rd.InputError)


@xfail("simulate does not check max_position_error: a string is a numpy UFuncTypeError, a "
       "negative value stops at t = 0 as 'target out of reach', NaN never stops")
@pytest.mark.parametrize("value", ["x", -1.0, float("nan")])
def test_simulate_max_position_error(ctrl, arm, value):
    check(lambda: rd.simulate(ctrl, arm.home, 0.02, 0.01, max_position_error=value),
          "max_position_error", rd.InputError)


@xfail("simulate(a Robot, ...) is AttributeError: 'Robot' object has no attribute 'robot'")
def test_simulate_not_a_controller(arm):
    check(lambda: rd.simulate(arm, arm.home, 0.02, 0.01), "controller", rd.InputError)


# ============================================================== CLI
@xfail("redundancy run on a non-UTF-8 file: UnicodeDecodeError traceback (load_scenario)")
def test_cli_scenario_not_utf8(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_bytes(b"\xff\xfe name = 1\n")
    assert_one_line_error(*cli(["run", str(f), "--out", str(tmp_path / "o"), "--quiet"], capsys))


@xfail("redundancy run --out FILE: FileExistsError / NotADirectoryError traceback from "
       "outputs/artifacts.write_run (cli.main catches only three OSError subclasses)")
@pytest.mark.parametrize("sub", ["", "sub"], ids=["out is a file", "out below a file"])
def test_cli_out_is_a_file(tmp_path, capsys, sub):
    f = tmp_path / "s.toml"
    f.write_text('robot = "panda"\nduration = 0.02\n[tasks.position]\nweight = 1.0\n')
    out = tmp_path / "taken"
    out.write_text("")
    argv = ["run", str(f), "--out", str(out / sub if sub else out), "--quiet", "--no-replay"]
    assert_one_line_error(*cli(argv, capsys))


@xfail("redundancy view --serve --port 99999: OverflowError traceback from socket.bind "
       "(outputs/view.make_server catches OSError only; argparse takes any int)")
def test_cli_view_port_out_of_range(tmp_path, capsys):
    (tmp_path / "replay.html").write_text("<html></html>")
    code, err = cli(["view", str(tmp_path), "--serve", "--port", "99999"], capsys)
    assert_one_line_error(code, err)
    assert "port" in err


def test_cli_view_and_reproduce_errors_already_correct(tmp_path, capsys):
    code, err = cli(["view", str(tmp_path / "nothing")], capsys)
    assert_one_line_error(code, err, "error: no replay found")
    code, err = cli(["reproduce", "--only", "9.99", "--out", str(tmp_path), "--quiet"], capsys)
    assert_one_line_error(code, err, "error: --only: unknown figure")
