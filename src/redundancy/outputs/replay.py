"""Self-contained 3D replay of a run as one HTML file.

:func:`write_replay` writes a page that needs no network and no install to open: the run is
embedded as JSON and the viewer (three.js + the app in ``viewer/src/replay.js``, bundled by
``viewer/build.sh`` into ``vendor/replay.bundle.js``) is inlined after it.

All positions are metres in the world frame (Z up), times are seconds. See ``docs/viewer.md``.
"""

from __future__ import annotations

import html
import json
import re
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from redundancy.exceptions import InputError

#: Longest time series embedded in a page; longer runs are subsampled evenly (first and
#: last samples kept). At ~2 kB per sample for a 7-DOF arm this keeps pages at a few MB.
MAX_SAMPLES = 2000

KIND_SPHERE = 0
KIND_CAPSULE = 1
KIND_CYLINDER = 2
_KINDS = (KIND_SPHERE, KIND_CAPSULE, KIND_CYLINDER)


@dataclass
class ReplayData:
    """Everything the replay page and the video draw, one row per time sample.

    Attributes:
        t: (T,) sample times [s], non-decreasing.
        frames: (T, F, 4, 4) world poses of the robot's frames {1}..{F} (F = n_joints + 1;
            index k is the frame of link k, the last one is the end effector); metres.
        bodies: (m, 9) arm primitives in their link frame:
            ``[frame_index, kind, x0, y0, z0, x1, y1, z1, radius]``; frame_index is a
            0-based index into the F axis of ``frames``; kind 0 = sphere (centre p0),
            1 = capsule (segment p0-p1), 2 = flat-ended cylinder (axis p0->p1); metres.
        obstacles: (T, o, 8) world-frame obstacle primitives per sample:
            ``[kind, x0, y0, z0, x1, y1, z1, radius]``; o may be 0; a NaN row is hidden.
        obstacle_soi: (T, o, 8) each obstacle's Surface of Influence, same layout.
        ee_desired: (T, 3) desired end-effector position [m].
        ee_actual: (T, 3) actual end-effector position [m].
        critical: (T, c, 7) critical-point pairs ``[pa(3), pb(3), distance]`` [m];
            rows of NaN when inactive; c may be 0.
        title: shown at the top of the page / video.
        penetration: optional (T,) depth [m] >= 0 by which the arm is inside an obstacle or
            itself at each sample (0: clear; NaN: unknown); the page marks those samples.
        relaxed: optional (T,) largest relaxation of a hard limit (QP mode) at each sample,
            m/s or rad/s, >= 0 (0: every limit held); the page says when and by how much.
    """

    t: np.ndarray
    frames: np.ndarray
    bodies: np.ndarray
    obstacles: np.ndarray
    obstacle_soi: np.ndarray
    ee_desired: np.ndarray
    ee_actual: np.ndarray
    critical: np.ndarray
    title: str = ""
    penetration: np.ndarray | None = None
    relaxed: np.ndarray | None = None


def _as_float(name: str, value: Any) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"ReplayData.{name} must be a numeric array: {exc}") from None
    return arr


def _check_shape(name: str, arr: np.ndarray, expected: tuple[int | None, ...], hint: str) -> None:
    ok = arr.ndim == len(expected) and all(
        e is None or e == s for e, s in zip(expected, arr.shape, strict=True)
    )
    if not ok:
        raise InputError(f"ReplayData.{name} must have shape {hint}; got {arr.shape}")


