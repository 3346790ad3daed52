"""Animation of a run (GIF, or MP4 when ffmpeg is installed) drawn with matplotlib 3D.

Same content as the HTML replay, simplified: arm bodies as the primitives they are (shaded
surfaces: flat-ended cylinders, capsules, spheres), obstacles as translucent surfaces and
their Surfaces of Influence as wireframes, the desired path, the actual trail and
critical-point pairs coloured by distance (red close, green far). It plays at real time
unless ``speed`` says otherwise. Metres, seconds, Z up.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.animation import FFMpegWriter, PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

from redundancy.exceptions import InputError
from redundancy.outputs.replay import (
    KIND_SPHERE,
    ReplayData,
    subsample_indices,
    take_samples,
    validate_replay_data,
)

#: Most frames written: a longer video at real time gets a lower frame rate instead.
MAX_FRAMES = 300

_ARM = "#e07b39"
_OBSTACLE = "#4a6fa5"
_SOI = "#7fa7d9"
_DESIRED = "#1f77b4"
_ACTUAL = "#d62728"


def _circle(n: int = 24) -> np.ndarray:
    a = np.linspace(0.0, 2.0 * np.pi, n + 1)
    return np.stack([np.cos(a), np.sin(a)], axis=1)


_CIRCLE = _circle()


def _sphere_segments(c: np.ndarray, r: float) -> list[np.ndarray]:
    """Three great circles and two latitude rings of a sphere, as polylines."""
    out = []
    ring = _CIRCLE
    for axes in ((0, 1), (0, 2), (1, 2)):
        pts = np.zeros((len(ring), 3))
        pts[:, axes[0]], pts[:, axes[1]] = ring[:, 0] * r, ring[:, 1] * r
        out.append(c + pts)
    for z in (-0.6, 0.6):
        pts = np.zeros((len(ring), 3))
        rr = r * np.sqrt(1.0 - z * z)
        pts[:, 0], pts[:, 1], pts[:, 2] = ring[:, 0] * rr, ring[:, 1] * rr, z * r
        out.append(c + pts)
    return out


def _cylinder_segments(a: np.ndarray, b: np.ndarray, r: float, caps: bool) -> list[np.ndarray]:
    """End circles and four side lines of a cylinder a->b (plus end spheres for a capsule)."""
    d = b - a
    length = np.linalg.norm(d)
    if length < 1e-12:
        return _sphere_segments(a, r) if caps else []
    w = d / length
    # Any unit vector not parallel to w gives an orthonormal basis (u, v, w).
    helper = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(w, helper)
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    ring = r * (_CIRCLE[:, :1] * u + _CIRCLE[:, 1:] * v)
    out = [a + ring, b + ring]
    for k in range(0, len(_CIRCLE) - 1, len(_CIRCLE) // 4):
        out.append(np.stack([a + ring[k], b + ring[k]]))
    if caps:
        out += _sphere_segments(a, r) + _sphere_segments(b, r)
    return out


def _primitive_segments(row: np.ndarray) -> list[np.ndarray]:
    """Wireframe polylines of one world primitive row ``[kind, p0, p1, radius]``."""
    if not np.all(np.isfinite(row[:4])) or not np.isfinite(row[7]) or row[7] <= 0:
        return []
    kind, a, b, r = int(row[0]), row[1:4], row[4:7], float(row[7])
    if kind == KIND_SPHERE or not np.all(np.isfinite(b)):
        return _sphere_segments(a, r)
    return _cylinder_segments(a, b, r, caps=kind == 1)


_LIGHT = np.array([0.35, -0.45, 0.82]) / np.linalg.norm([0.35, -0.45, 0.82])


def _basis(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(w, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(w, u)


def _sphere_quads(c: np.ndarray, r: float, n_lon: int = 12, n_lat: int = 6,
                  half: np.ndarray | None = None) -> list[np.ndarray]:
    """Quads of a sphere (or, with ``half`` = a unit axis, of the hemisphere on its side)."""
    lat = np.linspace(0.0 if half is not None else -np.pi / 2, np.pi / 2, n_lat + 1)
    lon = np.linspace(0.0, 2 * np.pi, n_lon + 1)
    w = np.array([0.0, 0.0, 1.0]) if half is None else half
    u, v = _basis(w)
    out = []
    for i in range(n_lat):
        for j in range(n_lon):
            quad = []
            for a, b in ((i, j), (i, j + 1), (i + 1, j + 1), (i + 1, j)):
                quad.append(c + r * (np.cos(lat[a]) * (np.cos(lon[b]) * u + np.sin(lon[b]) * v)
                                     + np.sin(lat[a]) * w))
            out.append(np.array(quad))
    return out


def _primitive_quads(kind: int, a: np.ndarray, b: np.ndarray, r: float) -> list[np.ndarray]:
    """Surface polygons of one primitive (link frame or world): a sphere at ``a``; a capsule
    (side + hemispherical ends) or a flat-ended cylinder (side + end disks) along a->b."""
    if kind == KIND_SPHERE or not np.all(np.isfinite(b)):
        return _sphere_quads(a, r)
    d = b - a
    length = float(np.linalg.norm(d))
    if length < 1e-12:
        return _sphere_quads(a, r) if kind == 1 else []
    w = d / length
    u, v = _basis(w)
    ang = np.linspace(0.0, 2 * np.pi, 17)
    ring = r * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v)
    out = [np.array([a + ring[k], a + ring[k + 1], b + ring[k + 1], b + ring[k]])
           for k in range(16)]
    if kind == 1:
        out += _sphere_quads(b, r, 12, 3, half=w) + _sphere_quads(a, r, 12, 3, half=-w)
    else:
        out += [a + ring[:-1], b + ring[:-1]]
    return out


def _shade(polys: list[np.ndarray], rgb: np.ndarray, alpha: float = 1.0) -> np.ndarray:
    """Lambert-shaded face colours (RGBA rows) for world-frame polygons."""
    cols = np.empty((len(polys), 4))
    for k, p in enumerate(polys):
        n = np.cross(p[1] - p[0], p[2] - p[0])
        nn = np.linalg.norm(n)
        lam = abs(float(n @ _LIGHT)) / nn if nn > 0 else 0.5
        cols[k, :3] = rgb * (0.45 + 0.55 * lam)
        cols[k, 3] = alpha
    return cols


def _hex_rgb(h: str) -> np.ndarray:
    return np.array([int(h[i : i + 2], 16) / 255.0 for i in (1, 3, 5)])


def _frame_samples(t: np.ndarray, fps: float, speed: float | None,
                   max_frames: int) -> tuple[np.ndarray, np.ndarray, float]:
    """(sample index of each frame, run time shown by each frame, frame rate to write).

    ``speed`` = 1: real time, frames at t0 + k speed / fps, each showing the last sample at
    or before its time; more than ``max_frames`` frames lower the rate instead (the duration
    stays real). ``speed`` None: one frame per sample (subsampled evenly to ``max_frames``)
    at ``fps``."""
    if speed is None:
        idx = subsample_indices(t.shape[0], max_frames)
        return idx, t[idx], float(fps)
    dur = float(t[-1] - t[0])
    if dur <= 0 or t.shape[0] == 1:
        return np.zeros(1, int), t[:1], float(fps)
    n = min(int(np.floor(dur * fps / speed + 1e-9)) + 1, max_frames)
    times = np.linspace(t[0], t[-1], n)
    idx = np.clip(np.searchsorted(t, times + 1e-12, side="right") - 1, 0, t.shape[0] - 1)
    return idx, times, (n - 1) * speed / dur


def _bounds(d: ReplayData) -> tuple[np.ndarray, float]:
    pts = [d.frames[:, :, :3, 3].reshape(-1, 3), d.ee_desired, d.ee_actual, np.zeros((1, 3))]
    for arr in (d.obstacles, d.obstacle_soi):
        if arr.size:
            for cols in (slice(1, 4), slice(4, 7)):
                p = arr[..., cols].reshape(-1, 3)
                r = arr[..., 7].reshape(-1, 1)
                pts += [p - r, p + r]
    allp = np.concatenate(pts)
    allp = allp[np.all(np.isfinite(allp), axis=1)]
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    half = max(float(np.max(hi - lo)) / 2.0, 0.1) * 1.05
    return (lo + hi) / 2.0, half


def write_video(
    path: str | Path,
    data: ReplayData,
    fps: float = 25,
    *,
    speed: float | None = 1.0,
    max_frames: int = MAX_FRAMES,
    dpi: int = 80,
    progress: bool | None = None,
) -> Path:
    """Render ``data`` to an animation file.

    Args:
        path: ``.gif`` (always works, Pillow) or ``.mp4`` (needs ``ffmpeg`` on PATH).
        data: the run (metres, seconds), as for :func:`redundancy.outputs.replay.write_replay`.
        fps: frames per second of the file (lowered when real time would need more than
            ``max_frames`` frames, so that the duration stays right).
        speed: playback speed, 1 = real time (the default), 2 = twice as fast; ``None``: one
            frame per sample at ``fps``, whatever the run's time step.
        max_frames: cap on the number of frames.
        dpi: resolution; the figure is 6.4 x 4.8 inches (512 x 384 pixels at 80 dpi).
        progress: a progress bar on stderr while rendering (tqdm); ``None``: when stderr is
            a terminal.

    Returns:
        The path written.

    Raises:
        InputError: bad ``data``, unsupported suffix, or ``.mp4`` without ffmpeg.
    """
    from tqdm import tqdm

    out = Path(path)
    suffix = out.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise InputError(f"video format {suffix or '(none)'!r} not supported: use .gif or .mp4")
    if suffix == ".mp4" and not FFMpegWriter.isAvailable():
        raise InputError("writing .mp4 needs ffmpeg on PATH: install ffmpeg or use a .gif path")
    if not (isinstance(fps, int | float) and fps > 0):
        raise InputError(f"fps must be > 0, got {fps!r}")
    if speed is not None and not (isinstance(speed, int | float) and speed > 0):
        raise InputError(f"speed must be > 0 or None, got {speed!r}")
    d = validate_replay_data(data)
    idx, clock_times, rate = _frame_samples(d.t, float(fps), speed, max_frames)
    d = take_samples(d, idx)

    fig = Figure(figsize=(6.4, 4.8), dpi=dpi)
    FigureCanvasAgg(fig)
    head = textwrap.wrap(d.title, 70)[:2] if d.title else []
    top = 1.0 - 0.045 * (len(head) + 1) - 0.01  # room for the title lines and the time
    ax = fig.add_subplot(projection="3d")
    fig.subplots_adjust(left=0, right=1, bottom=0, top=top)
    centre, half = _bounds(d)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1), zoom=0.88)
    ax.view_init(elev=25, azim=-55)  # roughly the replay page's default camera
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")

    ax.plot(*d.ee_desired.T, color=_DESIRED, lw=2.4, alpha=0.45, label="desired")
    (trail,) = ax.plot([], [], [], color=_ACTUAL, lw=1.0, label="actual")
    # arm bodies: surface polygons in their link frames, moved every frame
    arm_local = [(int(b[0]), _primitive_quads(int(b[1]), b[2:5], b[5:8], float(b[8])))
                 for b in d.bodies]
    arm = Poly3DCollection([], edgecolors="none")
    ax.add_collection3d(arm, autolim=False)
    arm_rgb, obst_rgb = _hex_rgb(_ARM), _hex_rgb(_OBSTACLE)
    obstacles = Poly3DCollection([], edgecolors="none")
    soi = Line3DCollection([], colors=_SOI, linewidths=0.6, alpha=0.35)
    ax.add_collection3d(obstacles, autolim=False)
    ax.add_collection3d(soi, autolim=False)
    finite_d = d.critical[..., 6][np.isfinite(d.critical[..., 6])]
    d_ref = max(float(np.abs(finite_d).max()) if finite_d.size else 0.0, 1e-9)
    cmap = colormaps["RdYlGn"]
    crit_lines = [
        ax.plot([], [], [], lw=1.5, marker="o", ms=3)[0] for _ in range(d.critical.shape[1])
    ]
    if d.obstacles.shape[1]:
        ax.plot([], [], [], color=_OBSTACLE, lw=6, alpha=0.6, label="obstacle")
    ax.legend(loc="upper right", fontsize=7)
    if head:
        fig.text(0.5, 0.99, "\n".join(head), ha="center", va="top", fontsize=9)
    clock = fig.text(0.5, top + 0.005, "", ha="center", va="bottom", fontsize=9)

    writer = (
        PillowWriter(fps=rate)
        if suffix == ".gif"
        else FFMpegWriter(fps=rate, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    bar = tqdm(total=d.t.shape[0], desc=f"video {out.name}", unit="frame", leave=False,
               disable=None if progress is None else not progress)
    with writer.saving(fig, str(out), dpi), bar:
        for i in range(d.t.shape[0]):
            fr = d.frames[i]
            polys = []
            for k, local in arm_local:
                R, p = fr[k, :3, :3], fr[k, :3, 3]
                polys += [q @ R.T + p for q in local]
            arm.set_verts(polys)
            arm.set_facecolor(_shade(polys, arm_rgb) if polys else "none")
            trail.set_data_3d(*d.ee_actual[: i + 1].T)
            ob = [q for row in d.obstacles[i] if np.all(np.isfinite(row[:4])) and row[7] > 0
                  for q in _primitive_quads(int(row[0]), row[1:4], row[4:7], float(row[7]))]
            obstacles.set_verts(ob)
            obstacles.set_facecolor(_shade(ob, obst_rgb, 0.6) if ob else "none")
            soi.set_segments([s for row in d.obstacle_soi[i] for s in _primitive_segments(row)])
            for c, ln in zip(d.critical[i], crit_lines, strict=True):
                if np.all(np.isfinite(c)):
                    ln.set_data_3d(*np.stack([c[0:3], c[3:6]]).T)
                    ln.set_color(cmap(min(max(c[6] / d_ref, 0.0), 1.0)))
                    ln.set_visible(True)
                else:
                    ln.set_visible(False)
            fast = f"  ({speed:g}x)" if speed not in (None, 1) else ""
            clock.set_text(f"t = {clock_times[i]:.2f} s{fast}")
            writer.grab_frame()
            bar.update()
    return out
