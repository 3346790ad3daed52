"""Robot data files (TOML): a DH table, limits, home, collision bodies, self pairs.

Angles in data files are in degrees where the key ends in ``_deg`` (readable tables), in
radians otherwise; lengths in metres. See ``data/robots/*.toml`` for complete examples.
Every key is checked: a wrong or missing key is a one-line :class:`ModelError` naming it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._validate import describe
from ..exceptions import ModelError

KINDS = {"sphere": 0, "capsule": 1, "cylinder": 2}
TOP_KEYS = {
    "name",
    "description",
    "dh",
    "limits",
    "home",
    "bodies",
    "self_pairs",
    "characteristic_length",
    "tip",
    "base",
}


def auto_self_pairs(bodies: np.ndarray, skip_links: int = 1) -> np.ndarray:
    """All body pairs whose links differ by more than ``skip_links`` (adjacent links share a
    joint and touch by construction)."""
    links = bodies[:, 0].astype(int)
    m = len(links)
    return np.array(
        [
            (i, j)
            for i in range(m)
            for j in range(i + 1, m)
            if abs(links[i] - links[j]) > skip_links
        ],
        dtype=np.int64,
    ).reshape(-1, 2)


def load_robot_file(path: str | Path):
    """Build a :class:`~redundancy.Robot` from a robot TOML file."""
    try:
        return _load_robot_file(Path(path))
    except ModelError:
        raise
    except UnicodeDecodeError:
        raise ModelError(f"{Path(path).name}: not a UTF-8 text file") from None
    except RecursionError:
        raise ModelError(f"{Path(path).name}: nested too deeply to read") from None
    except IsADirectoryError:
        raise ModelError(f"{path}: is a directory, not a robot file") from None
    except OSError as exc:
        raise ModelError(f"{path}: cannot read the robot file ({exc.strerror})") from None
    except (TypeError, ValueError, KeyError, AttributeError, IndexError) as exc:
        # a value of the wrong type somewhere in the tables: say where we were
        raise ModelError(
            f"{Path(path).name}: malformed value ({type(exc).__name__}: "
            f"{str(exc).splitlines()[0][:120]})"
        ) from None


def _load_robot_file(path: Path):
    from .._table import read_toml

    return build_robot(read_toml(path, "robot", ModelError), path.stem)


def build_robot(data: dict, name: str = "robot"):
    """Build a :class:`~redundancy.Robot` from an already parsed robot file (``name`` is the
    default of its ``name`` key); same checks and errors as :func:`load_robot_file`."""
    from .._table import Table
    from ..robot import Robot

    top = Table(data, "", ModelError)
    dh = top.table("dh")
    a_raw = dh.raw("a")
    if not isinstance(a_raw, list) or not a_raw:
        raise ModelError(
            f"dh.a: must be a non-empty list of link lengths (m), got {describe(a_raw)}"
        )
    n = len(a_raw)
    a = dh.array("a", (n,))
    d = dh.array("d", (n,)) if dh.has("d") else dh.array("b", (n,))
    alpha = dh.angles("alpha", (n,))
    offset = dh.angles("offset", (n,), np.zeros(n))
    convention = dh.string("convention", ("standard", "modified"), "standard")
    dh.done()
    lim = top.table("limits", {})
    lower = lim.angles("lower", (n,), np.full(n, -np.inf))
    upper = lim.angles("upper", (n,), np.full(n, np.inf))
    velocity = lim.array("velocity", (n,), np.full(n, np.inf), minimum=0.0)
    lim.done()
    hm = top.table("home", {})
    home = hm.angles("q", (n,), np.zeros(n))
    hm.done()
    rows = []
    bodies = top.raw("bodies", [])
    if not isinstance(bodies, list):
        raise ModelError(f"bodies: must be an array of tables ([[bodies]]), got {describe(bodies)}")
    for k, b in enumerate(bodies):
        bt = Table(b, f"bodies[{k}]", ModelError)
        link = bt.raw("link")
        if isinstance(link, bool) or not isinstance(link, int) or not 0 <= link <= n:
            raise ModelError(f"bodies[{k}].link: must be a link index 0..{n}, got {describe(link)}")
        kind = KINDS[bt.string("kind", tuple(KINDS))]
        if kind == 0:
            p0 = bt.array("center", (3,)) if bt.has("center") else bt.array("p0", (3,))
            p1 = bt.array("p1", (3,), p0)
        else:
            p0, p1 = bt.array("p0", (3,)), bt.array("p1", (3,))
        radius = bt.number("radius", minimum=0.0)
        bt.done()
        rows.append([float(link), kind, *p0, *p1, radius])
    body_rows = np.array(rows, dtype=float).reshape(-1, 9)
    sp = top.table("self_pairs", {"auto": True})
    auto = sp.raw("auto", False)
    if not isinstance(auto, bool):
        raise ModelError(f"self_pairs.auto: must be true or false, got {describe(auto)}")
    skip = sp.raw("skip_links", 1)
    if isinstance(skip, bool) or not isinstance(skip, int) or skip < 0:
        raise ModelError(
            f"self_pairs.skip_links: must be a whole number >= 0, got {describe(skip)}"
        )

    def pair_list(key):
        v = sp.raw(key, [])
        m = body_rows.shape[0]
        ok = isinstance(v, list) and all(
            isinstance(p, list)
            and len(p) == 2
            and all(isinstance(i, int) and not isinstance(i, bool) and 0 <= i < m for i in p)
            for p in v
        )
        if not ok:
            raise ModelError(f"self_pairs.{key}: must be a list of [i, j] body indices "
                             f"0..{m - 1}, got {describe(v)}")  # fmt: skip
        for k, p in enumerate(v):
            if p[0] == p[1]:
                raise ModelError(f"self_pairs.{key}[{k}]: pairs body {p[0]} with itself")
        return [tuple(sorted(p)) for p in v]

    drop, add = set(pair_list("exclude")), pair_list("include")
    sp.done()
    pairs = auto_self_pairs(body_rows, skip) if auto else np.zeros((0, 2), dtype=np.int64)
    pairs = [tuple(p) for p in pairs.tolist() if tuple(p) not in drop] + add
    pairs = np.array(sorted(set(pairs)), dtype=np.int64).reshape(-1, 2)
    base = top.array("base", (4, 4)) if top.has("base") else None
    tip = top.array("tip", (4, 4)) if top.has("tip") else None
    length = top.number("characteristic_length", 0.0, minimum=0.0)
    name = top.string("name", None, name)
    description = top.string("description", None, "")
    top.done(TOP_KEYS)
    return Robot.from_dh(
        a, alpha, d, offset,
        convention=convention, lower=lower, upper=upper, velocity=velocity, home=home,
        base=base, tip=tip, name=name, bodies=body_rows, self_pairs=pairs,
        characteristic_length=length, description=description,
    )  # fmt: skip
