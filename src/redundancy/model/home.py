"""A sensible start for an arm, and a warning when a run starts singular or in contact.

*Singular* means: the smallest singular value of the scaled Jacobian ``[J_P / L; J_O]``
(``L = robot.characteristic_length``, so both blocks are in rad/s per rad/s) is below
:data:`SIGMA_MIN`. *In contact* means: a pair of ``robot.self_pairs`` has a signed distance
< 0 m.

The home of a URDF arm (:func:`choose_home`) is, in this order:

1. the first SRDF ``<group_state>`` that sets every joint of the chain, lies within the
   limits, is not singular and keeps every enabled pair at least ``clearance`` apart
   (xArm7's ``home`` is singular and its ``hold-up`` folds the wrist onto the base, so
   neither is taken);
2. otherwise the configuration nearest mid-range (distance measured in fractions of each
   joint's half range; unbounded joints count pi) with sigma_min >= :data:`SEARCH_SIGMA`
   (twice the warning threshold, so a small move does not make it singular) that keeps every
   enabled pair at least ``clearance`` apart, found among ``samples`` seeded candidates
   drawn at growing distances from mid-range (:func:`search_home`);
3. otherwise mid-range itself (the load then warns).

A home given by the caller is taken as it is; pairs that overlap there are then disabled
as ``default`` (as MoveIt's setup assistant does for its default pose).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from .pairs import pair_distances

if TYPE_CHECKING:
    from ..robot import Robot

SIGMA_MIN = 0.05  # below this singular value of [J_P / L; J_O] a start is singular
SEARCH_SIGMA = 0.1  # what a searched home must reach: twice the warning threshold
CLEARANCE = 0.01  # m between enabled self pairs at a searched home


class StartWarning(UserWarning):
    """A run starts at a singular configuration or with the arm in self contact."""


def sigma_min(robot: Robot, q: np.ndarray) -> float:
    """Smallest singular value of ``[J_P / L; J_O]`` at ``q`` (rad); 0 at a singularity."""
    J = robot.jacobian(q)
    Js = np.vstack([J[:3] / robot.characteristic_length, J[3:]])
    return float(np.linalg.svd(Js, compute_uv=False)[-1])


def mid_range(robot: Robot) -> np.ndarray:
    """Middle of each joint's range (rad); 0 for an unbounded joint."""
    return mid_range_of(robot.lower, robot.upper)


def _ok(robot: Robot, q: np.ndarray, pairs: np.ndarray, threshold: float, clear: float) -> bool:
    if sigma_min(robot, q) < threshold:
        return False
    d = pair_distances(robot, q, pairs)
    return bool(d.size == 0 or d.min() >= clear)


def search_home(
    robot: Robot,
    pairs: np.ndarray | None = None,
    threshold: float = SEARCH_SIGMA,
    clearance: float = CLEARANCE,
    samples: int = 4000,
    seed: int = 0,
) -> np.ndarray | None:
    """The candidate nearest mid-range that is not singular and keeps ``pairs`` (default
    ``robot.self_pairs``) at least ``clearance`` (m) apart, or None when none of the
    ``samples`` seeded candidates does. Candidates: mid-range, then mid-range plus random
    directions scaled to growing fractions of each half range, clipped to the limits."""
    pairs = robot.self_pairs if pairs is None else pairs
    mid = mid_range(robot)
    lo, hi = robot.lower, robot.upper
    half = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (hi - lo), np.pi)
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(samples, robot.n))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    r = np.linspace(0.0, 1.0, samples)[:, None] * np.sqrt(robot.n)
    Q = np.clip(mid + r * u * half, lo, hi)
    dist = np.linalg.norm((Q - mid) / half, axis=1)
    for k in np.argsort(dist, kind="stable"):
        if _ok(robot, Q[k], pairs, threshold, clearance):
            return Q[k].copy()
    return None


