"""Scenario files (TOML): one run of the book's scheme, every field checked.

A malformed file raises :class:`ScenarioError` whose one-line message names the field
(``tasks.position.weight: must be >= 0, got -1``). Reference: docs/scenarios.md.

Units: lengths in the file are metres unless ``units = "mm"``; then every length
(positions, radii, margins, obstacle speeds) is in millimetres and every task weight is
per mm^2, as in the book's runs, and both are converted to SI on load:
W[SI] = W[mm] * 1e6 for position, obstacle and self-collision weights (J^T W J scales
with length squared); orientation and damping weights are per rad^2 and unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path as FsPath

import numpy as np

from ._table import Table, read_toml
from ._validate import cut, describe
from .controller import Controller
from .damping import FixedDamping, VariableDamping
from .exceptions import InputError, RedundancyError, ResourceError, ScenarioError
from .motion import Linear, Periodic, Static, Waypoints
from .path import Path
from .robot import Robot
from .scenario_limits import read_solver
from .tasks import (
    JointLimitTask,
    ObstacleTask,
    OrientationTask,
    PositionTask,
    SelfCollisionTask,
)
from .tasks.obstacles import MovingObstacle
from .tasks.posture import JointTask, PostureTask

UNITS = {"m": 1.0, "mm": 1e-3}
W_UNIT = " (a weight per mm^2 is multiplied by 1e6)"
KIND_IDS = {"sphere": 0, "capsule": 1, "cylinder": 2}


@dataclass
class Scenario:
    """A loaded scenario: the robot, its controller, the start and the time grid."""

    name: str
    title: str
    description: str
    robot: Robot
    controller: Controller
    q0: np.ndarray
    duration: float
    dt: float
    units: str
    max_position_error: float | None
    book: dict
    source: str = ""

    def run(self, progress: bool = False, log=None):
        """Simulate (``log``: a sink for the rows as they come, see
        :func:`redundancy.simulate`); returns :class:`redundancy.simulation.SimResult`. Warns
        (:class:`redundancy.model.home.StartWarning`) when ``q0`` is singular or in contact."""
        from .model.home import warn_start
        from .simulation import simulate

        warn_start(self.robot, self.q0)
        return simulate(
            self.controller,
            self.q0,
            self.duration,
            self.dt,
            max_position_error=self.max_position_error,
            progress=progress,
            log=log,
        )


def _urdf_file(f: str, base_dir: FsPath, dirs: list[str]) -> FsPath:
    """A URDF/SRDF named in the robot table: ``package://pkg/...`` (resolved as mesh
    URIs are, from the scenario's folder), absolute, or relative to the scenario file."""
    from .model.urdf import resolve_uri

    if f.startswith("package://"):
        return resolve_uri(f, base_dir, dirs)
    return FsPath(f) if FsPath(f).is_absolute() else base_dir / f


def _robot(value, where: str, base_dir: FsPath) -> Robot:
    from . import robots

    if isinstance(value, str):
        try:
            if value.endswith(".toml") and not FsPath(value).is_absolute():
                value = str(base_dir / value)
            return robots.load(value)
        except RedundancyError as exc:
            raise ScenarioError(f"{where}: {exc}") from None
    t = Table(value, where)
    if t.has("urdf"):
        try:
            from .model.urdf import load_urdf_robot
        except ImportError:
            raise ScenarioError(f"{where}.urdf: URDF support is not installed") from None
        f, srdf = t.string("urdf"), t.string("srdf") if t.has("srdf") else None
        dirs = t.raw("package_dirs", [])
        if not isinstance(dirs, list) or not all(isinstance(d, str) for d in dirs):
            raise ScenarioError(
                f"{where}.package_dirs: must be a list of directory names, got {describe(dirs)}"
            )
        dirs = [str(base_dir / d) for d in dirs]
        try:
            robot = load_urdf_robot(
                _urdf_file(f, base_dir, dirs),
                base_link=t.string("base_link"),
                tip_link=t.string("tip_link"),
                package_dirs=dirs,
                bodies=t.raw("bodies", None),
                srdf=None if srdf is None else _urdf_file(srdf, base_dir, dirs),
            )
        except RedundancyError as exc:
            raise ScenarioError(f"{where}: {exc}") from None
        t.done()
        return robot
    dh = t.table("dh")
    n = len(dh.raw("a")) if isinstance(dh.raw("a"), list) else 0
    if n == 0:
        raise ScenarioError(f"{where}.dh.a: must be a non-empty list of link lengths")
    a = dh.array("a", (n,))
    d = dh.array("d", (n,))
    alpha = dh.angles("alpha", (n,))
    off = dh.angles("offset", (n,), np.zeros(n))
    conv = dh.string("convention", ("standard", "modified"), "standard")
    dh.done()
    lower = t.angles("lower", (n,), np.full(n, -np.inf))
    upper = t.angles("upper", (n,), np.full(n, np.inf))
    home = t.angles("home", (n,), np.zeros(n))
    t.done()
    try:
        return Robot.from_dh(
            a,
            alpha,
            d,
            off,
            convention=conv,
            lower=lower,
            upper=upper,
            home=home,
            name="scenario-dh",
        )
    except RedundancyError as exc:
        raise ScenarioError(f"{where}: {exc}") from None


