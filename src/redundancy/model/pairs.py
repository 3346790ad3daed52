"""Self-collision pairs chosen the way MoveIt's setup assistant chooses them.

Start from every pair of bodies on different chain links, then disable, in this order:

* ``adjacent``: bodies on the same or on neighbouring chain links (they share a joint and
  touch by construction);
* ``srdf: <reason>``: the links are listed in the SRDF's ``<disable_collisions>``;
* ``always``: the pair overlaps in at least ``always`` (95 %, MoveIt's default) of
  ``samples`` configurations drawn uniformly within the joint limits (seeded; continuous
  joints in [-pi, pi]): the task could never clear it;
* ``always close``: the pair is never more than ``margin`` (m) apart in those samples:
  fitted bodies two links apart that meet around the link between them (UR's base and
  upper arm), which the task would push on at every step without any real danger;
* ``never``: the pair never comes within ``margin`` (m) in those samples;
* ``default``: the pair overlaps at the home pose (:func:`disable_at`), as MoveIt does for
  its default pose;
* ``excluded``: the caller's exclude list; the caller's include list re-enables a pair
  whatever the reason (the robot file wins).

The report is a tuple of ``((i, j), reason)`` with body indices into ``robot.bodies``;
:func:`format_report` prints it with link names.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..compiled import warmup as _warmup

if TYPE_CHECKING:
    from ..robot import Robot

Pair = tuple[int, int]
Report = tuple[tuple[Pair, str], ...]


def world_rows(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Packed world rows (m, 8) of the robot's bodies at ``q`` (rad), as ``bodies_world``."""
    B = robot.bodies
    F = robot.frames(q)[B[:, 0].astype(np.int64)]
    out = np.empty((B.shape[0], 8))
    out[:, 0] = B[:, 1]
    out[:, 1:4] = np.einsum("kij,kj->ki", F[:, :3, :3], B[:, 2:5]) + F[:, :3, 3]
    out[:, 4:7] = np.einsum("kij,kj->ki", F[:, :3, :3], B[:, 5:8]) + F[:, :3, 3]
    out[:, 7] = B[:, 8]
    return out


