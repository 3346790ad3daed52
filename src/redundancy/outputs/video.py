"""Animation of a run (GIF, or MP4 when ffmpeg is installed) drawn with matplotlib 3D.

Same content as the HTML replay, simplified: arm bodies as thick line segments and dots,
obstacles and their Surfaces of Influence as wireframes, desired path, actual trail and
critical-point pairs coloured by distance (red close, green far). Metres, Z up.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.animation import FFMpegWriter, PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from redundancy.exceptions import InputError
from redundancy.outputs.replay import (
    KIND_SPHERE,
    ReplayData,
    subsample_indices,
    take_samples,
    validate_replay_data,
)

#: Most frames written; longer runs are subsampled evenly (first and last kept).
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
    fps: int = 30,
    *,
    max_frames: int = MAX_FRAMES,
    dpi: int = 80,
) -> Path:
    """Render ``data`` to an animation file, one frame per (subsampled) sample.

    Args:
        path: ``.gif`` (always works, Pillow) or ``.mp4`` (needs ``ffmpeg`` on PATH).
        data: the run (metres, seconds), as for :func:`redundancy.outputs.replay.write_replay`.
        fps: frames per second of the file. With more than ``max_frames`` samples the run is
            subsampled evenly, so the file then plays faster than real time.
        max_frames: cap on the number of frames.
        dpi: resolution; the figure is 6.4 x 4.8 inches (512 x 384 pixels at 80 dpi).

    Returns:
        The path written.

    Raises:
        InputError: bad ``data``, unsupported suffix, or ``.mp4`` without ffmpeg.
    """
    out = Path(path)
    suffix = out.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise InputError(f"video format {suffix or '(none)'!r} not supported: use .gif or .mp4")
    if suffix == ".mp4" and not FFMpegWriter.isAvailable():
        raise InputError("writing .mp4 needs ffmpeg on PATH: install ffmpeg or use a .gif path")
    if not (isinstance(fps, int | float) and fps > 0):
        raise InputError(f"fps must be > 0, got {fps!r}")
    d = validate_replay_data(data)
    d = take_samples(d, subsample_indices(d.t.shape[0], max_frames))

    fig = Figure(figsize=(6.4, 4.8), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.93)
    centre, half = _bounds(d)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1), zoom=0.88)
    ax.view_init(elev=25, azim=-55)  # roughly the replay page's default camera
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")

    # Body radius -> line width in points; the axes span ~2*half metres over ~0.55 of the width.
    pts_per_m = 0.55 * 6.4 * 72.0 / (2.0 * half)

    ax.plot(*d.ee_desired.T, color=_DESIRED, lw=1.2, label="desired")
    (trail,) = ax.plot([], [], [], color=_ACTUAL, lw=1.2, label="actual")
    (skeleton,) = ax.plot([], [], [], color="#555555", lw=0.8, marker=".", ms=3)
    arm_lines = []
    for b in d.bodies:
        width = max(2.0 * b[8] * pts_per_m, 1.0)
        if int(b[1]) == KIND_SPHERE:
            (ln,) = ax.plot([], [], [], color=_ARM, ls="none", marker="o", ms=width)
        else:
            cap = "round" if int(b[1]) == 1 else "butt"
            (ln,) = ax.plot([], [], [], color=_ARM, lw=width, solid_capstyle=cap)
        arm_lines.append(ln)
    obstacles = Line3DCollection([], colors=_OBSTACLE, linewidths=0.9)
    soi = Line3DCollection([], colors=_SOI, linewidths=0.6, alpha=0.35)
    ax.add_collection3d(obstacles, autolim=False)
    ax.add_collection3d(soi, autolim=False)
    finite_d = d.critical[..., 6][np.isfinite(d.critical[..., 6])]
    d_ref = max(float(np.abs(finite_d).max()) if finite_d.size else 0.0, 1e-9)
    cmap = colormaps["RdYlGn"]
    crit_lines = [
        ax.plot([], [], [], lw=1.5, marker="o", ms=3)[0] for _ in range(d.critical.shape[1])
    ]
    ax.legend(loc="upper right", fontsize=7)
    title = fig.suptitle("", fontsize=10)

    writer = (
        PillowWriter(fps=fps)
        if suffix == ".gif"
        else FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    with writer.saving(fig, str(out), dpi):
        for i in range(d.t.shape[0]):
            fr = d.frames[i]
            skeleton.set_data_3d(*fr[:, :3, 3].T)
            for b, ln in zip(d.bodies, arm_lines, strict=True):
                m = fr[int(b[0])]
                p = np.stack([m[:3, :3] @ b[2:5], m[:3, :3] @ b[5:8]]) + m[:3, 3]
                if int(b[1]) == KIND_SPHERE:
                    p = p[:1]
                ln.set_data_3d(*p.T)
            trail.set_data_3d(*d.ee_actual[: i + 1].T)
            obstacles.set_segments([s for row in d.obstacles[i] for s in _primitive_segments(row)])
            soi.set_segments([s for row in d.obstacle_soi[i] for s in _primitive_segments(row)])
            for c, ln in zip(d.critical[i], crit_lines, strict=True):
                if np.all(np.isfinite(c)):
                    ln.set_data_3d(*np.stack([c[0:3], c[3:6]]).T)
                    ln.set_color(cmap(min(max(c[6] / d_ref, 0.0), 1.0)))
                    ln.set_visible(True)
                else:
                    ln.set_visible(False)
            label = f"{d.title}   " if d.title else ""
            title.set_text(f"{label}t = {d.t[i]:.3f} s")
            writer.grab_frame()
    return out