def group_state_home(
    robot: Robot,
    states: Mapping[str, Mapping[str, float]],
    pairs: np.ndarray | None = None,
    threshold: float = SIGMA_MIN,
    clearance: float = CLEARANCE,
) -> tuple[str, np.ndarray] | None:
    """The first group state that sets every joint of ``robot`` within its limits, is not
    singular and keeps ``pairs`` (default ``robot.self_pairs``) ``clearance`` (m) apart:
    ``(name, q)``, or None."""
    pairs = robot.self_pairs if pairs is None else pairs
    for name, vals in states.items():
        if not all(j in vals for j in robot.joint_names):
            continue
        q = np.array([vals[j] for j in robot.joint_names], dtype=float)
        if not np.all(np.isfinite(q)) or not robot.within_limits(q, 1e-9):
            continue
        q = np.clip(q, robot.lower, robot.upper)
        if _ok(robot, q, pairs, threshold, clearance):
            return name, q
    return None


def start_problems(robot: Robot, q: np.ndarray, threshold: float = SIGMA_MIN) -> list[str]:
    """What is wrong with starting at ``q`` (rad): singular, self contact (empty if fine)."""
    out = []
    s = sigma_min(robot, q)
    if s < threshold:
        out.append(f"near a singularity (sigma_min {s:.3f} < {threshold:g})")
    d = pair_distances(robot, q, robot.self_pairs)
    if d.size and d.min() < 0.0:
        k = int(np.argmin(d))
        i, j = robot.self_pairs[k]
        names = robot.body_links or tuple(f"link {int(x)}" for x in robot.bodies[:, 0])
        out.append(
            f"in self contact ({names[i]} / {names[j]} overlap by {-d[k] * 1e3:.1f} mm)"
        )
    return out


def warn_start(robot: Robot, q: np.ndarray, stacklevel: int = 3) -> list[str]:
    """Warn (:class:`StartWarning`, one line) when ``q`` is singular or in self contact;
    returns the problems found."""
    problems = start_problems(robot, np.asarray(q, dtype=float))
    if problems:
        warnings.warn(
            f"{robot.name}: the run starts " + " and ".join(problems)
            + "; pick another q0 (robot.home is a checked start)",
            StartWarning,
            stacklevel=stacklevel,
        )
    return problems


def mid_range_of(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Middle of each range (rad); 0 where a limit is infinite."""
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    ok = np.isfinite(lo) & np.isfinite(hi)
    return np.where(ok, 0.5 * (np.where(ok, lo, 0.0) + np.where(ok, hi, 0.0)), 0.0)


def choose_home(
    robot: Robot,
    pairs: np.ndarray,
    states: Mapping[str, Mapping[str, float]],
    home: str | np.ndarray | None = None,
    seed: int = 0,
) -> tuple[np.ndarray, str]:
    """``(q, how it was chosen)``: ``home`` when given (angles, rad, or a group state's
    name), else the rule of this module's docstring with ``pairs`` the enabled pairs."""
    from ..exceptions import ModelError

    if isinstance(home, str):
        if home not in states:
            raise ModelError(f"home: no group_state {home!r} in the SRDF (has {list(states)})")
        missing = [j for j in robot.joint_names if j not in states[home]]
        if missing:
            raise ModelError(f"home: group_state {home!r} does not set joint {missing[0]!r}")
        return np.array([states[home][j] for j in robot.joint_names]), f"group_state {home!r}"
    if home is not None:
        q = np.asarray(home, dtype=float)
        if q.shape != (robot.n,) or not np.all(np.isfinite(q)):
            raise ModelError(f"home: must be {robot.n} finite angles (rad)")
        return q, "given"
    got = group_state_home(robot, states, pairs)
    if got is not None:
        return got[1], f"SRDF group_state {got[0]!r}"
    found = search_home(robot, pairs, seed=seed)
    if found is not None:
        how = f"nearest mid-range with sigma_min >= {SEARCH_SIGMA:g}, clearance {CLEARANCE:g} m"
        return found, how
    warnings.warn(
        f"{robot.name}: no start found away from singularity and self contact; home is "
        "mid-range",
        StartWarning,
        stacklevel=3,
    )
    return mid_range(robot), "mid-range (no checked start found)"