def _check_limits(q, lower, upper, robot: Robot, where: str, whose: str) -> None:
    """An initial q outside the joint limits is an error naming the joint (rad, deg shown)."""
    for i in range(robot.n):
        if not lower[i] <= q[i] <= upper[i]:
            side, lim = ("lower", lower[i]) if q[i] < lower[i] else ("upper", upper[i])
            raise ScenarioError(
                f"{where}: joint {i + 1} ({robot.joint_names[i]}) starts at "
                f"{np.degrees(q[i]):.2f} deg, outside {whose} {side} limit "
                f"{np.degrees(lim):.2f} deg"
            )


def _pose(t: Table, scale: float, fallback) -> tuple[np.ndarray, np.ndarray]:
    p = t.array("position", (3,), scale=scale) if t.has("position") else fallback[0]
    if t.has("rotation"):
        from ._validate import as_rotation

        try:
            R = as_rotation(t.array("rotation", (3, 3)), t.path("rotation"))
        except RedundancyError as exc:
            raise ScenarioError(str(exc)) from None
    elif t.has("rpy_deg"):
        r, pi, y = np.radians(t.array("rpy_deg", (3,)))
        cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(pi), np.sin(pi), np.cos(y), np.sin(y)
        R = np.array(
            [
                [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                [-sp, cp * sr, cp * cr],
            ]
        )
    else:
        R = fallback[1]
    return p, R


def _motion(value, where: str, scale: float):
    if value is None:
        return Static()
    t = Table(value, where)
    kind = t.string("type", ("static", "linear", "waypoints", "periodic"))
    try:
        if kind == "static":
            m = Static()
        elif kind == "linear":
            m = Linear(
                t.array("velocity", (3,), scale=scale),
                t.number("t_start", 0.0),
                t.number("t_stop", np.inf) if t.has("t_stop") else np.inf,
            )
        elif kind == "waypoints":
            times = t.array("times", None)
            m = Waypoints(times, t.array("points", (times.size, 3), scale=scale))
        else:
            m = Periodic(
                t.array("amplitude", (3,), scale=scale),
                t.number("period", positive=True),
                t.number("phase", 0.0),
            )
    except (ScenarioError, ResourceError):  # these name their own field
        raise
    except RedundancyError as exc:
        raise ScenarioError(f"{where}: {exc}") from None
    t.done()
    return m


def _obstacle(value, where: str, scale: float) -> MovingObstacle:
    t = Table(value, where)
    kind = t.string("kind", tuple(KIND_IDS))
    r = t.number("radius", minimum=0.0, scale=scale)
    if kind == "sphere":
        c = t.array("center", (3,), scale=scale)
        row = np.r_[0, c, c, r]
    else:
        p0, p1 = t.array("p0", (3,), scale=scale), t.array("p1", (3,), scale=scale)
        row = np.r_[KIND_IDS[kind], p0, p1, r]
    margin = t.number("soi_margin", 0.0, minimum=0.0, scale=scale)
    motion = _motion(t.raw("motion", None), t.path("motion"), scale)
    name = t.string("name", None, "")
    t.done()
    try:
        return MovingObstacle(row, soi_margin=margin, motion=motion, name=name)
    except RedundancyError as exc:
        raise ScenarioError(f"{where}: {exc}") from None


def _obstacle_label(k: int, ob: MovingObstacle) -> str:
    return f"obstacles[{k}]" + (f" ({cut(ob.name, 40)!r})" if ob.name else "")


def _frame_keys(t, robot, scale: float) -> dict:
    """``link`` (an index into the robot's frames or a link name) and ``offset`` (a point, in
    the file's length unit) of a position or orientation task, checked."""
    out: dict = {}
    if t.has("link"):
        v = t.raw("link")
        if isinstance(v, bool) or not isinstance(v, int | str):
            raise ScenarioError(f"{t.path('link')}: must be a link index or name, got "
                                f"{describe(v)}")  # fmt: skip
        try:
            robot.link_frame(v, t.path("link"))
        except InputError as exc:
            raise ScenarioError(str(exc)) from None
        out["link"] = v
    if t.has("offset"):
        out["offset"] = t.array("offset", (3,), scale=scale)
    return out


def _priority(t) -> int:
    """A task's ``priority`` level (0 first, the default), a whole number in 0..3."""
    from .tasks.frame import MAX_LEVELS

    v = t.raw("priority", 0)
    if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < MAX_LEVELS:
        raise ScenarioError(
            f"{t.path('priority')}: must be a whole number in 0..{MAX_LEVELS - 1}, "
            f"got {describe(v)}"
        )
    return v


def _pose_gain(t: Table, dt: float) -> float | None:
    """A position/orientation ``gain`` (1/s), checked; None (the task's default, min(100,
    1/dt)) when the file gives none."""
    return _check_gain(t, t.number("gain", 0.0, minimum=0.0), dt) if t.has("gain") else None


def _check_gain(t: Table, gain: float, dt: float) -> float:
    """K dt < 2: the explicit Euler step of e_dot = -K e is stable only there (|1 - K dt| < 1)."""
    if gain * dt >= 2.0:
        raise ScenarioError(
            f"{t.path('gain')}: gain * dt = {gain:g} * {dt:g} s = {gain * dt:g} >= 2 makes the "
            f"explicit Euler step unstable (|1 - K dt| >= 1); lower the gain or dt"
        )
    return gain


def load_scenario(path: str | FsPath) -> Scenario:
    """Read and check a scenario file; see docs/scenarios.md for every field."""
    path = FsPath(path)
    raw = read_toml(path, "scenario")
    try:
        return build_scenario(raw, base_dir=path.parent, source=str(path))
    except RecursionError:
        raise ScenarioError(f"{path.name}: nested too deeply to read") from None


def build_scenario(raw: dict, base_dir=".", source: str = "") -> Scenario:
    """Build a :class:`Scenario` from an already parsed TOML document."""
    base_dir = FsPath(base_dir)
    top = Table(raw, "")
    name = top.string("name", None, FsPath(source).stem or "scenario")
    title = top.string("title", None, name)
    description = top.string("description", None, "")
    units = top.string("units", tuple(UNITS), "m")
    s = UNITS[units]
    w_len = 1.0 / (s * s)  # per-length^2 weights to SI
    robot = _robot(top.raw("robot"), "robot", base_dir)
    n = robot.n
    dt = top.number("dt", 0.01, positive=True)
    max_err = top.number("max_position_error", 0.0, minimum=0.0, scale=s) or None

    ini = top.table("initial", {})
    if ini.has("q") or ini.has("q_deg"):
        q0 = ini.angles("q", (n,))
        _check_limits(q0, robot.lower, robot.upper, robot, ini.path("q"), "the robot's")
    else:
        q0 = np.array(robot.home)
    ini.done()
    T0 = robot.fk(q0)
    start = (T0[:3, 3], T0[:3, :3])

    pth = top.table("path", {})
    mode = pth.string("mode", ("linear", "slerp"), "linear")
    st = pth.table("start", {})
    p0, R0 = _pose(st, s, start)
    st.done()
    wps = pth.raw("waypoints", [])
    if not isinstance(wps, list):
        raise ScenarioError(f"path.waypoints: must be an array of tables, got {describe(wps)}")
    times, ps, Rs = [0.0], [p0], [R0]
    for k, w in enumerate(wps):
        wt = Table(w, f"path.waypoints[{k}]")
        tk = wt.number("time", positive=True)
        if tk <= times[-1]:
            raise ScenarioError(f"path.waypoints[{k}].time: must increase, got {tk:g}")
        p, R = _pose(wt, s, (ps[-1], Rs[-1]))
        wt.done()
        times.append(tk)
        ps.append(p)
        Rs.append(R)
    pth.done()
    reach = float(
        np.sum(np.linalg.norm(np.diff(robot.frames(robot.home)[:, :3, 3], axis=0), axis=1))
    )
    base = robot.frames(robot.home)[0, :3, 3]
    for k, p in enumerate(ps):
        off = np.abs(p - base)  # the max first: a huge coordinate must not overflow the norm
        if off.max() > reach or np.linalg.norm(off) > reach:
            field_name = "path.start" if k == 0 else f"path.waypoints[{k - 1}]"
            far = f"{np.linalg.norm(off):.3f}" if off.max() < 1e100 else f"{off.max():.3g}"
            raise ScenarioError(
                f"{field_name}.position: out of reach ({far}"
                f" m from the base, the arm reaches at most {reach:.3f} m)"
            )
    path = Path.hold(p0, R0) if len(times) == 1 else Path.waypoints(times, ps, Rs, mode)
    duration = (
        top.number("duration", path.duration if len(times) > 1 else None, positive=True)
        if top.has("duration") or len(times) > 1
        else None
    )
    if duration is None:
        raise ScenarioError("duration: missing (needed when the path has no waypoints)")

    tasks = []
    tk = top.table("tasks", {})
    where = "tasks"
    try:
        if tk.has("position"):
            t = tk.table("position")
            where = t.where
            tasks.append(
                PositionTask(
                    path,
                    t.array("weight", None, minimum=0.0, scale=w_len, unit=W_UNIT),
                    _pose_gain(t, dt),
                    priority=_priority(t),
                    **_frame_keys(t, robot, s),
                )
            )
            t.done()
        if tk.has("orientation"):
            t = tk.table("orientation")
            where = t.where
            tasks.append(
                OrientationTask(
                    path,
                    t.array("weight", None, minimum=0.0),
                    _pose_gain(t, dt),
                    t.string("form", ("sin", "angle"), "sin"),
                    priority=_priority(t),
                    **_frame_keys(t, robot, s),
                )
            )
            t.done()
        if tk.has("joint_limits"):
            t = tk.table("joint_limits")
            where = t.where
            lower = t.angles("lower", (n,), np.array(robot.lower))
            upper = t.angles("upper", (n,), np.array(robot.upper))
            weight = np.full(n, t.number("weight", minimum=0.0))
            if t.has("joints"):
                js = t.integers("joints", 1, n)
                mask = np.zeros(n, bool)
                mask[np.array(js, dtype=int) - 1] = True
                weight[~mask] = 0.0
            buf = t.angles("buffer", None, np.radians(10.0))
            if buf.ndim > 1 or buf.size not in (1, n):
                key = "buffer_deg" if t.has("buffer_deg") else "buffer"
                raise ScenarioError(f"{t.path(key)}: must be a number or {n} numbers, "
                                    f"got shape {buf.shape}")  # fmt: skip
            lower = np.where(np.isfinite(lower), lower, -1e9)
            upper = np.where(np.isfinite(upper), upper, 1e9)
            on = weight > 0
            _check_limits(q0, np.where(on, lower, -np.inf), np.where(on, upper, np.inf), robot,
                          "initial.q", "tasks.joint_limits'")  # fmt: skip
            gain = _check_gain(t, t.number("gain", 1.0, minimum=0.0), dt)
            tasks.append(JointLimitTask(lower, upper, buf, weight, gain, priority=_priority(t)))
            t.done()
        raw_obstacles = top.raw("obstacles", [])
        if not isinstance(raw_obstacles, list):
            raise ScenarioError(
                "obstacles: must be an array of tables ([[obstacles]]), got "
                + describe(raw_obstacles)
            )
        obstacles = [_obstacle(o, f"obstacles[{k}]", s) for k, o in enumerate(raw_obstacles)]
        if tk.has("obstacles"):
            t = tk.table("obstacles")
            where = t.where
            if not obstacles:
                raise ScenarioError("tasks.obstacles: no [[obstacles]] are defined")
            for k, ob in enumerate(obstacles):
                if ob.soi_row[7] - ob.row[7] <= 0.0:
                    raise ScenarioError(
                        f"{_obstacle_label(k, ob)}.soi_margin: must be > 0 when obstacles are "
                        f"avoided (an SOI no larger than the obstacle is reached only on contact)"
                    )
            tasks.append(
                ObstacleTask(
                    obstacles,
                    t.number("weight", minimum=0.0, scale=w_len, unit=W_UNIT),
                    _check_gain(t, t.number("gain", 1.0, minimum=0.0), dt),
                    t.string("schedule", ("fixed", "smooth"), "fixed"),
                    priority=_priority(t),
                )
            )
            t.done()
        elif obstacles:
            # obstacles present but not avoided: still simulated and measured
            tasks.append(ObstacleTask(obstacles, 0.0, 0.0, "fixed"))
        if tk.has("self_collision"):
            t = tk.table("self_collision")
            where = t.where
            tasks.append(
                SelfCollisionTask(
                    t.number("margin", positive=True, scale=s),
                    t.number("weight", minimum=0.0, scale=w_len, unit=W_UNIT),
                    _check_gain(t, t.number("gain", 1.0, minimum=0.0), dt),
                    t.string("schedule", ("fixed", "smooth"), "smooth"),
                    priority=_priority(t),
                )
            )
            t.done()
        if tk.has("joints"):
            t = tk.table("joints")
            where = t.where
            js = [j - 1 for j in t.integers("joints", 1, n)]
            tasks.append(
                JointTask(
                    js,
                    t.angles("values", (len(js),)),
                    t.number("weight", 1e3, minimum=0.0),
                    t.number("gain", 10.0, minimum=0.0),
                    priority=_priority(t),
                )
            )
            t.done()
        if tk.has("posture"):
            t = tk.table("posture")
            where = t.where
            has_ref = t.has("reference") or t.has("reference_deg")
            ref = t.angles("reference", (n,)) if has_ref else None
            tasks.append(
                PostureTask(
                    ref,
                    t.number("weight", 1.0, minimum=0.0),
                    t.number("gain", 1.0, minimum=0.0),
                    priority=_priority(t),
                )
            )
            t.done()
        tk.done()
        dm = top.table("damping", {})
        where = "damping"
        mode_d = dm.string("mode", ("fixed", "variable"), "fixed")
        if mode_d == "fixed":
            value = dm.array("value", None, 1.0, minimum=0.0)
            if value.ndim > 1 or value.size not in (1, n):
                raise ScenarioError(
                    f"damping.value: must be a number or {n} numbers, got shape {value.shape}"
                )
            damping = FixedDamping(value)
        else:
            damping = VariableDamping(
                dm.number("gain", minimum=0.0),
                dm.number("minimum", 0.0, minimum=0.0),
                dm.number("maximum", 100.0, minimum=0.0),
                dm.number("length", positive=True, scale=s) if dm.has("length") else None,
                dm.string("bound", ("svd", "gerschgorin"), "svd"),
            )
        dm.done()
        where = "limits"
        solver, limits = read_solver(top, n, s)
        book = top.raw("book", {})
        if not isinstance(book, dict):
            raise ScenarioError(f"book: must be a table, got {describe(book)}")
        speed = top.raw("speed_limits", False)
        if not isinstance(speed, bool):
            raise ScenarioError(f"speed_limits: must be true or false, got {describe(speed)}")
        top.done()
        where = "tasks"
        where = "limits" if solver == "qp" else "tasks"
        controller = Controller(
            robot, tasks, damping, speed_limits=speed, solver=solver, limits=limits, dt=dt
        )
    except (ScenarioError, ResourceError):  # these name their own field
        raise
    except RedundancyError as exc:
        raise ScenarioError(f"{where}: {exc}") from None
    return Scenario(
        name,
        title,
        description,
        robot,
        controller,
        q0,
        float(duration),
        dt,
        units,
        max_err,
        book,
        source,
    )