def pair_distances(robot: Robot, q: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """Signed distances (m) of body ``pairs`` (k, 2) at ``q`` (rad)."""
    pairs = np.ascontiguousarray(pairs, dtype=np.int64).reshape(-1, 2)
    if pairs.shape[0] == 0:
        return np.zeros(0)
    W = world_rows(robot, q)
    out = np.empty((pairs.shape[0], 10))
    _warmup.call("distance", "batch_distance", W, W, pairs, out)
    return out[:, 0].copy()


def sample_configurations(robot: Robot, samples: int, seed: int = 0) -> np.ndarray:
    """``samples`` configurations (samples, n) uniform within the limits (rad); unbounded
    joints in [-pi, pi]. Seeded: the same seed gives the same samples."""
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    return np.random.default_rng(seed).uniform(lo, hi, size=(int(samples), robot.n))


def candidate_pairs(robot: Robot) -> tuple[np.ndarray, list[tuple[Pair, str]]]:
    """Pairs of bodies more than one chain link apart, and the ``adjacent`` ones left out."""
    links = robot.bodies[:, 0].astype(int)
    keep: list[Pair] = []
    out: list[Pair] = []
    for i in range(len(links)):
        for j in range(i + 1, len(links)):
            (keep if abs(links[i] - links[j]) > 1 else out).append((i, j))
    return np.array(keep, dtype=np.int64).reshape(-1, 2), [(p, "adjacent") for p in out]


def sampled_pairs(
    robot: Robot,
    body_links: Sequence[str] = (),
    srdf_disabled: Iterable[tuple[str, str, str]] = (),
    samples: int = 1000,
    seed: int = 0,
    margin: float = 0.05,
    always: float = 0.95,
) -> tuple[np.ndarray, list[tuple[Pair, str]]]:
    """Enabled pairs (k, 2) and the disabled ones with their reason, before the home pose
    is known (reasons ``adjacent``, ``srdf: ...``, ``always``, ``always close``,
    ``never``).

    ``body_links`` names the URDF link of each body (needed to apply ``srdf_disabled``,
    ``(link1, link2, reason)`` triples); ``margin`` in metres.
    """
    cand, report = candidate_pairs(robot)
    if len(body_links) and cand.size:
        srdf = {frozenset((a, b)): r for a, b, r in srdf_disabled}
        keep = []
        for i, j in cand.tolist():
            r = srdf.get(frozenset((body_links[i], body_links[j])))
            if r is None:
                keep.append((i, j))
            else:
                report.append(((i, j), f"srdf: {r}" if r else "srdf"))
        cand = np.array(keep, dtype=np.int64).reshape(-1, 2)
    if cand.shape[0] and samples > 0:
        Q = sample_configurations(robot, samples, seed)
        D = np.array([pair_distances(robot, q, cand) for q in Q])
        hit = np.mean(D < 0.0, axis=0) >= always
        close = np.all(D <= margin, axis=0)
        never = np.all(D > margin, axis=0)
        for (i, j), a, c, nv in zip(cand.tolist(), hit, close, never, strict=True):
            if a or c or nv:
                report.append(((i, j), "always" if a else "always close" if c else "never"))
        cand = cand[~(hit | close | never)]
    return cand, report


def disable_at(
    robot: Robot, q: np.ndarray, pairs: np.ndarray, reason: str = "default"
) -> tuple[np.ndarray, list[tuple[Pair, str]]]:
    """Drop the pairs that overlap at ``q`` (rad): ``(kept pairs, [(pair, reason)])``."""
    d = pair_distances(robot, q, pairs)
    hit = d < 0.0
    return pairs[~hit], [((int(i), int(j)), reason) for i, j in pairs[hit]]


def apply_overrides(
    pairs: np.ndarray,
    report: list[tuple[Pair, str]],
    include: Iterable[Pair] = (),
    exclude: Iterable[Pair] = (),
) -> tuple[np.ndarray, Report]:
    """The caller's lists win: ``exclude`` drops pairs (reason ``excluded``), ``include``
    adds them back whatever the automatic reason. Returns sorted pairs and the report."""
    inc: set[Pair] = {(min(p), max(p)) for p in include}
    exc: set[Pair] = {(min(p), max(p)) for p in exclude} - inc
    enabled = {tuple(p) for p in pairs.tolist()}
    final = [(p, r) for p, r in report if p not in inc]
    final += [(p, "excluded") for p in sorted(exc) if p in enabled]
    enabled = (enabled - exc) | inc
    arr = np.array(sorted(enabled), dtype=np.int64).reshape(-1, 2)
    return arr, tuple(sorted(((int(a), int(b)), r) for (a, b), r in final))


def format_report(robot: Robot) -> str:
    """The disabled pairs of ``robot.pair_report``, one per line with the links' names,
    then a count line."""
    names = robot.body_links or tuple(f"link {int(k)}" for k in robot.bodies[:, 0])
    lines = [
        f"  {i:3d} {names[i]:<28s} {j:3d} {names[j]:<28s} {r}" for (i, j), r in robot.pair_report
    ]
    counts: dict[str, int] = {}
    for _, r in robot.pair_report:
        key = "srdf" if r.startswith("srdf") else r
        counts[key] = counts.get(key, 0) + 1
    summary = ", ".join(f"{v} {k}" for k, v in sorted(counts.items())) or "none"
    lines.append(
        f"{robot.name}: {len(robot.self_pairs)} self pairs checked, "
        f"{len(robot.pair_report)} disabled ({summary})"
    )
    return "\n".join(lines)


def print_report(robot: Robot) -> None:
    """Print :func:`format_report`."""
    print(format_report(robot))