def _empty_rows(arr: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    # Callers often pass np.empty(0) / [] for "no obstacles"; accept any size-0 array.
    return arr.reshape(shape) if arr.size == 0 else arr


def _check_kinds(name: str, kinds: np.ndarray) -> None:
    k = kinds[np.isfinite(kinds)]
    bad = ~np.isin(k, _KINDS)
    if bad.any():
        raise InputError(
            f"ReplayData.{name} kind must be 0 (sphere), 1 (capsule) or 2 (cylinder); "
            f"got {k[bad][0]!r}"
        )


def validate_replay_data(data: ReplayData) -> ReplayData:
    """Check shapes and values; return a copy with every array as float64.

    Raises:
        InputError: one line naming the offending field.
    """
    if not isinstance(data, ReplayData):
        raise InputError(f"expected ReplayData, got {type(data).__name__}")
    if not isinstance(data.title, str):
        raise InputError(f"ReplayData.title must be a str, got {type(data.title).__name__}")

    t = _as_float("t", data.t)
    _check_shape("t", t, (None,), "(T,)")
    T = t.shape[0]
    if T < 1:
        raise InputError("ReplayData.t must hold at least one sample")
    if not np.all(np.isfinite(t)):
        raise InputError("ReplayData.t must be finite")
    if np.any(np.diff(t) < 0):
        raise InputError("ReplayData.t must be non-decreasing")

    frames = _as_float("frames", data.frames)
    _check_shape("frames", frames, (T, None, 4, 4), f"(T, F, 4, 4) with T = {T}")
    F = frames.shape[1]
    if F < 1:
        raise InputError("ReplayData.frames must hold at least one frame (F >= 1)")
    if not np.all(np.isfinite(frames)):
        raise InputError("ReplayData.frames must be finite")

    bodies = _empty_rows(_as_float("bodies", data.bodies), (0, 9))
    _check_shape("bodies", bodies, (None, 9), "(m, 9)")
    if not np.all(np.isfinite(bodies)):
        raise InputError("ReplayData.bodies must be finite")
    idx = bodies[:, 0]
    if np.any((idx != np.round(idx)) | (idx < 0) | (idx >= F)):
        raise InputError(f"ReplayData.bodies frame_index must be integers in [0, {F - 1}]")
    _check_kinds("bodies", bodies[:, 1])
    if np.any(bodies[:, 8] < 0):
        raise InputError("ReplayData.bodies radius must be >= 0")

    obstacles = _empty_rows(_as_float("obstacles", data.obstacles), (T, 0, 8))
    _check_shape("obstacles", obstacles, (T, None, 8), f"(T, o, 8) with T = {T}")
    o = obstacles.shape[1]
    soi = _empty_rows(_as_float("obstacle_soi", data.obstacle_soi), (T, 0, 8))
    _check_shape("obstacle_soi", soi, (T, o, 8), f"(T, o, 8) = ({T}, {o}, 8) like obstacles")
    _check_kinds("obstacles", obstacles[..., 0])
    _check_kinds("obstacle_soi", soi[..., 0])

    ee_desired = _as_float("ee_desired", data.ee_desired)
    _check_shape("ee_desired", ee_desired, (T, 3), f"(T, 3) with T = {T}")
    ee_actual = _as_float("ee_actual", data.ee_actual)
    _check_shape("ee_actual", ee_actual, (T, 3), f"(T, 3) with T = {T}")

    critical = _empty_rows(_as_float("critical", data.critical), (T, 0, 7))
    _check_shape("critical", critical, (T, None, 7), f"(T, c, 7) with T = {T}")
    penetration = None
    if data.penetration is not None:
        penetration = _as_float("penetration", data.penetration)
        _check_shape("penetration", penetration, (T,), f"(T,) with T = {T}")
        if np.any(penetration[np.isfinite(penetration)] < 0):
            raise InputError("ReplayData.penetration must be >= 0 (a depth in metres)")
    relaxed = None
    if data.relaxed is not None:
        relaxed = _as_float("relaxed", data.relaxed)
        _check_shape("relaxed", relaxed, (T,), f"(T,) with T = {T}")
        if np.any(relaxed[np.isfinite(relaxed)] < 0):
            raise InputError("ReplayData.relaxed must be >= 0 (a relaxation in m/s or rad/s)")

    return ReplayData(
        t=t,
        frames=frames,
        bodies=bodies,
        obstacles=obstacles,
        obstacle_soi=soi,
        ee_desired=ee_desired,
        ee_actual=ee_actual,
        critical=critical,
        title=data.title,
        penetration=penetration,
        relaxed=relaxed,
    )


def subsample_indices(n: int, max_samples: int) -> np.ndarray:
    """Evenly spaced sample indices, at most ``max_samples``, always keeping first and last."""
    if max_samples < 1:
        raise InputError(f"max_samples must be >= 1, got {max_samples}")
    if n <= max_samples:
        return np.arange(n)
    if max_samples == 1:
        return np.array([0])
    return np.unique(np.round(np.linspace(0, n - 1, max_samples)).astype(int))


def take_samples(data: ReplayData, idx: np.ndarray) -> ReplayData:
    """The samples ``idx`` of every time series of (validated) ``data``."""
    return replace(
        data,
        t=data.t[idx],
        frames=data.frames[idx],
        obstacles=data.obstacles[idx],
        obstacle_soi=data.obstacle_soi[idx],
        ee_desired=data.ee_desired[idx],
        ee_actual=data.ee_actual[idx],
        critical=data.critical[idx],
        penetration=None if data.penetration is None else data.penetration[idx],
        relaxed=None if data.relaxed is None else data.relaxed[idx],
    )


def _json_array(arr: np.ndarray) -> list[Any]:
    # JSON has no NaN/inf: non-finite entries become null (the page treats them as missing).
    finite = np.isfinite(arr)
    if finite.all():
        return arr.tolist()
    obj = arr.astype(object)
    obj[~finite] = None
    return obj.tolist()


def replay_json(data: ReplayData, sample_index: np.ndarray | None = None) -> str:
    """The page's JSON for validated ``data`` (compact; floats keep full precision)."""
    payload: dict[str, Any] = {
        name: _json_array(getattr(data, name))
        for name in (
            "t",
            "frames",
            "bodies",
            "obstacles",
            "obstacle_soi",
            "ee_desired",
            "ee_actual",
            "critical",
        )
    }
    if data.penetration is not None:
        payload["penetration"] = _json_array(data.penetration)
    if data.relaxed is not None:
        payload["relaxed"] = _json_array(data.relaxed)
    payload["title"] = data.title
    # Extra field: which input sample each page sample is (differs from 0..T-1 when subsampled).
    idx = np.arange(data.t.shape[0]) if sample_index is None else sample_index
    payload["sample_index"] = [int(i) for i in idx]
    return json.dumps(payload, separators=(",", ":"), allow_nan=False)


def _bundle() -> str:
    path = resources.files("redundancy.outputs").joinpath("vendor", "replay.bundle.js")
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(
            f"replay viewer bundle missing at {path}; rebuild it with `sh viewer/build.sh`"
        ) from None


def _json_for_script(text: str) -> str:
    # In JSON "<" only occurs inside strings, where \u003c means the same and cannot end the
    # <script> element early.
    return text.replace("<", "\\u003c")


def _js_for_script(text: str) -> str:
    # esbuild already escapes "</script" inside string literals; this is a guard for comments.
    text = re.sub(r"</(script)", r"<\\/\1", text, flags=re.IGNORECASE)
    if "<!--" in text:
        raise InputError("replay viewer bundle contains '<!--'; rebuild with viewer/build.sh")
    return text


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="redundancy.outputs.replay">
<title>{title}</title>
</head>
<body>
<script id="replay-data" type="application/json">{data}</script>
<script>{bundle}</script>
</body>
</html>
"""


def write_replay(path: str | Path, data: ReplayData, *, max_samples: int = MAX_SAMPLES) -> Path:
    """Write a self-contained HTML replay of ``data`` to ``path``.

    Args:
        path: output file (conventionally ``<run_dir>/replay.html``); parent dirs are created.
        data: the run; positions in metres, times in seconds.
        max_samples: runs with more samples are subsampled evenly to this many (first and last
            kept); ``window.REPLAY_DATA.sample_index`` maps page samples to input samples.

    Returns:
        The path written.

    Raises:
        InputError: a field of ``data`` has the wrong shape or values.
    """
    data = validate_replay_data(data)
    idx = subsample_indices(data.t.shape[0], max_samples)
    page_data = take_samples(data, idx)
    text = _PAGE.format(
        title=html.escape(data.title or "redundancy replay"),
        data=_json_for_script(replay_json(page_data, idx)),
        bundle=_js_for_script(_bundle()),
    )
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    return out
