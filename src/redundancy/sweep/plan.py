"""Expand a checked sweep into run dicts: grid x samples (random values, random scenes) x
repeats. A run dict holds everything a worker needs (the full scenario document) and is
keyed by a hash of what determines its result, so a rerun can skip finished runs.

Sample ``j`` draws from its own seed (derived from the sweep seed and ``j`` only), so every
grid point sees the same random samples (common random numbers: differences across the
grid are the grid's, not the draws').
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import pickle

import numpy as np

from ..exceptions import ScenarioError
from .spec import Axis, Scenes, SweepSpec, apply

_MAX_TRIES = 1000  # rejection draws for a scene start clear of the arm


def run_key(scenario: dict, seed: int, repeat: int) -> str:
    """Hash of a run: its scenario document, seed and repeat index (16 hex digits)."""
    blob = json.dumps([scenario, seed, repeat], sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def sample_seed(seed: int, j: int) -> int:
    """The seed of sample ``j`` of a sweep seeded ``seed``."""
    return int(np.random.SeedSequence([seed, j]).generate_state(1)[0])


def _draw(a: Axis, rng: np.random.Generator):
    if a.dist == "choice":
        return a.bounds[int(rng.integers(len(a.bounds)))]
    lo, hi = a.bounds
    if a.dist == "log_uniform":
        return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
    return float(rng.uniform(lo, hi))


def arm_points(spec: SweepSpec, scenario) -> np.ndarray:
    """The arm's joint origins at its start configuration, in the scenario's length unit."""
    from ..scenario import UNITS

    return scenario.robot.frames(scenario.q0)[:, :3, 3] / UNITS[scenario.units]


def _seg_dist(p: np.ndarray, pts: np.ndarray) -> float:
    a, b = pts[:-1], pts[1:]
    ab = b - a
    t = np.clip(
        np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0, 1
    )
    return float(np.min(np.linalg.norm(a + t[:, None] * ab - p, axis=1)))


def _scene(sc: Scenes, obstacle: dict, pts: np.ndarray, reach: float, rng) -> tuple:
    """A start (centre) and velocity for one scene, in scenario units."""
    lo = sc.box_low if sc.box_low is not None else pts[0] - reach
    hi = sc.box_high if sc.box_high is not None else pts[0] + reach
    radius = float(obstacle.get("radius", 0.0)) + float(obstacle.get("soi_margin", 0.0))
    for _ in range(_MAX_TRIES):
        start = rng.uniform(lo, hi)
        if not sc.clearance or _seg_dist(start, pts) >= sc.clearance + radius:
            break
    else:
        raise ScenarioError(
            f"scenes.clearance: no start in the box clear of the arm after {_MAX_TRIES} draws"
        )
    if sc.speed is not None:
        # aim at a point drawn uniformly along the arm's links
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        i = int(rng.choice(len(seg), p=seg / seg.sum()))
        target = pts[i] + rng.uniform() * (pts[i + 1] - pts[i])
        d = target - start
        n = np.linalg.norm(d)
        d = d / n if n > 0 else np.array([1.0, 0.0, 0.0])
        vel = d * rng.uniform(*sc.speed)
    else:
        vel = rng.uniform(sc.velocity_low, sc.velocity_high)
    return [float(x) for x in start], [float(x) for x in vel]


def _place(obstacle: dict, start: list, vel: list) -> None:
    if obstacle.get("kind") == "sphere" or "center" in obstacle:
        obstacle["center"] = start
    else:
        p0, p1 = np.asarray(obstacle["p0"], float), np.asarray(obstacle["p1"], float)
        shift = np.asarray(start) - (p0 + p1) / 2
        obstacle["p0"] = [float(x) for x in p0 + shift]
        obstacle["p1"] = [float(x) for x in p1 + shift]
    obstacle["motion"] = {"type": "linear", "velocity": vel}


def column_value(v):
    """A swept value as it goes into the row: numbers as float (one type per column)."""
    if isinstance(v, bool) or isinstance(v, str):
        return v
    if isinstance(v, int | float):
        return float(v)
    if isinstance(v, list):
        return [column_value(x) for x in v]
    return v


def expand(spec: SweepSpec, base_scenario=None) -> list[dict]:
    """Every run of the sweep, in a fixed order. ``base_scenario`` (the built base, for
    random scenes) is built here when not given."""
    pts = reach = None
    if spec.scenes is not None:
        if base_scenario is None:
            from ..scenario import build_scenario

            base_scenario = build_scenario(copy.deepcopy(spec.base), spec.base_dir)
        pts = arm_points(spec, base_scenario)
        reach = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    randomised = bool(spec.random) or spec.scenes is not None
    # draws first: the same samples at every grid point
    samples = []
    for j in range(spec.samples):
        seed = sample_seed(spec.seed, j) if randomised else spec.seed
        rng = np.random.default_rng(seed)
        vals = {a.key: _draw(a, rng) for a in spec.random}
        scene = None
        if spec.scenes is not None:
            k = spec.scenes.obstacle
            scene = _scene(spec.scenes, spec.base["obstacles"][k], pts, reach, rng)
        samples.append((seed, vals, scene))
    runs = []
    grid_vals = [a.values for a in spec.grid]
    base_dir = spec.base_dir
    base_blob = pickle.dumps(spec.base)  # unpickling is a much faster deep copy
    for point in itertools.product(*grid_vals):
        for j, (seed, rvals, scene) in enumerate(samples):
            doc = pickle.loads(base_blob)
            values = {}
            for a, v in zip(spec.grid, point, strict=True):
                apply(doc, a.tokens, v, a.mode, f'grid."{a.key}"')
                values[a.column] = column_value(v)
            for a in spec.random:
                apply(doc, a.tokens, rvals[a.key], a.mode, f'random."{a.key}"')
                values[a.column] = column_value(rvals[a.key])
            if scene is not None:
                k = spec.scenes.obstacle
                _place(doc["obstacles"][k], *scene)
                values[f"obstacles[{k}].center"] = scene[0]
                values[f"obstacles[{k}].motion.velocity"] = scene[1]
            for r in range(spec.repeats):
                runs.append(
                    {
                        "key": run_key(doc, seed, r),
                        "index": len(runs),
                        "scenario": doc,
                        "base_dir": base_dir,
                        "values": values,
                        "seed": seed,
                        "sample": j,
                        "repeat": r,
                    }
                )
    return runs
