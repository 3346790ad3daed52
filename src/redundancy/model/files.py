"""Robot data files (TOML): a DH table, limits, home, collision bodies, self pairs.

Angles in data files are in degrees where the key ends in ``_deg`` (readable tables), in
radians otherwise; lengths in metres. See ``data/robots/*.toml`` for complete examples.
Every key is checked: a wrong or missing key is a one-line :class:`ModelError` naming it.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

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


def _angles(table: dict, key: str, where: str, n: int | None = None, default=None) -> np.ndarray:
    if key + "_deg" in table:
        v = np.radians(np.asarray(table[key + "_deg"], dtype=float))
    elif key in table:
        v = np.asarray(table[key], dtype=float)
    elif default is not None:
        v = np.asarray(default, dtype=float)
    else:
        raise ModelError(f"{where}: missing {key!r} (or {key + '_deg'!r})")
    if n is not None and v.shape != (n,):
        raise ModelError(f"{where}.{key}: expected {n} values, got {v.size}")
    return v


def _transform(value, where: str) -> np.ndarray:
    T = np.asarray(value, dtype=float)
    if T.shape != (4, 4):
        raise ModelError(f"{where}: must be a 4x4 matrix")
    return T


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
    from ..robot import Robot

    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ModelError(f"robot file not found: {path}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"{path.name}: not valid TOML ({exc})") from None
    unknown = set(data) - TOP_KEYS
    if unknown:
        raise ModelError(f"{path.name}: unknown key {sorted(unknown)[0]!r}")
    try:
        dh = data["dh"]
    except KeyError:
        raise ModelError(f"{path.name}: missing [dh] table") from None
    a = np.asarray(dh.get("a", []), dtype=float)
    n = a.size
    alpha = _angles(dh, "alpha", "dh", n)
    d = np.asarray(dh.get("d", dh.get("b", [])), dtype=float)
    offset = _angles(dh, "offset", "dh", n, default=np.zeros(n))
    lim = data.get("limits", {})
    lower = _angles(lim, "lower", "limits", n, default=np.full(n, -np.inf))
    upper = _angles(lim, "upper", "limits", n, default=np.full(n, np.inf))
    velocity = np.asarray(lim.get("velocity", np.full(n, np.inf)), dtype=float)
    home = _angles(data.get("home", {}), "q", "home", n, default=np.zeros(n))
    rows = []
    for k, b in enumerate(data.get("bodies", [])):
        where = f"bodies[{k}]"
        try:
            kind = KINDS[b["kind"]]
            p0 = np.asarray(b.get("p0", b.get("center")), dtype=float)
            p1 = np.asarray(b.get("p1", p0), dtype=float)
            row = [float(b["link"]), kind, *p0, *p1, float(b["radius"])]
        except KeyError as exc:
            raise ModelError(f"{where}: missing or unknown {exc.args[0]!r}") from None
        if len(row) != 9:
            raise ModelError(f"{where}: p0 and p1 must have 3 coordinates")
        rows.append(row)
    bodies = np.array(rows, dtype=float).reshape(-1, 9)
    sp = data.get("self_pairs", {"auto": True})
    pairs = (
        auto_self_pairs(bodies, int(sp.get("skip_links", 1)))
        if sp.get("auto")
        else np.zeros((0, 2), dtype=np.int64)
    )
    drop = {tuple(sorted(p)) for p in sp.get("exclude", [])}
    add = [tuple(sorted(p)) for p in sp.get("include", [])]
    pairs = [tuple(p) for p in pairs.tolist() if tuple(p) not in drop] + add
    pairs = np.array(sorted(set(pairs)), dtype=np.int64).reshape(-1, 2)
    try:
        return Robot.from_dh(
            a,
            alpha,
            d,
            offset,
            convention=dh.get("convention", "standard"),
            lower=lower,
            upper=upper,
            velocity=velocity,
            home=home,
            base=_transform(data["base"], "base") if "base" in data else None,
            tip=_transform(data["tip"], "tip") if "tip" in data else None,
            name=data.get("name", path.stem),
            bodies=bodies,
            self_pairs=pairs,
            characteristic_length=float(data.get("characteristic_length", 0.0)),
            description=data.get("description", ""),
        )
    except ValueError as exc:
        raise ModelError(f"{path.name}: {exc}") from None
