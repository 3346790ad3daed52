"""Fuzzing every shipped scenario and robot file (issue 14): each mutation either loads
cleanly (and, for a sample, runs a few steps) or is refused with a one-line project error
(``redundancy.exceptions``); never another exception, and never a nonsense value accepted.

A mutation is *nonsense* when no reading of the file could make it right: a boolean, NaN,
inf or a string where a number is meant, a negative weight, gain, radius, margin or time, an
array with one entry too many, a table or a 100-deep list in place of a value, an unknown
key. Those must be refused. Others (huge, tiny or zero numbers, a value wrapped in a list, a
key deleted) may go either way. Seeded: the same 1 202 cases every run.
"""

import copy
import warnings

import numpy as np
import pytest

import redundancy as rd
from redundancy.model.files import build_robot
from redundancy.reproduce import scenario_dir
from redundancy.scenario import build_scenario

ROBOT_DIR = scenario_dir().parent / "robots"
SCENARIOS = sorted({p.resolve() for p in scenario_dir().glob("*.toml")})
ROBOTS = sorted(ROBOT_DIR.glob("*.toml"))
CASES_PER_FILE = 40
RUN_EVERY = 8  # run a few steps for one accepted mutation in this many

NONNEG_KEYS = {"weight", "gain", "radius", "soi_margin", "dt", "duration", "margin", "buffer",
               "buffer_deg", "minimum", "maximum", "length", "period", "characteristic_length",
               "skip_links", "time", "max_position_error", "joints", "include", "exclude",
               "link"}  # fmt: skip
NONNEG_PATHS = {("damping", "value"), ("limits", "velocity")}


def _leaves(node, path=()):
    """Paths (keys and indices) of every value that is not a table, and of the elements of
    numeric arrays; the free-form ``book`` table is skipped."""
    if isinstance(node, dict):
        for k, v in node.items():
            if path == () and k == "book":
                continue
            yield from _leaves(v, (*path, k))
    elif isinstance(node, list) and node and all(isinstance(v, dict) for v in node):
        for i, v in enumerate(node):  # an array of tables
            yield from _leaves(v, (*path, i))
    else:
        yield path
        if isinstance(node, list):
            for i, v in enumerate(node):
                yield from _leaves(v, (*path, i))


def _get(doc, path):
    for k in path:
        doc = doc[k]
    return doc


def _set(doc, path, value):
    _get(doc, path[:-1])[path[-1]] = value


def _key(path):
    """The table key a leaf belongs to (the last string in its path) and its parent key."""
    keys = [k for k in path if isinstance(k, str)]
    return keys[-1] if keys else "", keys[-2] if len(keys) > 1 else ""


def _is_number(v):
    return isinstance(v, int | float) and not isinstance(v, bool)


def _numeric_array(v):
    return isinstance(v, list) and v and all(_is_number(x) or _numeric_array(x) for x in v)


def mutations(doc, rng):
    """(label, mutated document, must_refuse) cases for one parsed file."""
    leaves = list(_leaves(doc))
    tables = [()] + [p[:-1] for p in leaves if p[:-1] and isinstance(_get(doc, p[:-1]), dict)]
    out = []
    for _ in range(CASES_PER_FILE):
        path = leaves[rng.integers(len(leaves))]
        v = _get(doc, path)
        key, parent = _key(path)
        kinds = ["bool", "nan", "inf", "string", "table", "deep", "unknown", "huge", "tiny",
                 "zero", "nest", "delete"]  # fmt: skip
        if _is_number(v) and v > 0:
            kinds.append("negative")
        if _numeric_array(v):
            kinds.append("extend")
        kind = kinds[rng.integers(len(kinds))]
        new = copy.deepcopy(doc)
        refuse = True
        if kind == "bool":
            if isinstance(v, bool):
                continue
            _set(new, path, bool(rng.integers(2)))
        elif kind in ("nan", "inf"):
            _set(new, path, float("nan") if kind == "nan" else float(rng.choice([1, -1])) * np.inf)
        elif kind == "string":
            if isinstance(v, str):
                continue
            _set(new, path, "1.0")
        elif kind == "table":
            _set(new, path, {})
        elif kind == "deep":
            deep = [1.0]
            for _ in range(100):
                deep = [deep]
            _set(new, path, deep)
        elif kind == "unknown":
            where = tables[rng.integers(len(tables))]
            _get(new, where)["bogus_key"] = 1.0
        elif kind == "negative":
            _set(new, path, -v)
            refuse = key in NONNEG_KEYS or (parent, key) in NONNEG_PATHS
        elif kind == "extend":
            _set(new, path, [*v, 0.0])
        else:  # may go either way
            refuse = False
            if kind == "delete":
                del _get(new, path[:-1])[path[-1]]
            elif kind == "nest":
                _set(new, path, [v])
            elif _is_number(v):
                _set(new, path, {"huge": 1e308, "tiny": 1e-300, "zero": 0}[kind])
            else:
                continue
        if path and path[0] in ("name", "title", "description") and kind != "unknown":
            refuse = refuse and not isinstance(_get(new, path), str)
        out.append((f"{kind} at {'.'.join(map(str, path)) or '(top)'}", new, refuse))
    return out


def _check(build, label, must_refuse, run=None):
    """None when the case behaves; else a one-line description of what went wrong."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a numpy RuntimeWarning before an error is a bug too
        try:
            obj = build()
        except rd.RedundancyError as exc:
            msg = str(exc)
            if "\n" in msg or ": " not in msg:
                return f"{label}: not a one-line 'field: problem' message: {msg[:200]!r}"
            return None
        except Exception as exc:
            return f"{label}: {type(exc).__name__}: {str(exc)[:160]}"
    if must_refuse:
        return f"{label}: nonsense accepted"
    if run is not None:
        try:
            run(obj)
        except rd.RedundancyError:
            pass
        except Exception as exc:
            return f"{label}: run raised {type(exc).__name__}: {str(exc)[:160]}"
    return None


def _short_run(s):
    with np.errstate(all="ignore"):
        rd.simulate(s.controller, s.q0, 3 * s.dt, s.dt)


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_fuzz_scenario(path):
    import tomllib

    doc = tomllib.loads(path.read_text())
    build_scenario(copy.deepcopy(doc), base_dir=path.parent)  # the file itself loads
    rng = np.random.default_rng(sum(map(ord, path.stem)))
    problems = []
    cases = mutations(doc, rng)
    assert sum(refuse for *_, refuse in cases) >= CASES_PER_FILE // 4  # the test can fail
    for n, (label, new, refuse) in enumerate(cases):
        run = _short_run if n % RUN_EVERY == 0 else None
        p = _check(lambda new=new: build_scenario(new, base_dir=path.parent), label, refuse, run)
        if p:
            problems.append(p)
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("path", ROBOTS, ids=[p.stem for p in ROBOTS])
def test_fuzz_robot_file(path):
    import tomllib

    doc = tomllib.loads(path.read_text())
    build_robot(copy.deepcopy(doc), path.stem)
    rng = np.random.default_rng(sum(map(ord, path.stem)))
    problems = []
    for _ in range(4):  # robot files are cheap to build: four rounds
        for label, new, refuse in mutations(doc, rng):
            p = _check(lambda new=new: build_robot(new, path.stem), label, refuse)
            if p:
                problems.append(p)
    assert not problems, "\n".join(problems)
