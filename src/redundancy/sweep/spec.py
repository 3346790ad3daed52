"""Sweep files (TOML): parse and check every field before any run starts.

A sweep names a base scenario and the fields to vary by dotted keys into the scenario's
TOML (``"tasks.obstacles.weight"``, ``"obstacles[0].motion.velocity[1]"``). Swept values
are in the base scenario's own units (``units = "mm"`` -> mm, per mm^2 weights). Every
key is applied to the base document and the result is built by the scenario loader, so a
key or value the scenario format rejects is a one-line error naming the sweep field.
Reference: docs/sweep.md.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from .._table import Table, read_toml
from ..exceptions import RedundancyError, ScenarioError

_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)")
_MODES = ("value", "magnitude")


def parse_key(key: str, where: str) -> list:
    """``"obstacles[0].motion.velocity[1]"`` -> ``["obstacles", 0, "motion", "velocity", 1]``."""
    tokens: list = []
    for part in key.split("."):
        m = _TOKEN.fullmatch(part)
        if not m:
            raise ScenarioError(f"{where}: not a dotted key like 'tasks.obstacles.weight'")
        tokens.append(m.group(1))
        tokens += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return tokens


def apply(doc: dict, tokens: list, value, mode: str, where: str) -> None:
    """Set the field at ``tokens`` in ``doc`` (in place). A missing last table key is
    created (the loader then says whether the scenario format knows it); missing list
    entries are an error. ``mode="magnitude"`` keeps the direction of the base vector."""
    node = doc
    for i, tok in enumerate(tokens[:-1]):
        nxt = tokens[i + 1]
        if isinstance(tok, int):
            if not isinstance(node, list) or tok >= len(node):
                size = len(node) if isinstance(node, list) else 0
                raise ScenarioError(f"{where}: index [{tok}] out of range (has {size})")
            node = node[tok]
        else:
            if not isinstance(node, dict):
                raise ScenarioError(f"{where}: '{tok}' is inside a value, not a table")
            if tok not in node:
                if isinstance(nxt, int):
                    raise ScenarioError(f"{where}: the base scenario has no '{tok}' list")
                node[tok] = {}
            node = node[tok]
    last = tokens[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            size = len(node) if isinstance(node, list) else 0
            raise ScenarioError(f"{where}: index [{last}] out of range (has {size})")
        old = node[last]
    else:
        if not isinstance(node, dict):
            raise ScenarioError(f"{where}: '{last}' is inside a value, not a table")
        old = node.get(last)
    if mode == "magnitude":
        try:
            vec = np.asarray(old, dtype=float)
        except (TypeError, ValueError):
            vec = np.zeros(0)
        norm = float(np.linalg.norm(vec)) if vec.ndim == 1 and vec.size else 0.0
        if not norm or not np.isfinite(norm):
            raise ScenarioError(
                f"{where}: set = 'magnitude' needs a non-zero vector in the base, got {old!r}"
            )
        value = [float(x) for x in vec / norm * value]
    node[last] = value


@dataclass
class Axis:
    """A swept field: grid values or a random distribution."""

    key: str
    tokens: list
    mode: str  # "value" or "magnitude"
    values: list | None = None  # grid
    dist: str | None = None  # "uniform", "log_uniform", "choice"
    bounds: list | None = None

    @property
    def column(self) -> str:
        return f"|{self.key}|" if self.mode == "magnitude" else self.key

    @property
    def log(self) -> bool:
        """Whether the values are best shown on a log axis."""
        if self.dist == "log_uniform":
            return True
        vals = self.values if self.values is not None else self.bounds
        nums = [v for v in vals or [] if _is_number(v)]
        return bool(nums) and min(nums) > 0 and max(nums) / min(nums) >= 100


@dataclass
class Scenes:
    """Random scenes: one obstacle's start and velocity drawn per sample (scenario units)."""

    obstacle: int
    box_low: np.ndarray | None
    box_high: np.ndarray | None
    velocity_low: np.ndarray | None
    velocity_high: np.ndarray | None
    speed: tuple[float, float] | None
    clearance: float


@dataclass
class SweepSpec:
    """A checked sweep file."""

    name: str
    title: str
    path: Path
    base_path: Path
    base: dict  # the base scenario document with [set] applied
    seed: int
    samples: int
    repeats: int
    grid: list[Axis] = field(default_factory=list)
    random: list[Axis] = field(default_factory=list)
    scenes: Scenes | None = None
    metrics: list[str] = field(default_factory=list)
    book: dict = field(default_factory=dict)  # column -> list of book values
    plot_axes: list[str] = field(default_factory=list)  # the grid keys the plots span

    @property
    def base_dir(self) -> str:
        return str(self.base_path.parent.resolve())

    @property
    def columns(self) -> list[str]:
        cols = [a.column for a in self.grid + self.random]
        if self.scenes is not None:
            k = self.scenes.obstacle
            cols += [f"obstacles[{k}].center", f"obstacles[{k}].motion.velocity"]
        return cols


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _toml_value(v, where: str):
    ok = isinstance(v, str | bool) or (_is_number(v) and math.isfinite(v))
    if isinstance(v, list):
        ok = all(_toml_value(x, where) is not None for x in v)
    if not ok:
        raise ScenarioError(f"{where}: must be a number, string, bool or list, got {v!r}")
    return v


def _shipped(name: str) -> Path:
    return Path(str(resources.files("redundancy") / "data" / "scenarios")) / f"{name}.toml"


def _base_path(value: str, sweep_dir: Path) -> Path:
    p = Path(value)
    p = p if p.is_absolute() else sweep_dir / p
    if p.is_file():
        return p
    if "/" not in value and not value.endswith(".toml") and _shipped(value).is_file():
        return _shipped(value)
    raise ScenarioError(f"base: no scenario file {p} and no shipped scenario named {value!r}")


def _grid_axis(key: str, value, where: str) -> Axis:
    tokens = parse_key(key, where)
    if isinstance(value, list):
        if not value:
            raise ScenarioError(f"{where}: must list at least one value")
        return Axis(key, tokens, "value", values=[_toml_value(v, where) for v in value])
    t = Table(value, where)
    mode = t.string("set", _MODES, "value")
    form = _one_form(t, ("values", "linspace", "logspace"), where)
    if form == "values":
        vals = _value_list(t, "values", where)
    else:
        a = t.array(form, (3,))
        lo, hi, num = float(a[0]), float(a[1]), a[2]
        if num != int(num) or num < 1:
            raise ScenarioError(f"{where}.{form}: the count (3rd entry) must be an integer >= 1")
        if form == "logspace":
            if lo <= 0 or hi <= 0:
                raise ScenarioError(f"{where}.logspace: bounds must be > 0")
            vals = np.logspace(np.log10(lo), np.log10(hi), int(num))
            # land exactly on round decades, so the book's 1e-4 is the grid's 1e-4
            vals = [float(f"{v:.12g}") for v in vals]
        else:
            vals = [float(f"{v:.12g}") for v in np.linspace(lo, hi, int(num))]
    t.done()
    if mode == "magnitude" and not all(_is_number(v) for v in vals):
        raise ScenarioError(f"{where}: set = 'magnitude' needs numbers")
    return Axis(key, tokens, mode, values=vals)


def _one_form(t: Table, forms: tuple[str, ...], where: str) -> str:
    """The one of ``forms`` that table ``t`` gives (an error for none or several)."""
    given = [f for f in forms if t.has(f)]
    if len(given) != 1:
        raise ScenarioError(f"{where}: give exactly one of {', '.join(forms)}")
    return given[0]


def _value_list(t: Table, key: str, where: str) -> list:
    """A non-empty list of scenario values under ``key``."""
    vals = t.raw(key)
    if not isinstance(vals, list) or not vals:
        raise ScenarioError(f"{where}.{key}: must list at least one value")
    return [_toml_value(v, f"{where}.{key}") for v in vals]


def _random_axis(key: str, value, where: str) -> Axis:
    tokens = parse_key(key, where)
    t = Table(value, where)
    mode = t.string("set", _MODES, "value")
    form = _one_form(t, ("uniform", "log_uniform", "choice"), where)
    if form == "choice":
        bounds = _value_list(t, "choice", where)
    else:
        a = t.array(form, (2,))
        if not a[0] < a[1]:
            raise ScenarioError(f"{where}.{form}: needs [low, high] with low < high")
        if form == "log_uniform" and a[0] <= 0:
            raise ScenarioError(f"{where}.log_uniform: bounds must be > 0")
        bounds = [float(a[0]), float(a[1])]
    t.done()
    return Axis(key, tokens, mode, dist=form, bounds=bounds)


def _scenes(t: Table, base: dict) -> Scenes:
    obs = base.get("obstacles")
    k = t.raw("obstacle", 0)
    if not isinstance(k, int) or isinstance(k, bool) or k < 0:
        raise ScenarioError(f"scenes.obstacle: must be an index >= 0, got {k!r}")
    if not isinstance(obs, list) or k >= len(obs):
        raise ScenarioError(
            f"scenes.obstacle: the base scenario has {len(obs) if isinstance(obs, list) else 0}"
            f" [[obstacles]], no obstacles[{k}]"
        )

    def box(lo_key, hi_key):
        if not (t.has(lo_key) or t.has(hi_key)):
            return None, None
        lo, hi = t.array(lo_key, (3,)), t.array(hi_key, (3,))
        if np.any(lo > hi):
            raise ScenarioError(f"scenes.{hi_key}: must be >= {lo_key} in every coordinate")
        return lo, hi

    blo, bhi = box("box_low", "box_high")
    vlo, vhi = box("velocity_low", "velocity_high")
    speed = None
    if t.has("speed"):
        s = t.array("speed", (2,), minimum=0.0)
        if s[0] > s[1]:
            raise ScenarioError("scenes.speed: needs [low, high] with low <= high")
        speed = (float(s[0]), float(s[1]))
    if (vlo is None) == (speed is None):
        raise ScenarioError(
            "scenes: give either velocity_low/velocity_high (a box) or speed (aimed at the arm)"
        )
    clearance = t.number("clearance", 0.0, minimum=0.0)
    t.done()
    return Scenes(k, blo, bhi, vlo, vhi, speed, clearance)


def parse_sweep(path: str | Path) -> SweepSpec:
    """Read a sweep file and check its own fields (not yet the generated scenarios)."""
    path = Path(path)
    top = Table(read_toml(path, "sweep"), "")
    name = top.string("name", None, path.stem)
    title = top.string("title", None, name)
    base_path = _base_path(top.string("base"), path.parent)
    base = read_toml(base_path, "base scenario")
    seed = top.raw("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ScenarioError(f"seed: must be an integer >= 0, got {seed!r}")
    counts = {}
    for key in ("samples", "repeats"):
        v = top.raw(key, 1)
        if not isinstance(v, int) or isinstance(v, bool) or v < 1:
            raise ScenarioError(f"{key}: must be an integer >= 1, got {v!r}")
        counts[key] = v
    fixed = top.raw("set", {})
    if not isinstance(fixed, dict):
        raise ScenarioError("set: must be a table of dotted keys")
    for key, value in fixed.items():
        where = f'set."{key}"'
        apply(base, parse_key(key, where), _toml_value(value, where), "value", where)
    grid = top.raw("grid", {})
    if not isinstance(grid, dict):
        raise ScenarioError("grid: must be a table of dotted keys")
    axes = [_grid_axis(k, v, f'grid."{k}"') for k, v in grid.items()]
    rnd = top.raw("random", {})
    if not isinstance(rnd, dict):
        raise ScenarioError("random: must be a table of dotted keys")
    raxes = [_random_axis(k, v, f'random."{k}"') for k, v in rnd.items()]
    scenes = _scenes(top.table("scenes"), base) if top.has("scenes") else None
    seen: set[str] = set()
    for a in axes + raxes:
        if a.key in seen:
            raise ScenarioError(f'random."{a.key}": already swept in [grid]')
        seen.add(a.key)
    if counts["samples"] > 1 and not raxes and scenes is None:
        raise ScenarioError(
            "samples: needs a [random] or [scenes] table (repeats runs identical runs again)"
        )
    rep = top.table("report", {})
    metrics = rep.raw("metrics", list(DEFAULT_METRICS))
    if not isinstance(metrics, list) or not all(m in METRICS for m in metrics):
        raise ScenarioError(f"report.metrics: must list metrics among {list(METRICS)}")
    book_raw = rep.raw("book", {})
    if not isinstance(book_raw, dict):
        raise ScenarioError("report.book: must be a table of dotted key = [values]")
    by_key = {a.key: a for a in axes + raxes}
    book = {}
    for key, vals in book_raw.items():
        where = f'report.book."{key}"'
        if key not in by_key:
            raise ScenarioError(f"{where}: not a swept key")
        if not isinstance(vals, list) or not all(_is_number(v) for v in vals):
            raise ScenarioError(f"{where}: must be a list of numbers")
        book[by_key[key].column] = [float(v) for v in vals]
    grid_keys = [a.key for a in axes]
    plot_axes = rep.raw("axes", grid_keys[:2])
    if (
        not isinstance(plot_axes, list)
        or len(plot_axes) > 2
        or (grid_keys and not plot_axes)
        or any(k not in grid_keys for k in plot_axes)
        or len(set(plot_axes)) != len(plot_axes)
    ):
        raise ScenarioError(f"report.axes: must list one or two [grid] keys among {grid_keys}")
    rep.done()
    top.done()
    spec = SweepSpec(
        name, title, path, base_path, base, seed, counts["samples"], counts["repeats"],
        axes, raxes, scenes, metrics, book, plot_axes,
    )  # fmt: skip
    return spec


def base_value(spec: SweepSpec, axis: Axis):
    """The base scenario's own value of a swept field (None when it has none)."""
    node = spec.base
    for tok in axis.tokens:
        try:
            node = node[tok]
        except (KeyError, IndexError, TypeError):
            return None
    if axis.mode == "magnitude":
        try:
            return float(np.linalg.norm(np.asarray(node, dtype=float)))
        except (TypeError, ValueError):
            return None
    return node if _is_number(node) else None


def check_values(spec: SweepSpec, build) -> None:
    """Build the base and one scenario per grid value / random bound with the scenario
    loader ``build(doc, base_dir)``; the first rejected value is a one-line error."""
    try:
        build(copy.deepcopy(spec.base), spec.base_dir)
    except RedundancyError as exc:
        raise ScenarioError(f"base ({spec.base_path.name}): {exc}") from None
    for table, axes in (("grid", spec.grid), ("random", spec.random)):
        for a in axes:
            vals = a.values if a.values is not None else a.bounds
            for v in vals:
                where = f'{table}."{a.key}"'
                doc = copy.deepcopy(spec.base)
                apply(doc, a.tokens, v, a.mode, where)
                try:
                    build(doc, spec.base_dir)
                except RedundancyError as exc:
                    raise ScenarioError(f"{where} = {v!r}: {exc}") from None


# Metric columns of a run row (SI units) and how a heat-map cell aggregates repeated runs.
METRICS = {
    "min_obstacle_distance": "min",  # m, negative when penetrating
    "min_self_distance": "min",  # m
    "penetration": "mean",  # 1 when the arm penetrated; a cell shows the fraction of runs
    "penetration_steps": "max",  # steps with penetration
    "max_ep_norm": "max",  # m
    "final_ep_norm": "max",  # m
    "max_eo_norm": "max",  # rad
    "final_eo_norm": "max",  # rad
    "max_qd_norm": "max",  # rad/s
    "joint_limit_margin": "min",  # rad, smallest distance to a joint limit
    "steps": "min",
    "wall_time": "median",  # s
}
DEFAULT_METRICS = ("min_obstacle_distance", "max_qd_norm", "max_ep_norm")
