"""Plots in the style of the book's figures (matplotlib, Agg backend, PNG files)."""

from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _coincides(a, b) -> bool:
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        return False
    scale = max(np.nanmax(np.abs(np.where(np.isfinite(b), b, np.nan)), initial=0.0), 1e-12)
    return bool(np.allclose(a, b, rtol=0.0, atol=1e-3 * scale, equal_nan=True))


#: Two lines closer than this fraction of the y axis's span are drawn on top of each other
#: (about 2.5 px of a panel's 250: more than a 1.4 pt line is wide at 110 dpi).
NEAR = 0.01
#: A line that lies under later lines over this fraction of its points is "hidden". The
#: solid curves on it then get a gapped style and markers, the most covering first, until
#: solid curves cover less than this of it; a horizontal reference line on it (drawn on
#: top, dashed or dotted) gives it markers. So each line can be seen and told apart.
HIDDEN = 0.5
#: A horizontal line counts among those hiding a curve when it covers this fraction of it.
SHARE = 0.1
#: A solid curve that gapped curves cover over this fraction of it is drawn wider, so that
#: it shows beside their dashes.
WIDEN = 0.8
GAPPED = ("--", "-.", (0, (1, 1.5)), (0, (6, 2, 1, 2, 1, 2)), (0, (3, 1.5)))
MARKERS = "os^vD<>"


def _on_axis(values, logy: bool) -> np.ndarray:
    """``values`` as the y axis spaces them (log10 on a log axis; NaN where undrawable)."""
    v = np.asarray(values, float)
    if not logy:
        return v
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(v > 0, np.log10(np.where(v > 0, v, 1.0)), np.nan)


def _separate(ax, series, lines, levels, logy: bool) -> None:
    """Restyle the curves of ``lines`` (drawn in order, ``levels``' horizontal lines on top)
    where one lies on another (within :data:`NEAR` of the axis): a curve that later lines
    hide (:data:`HIDDEN`) keeps its solid line, the solid curves over it get dashes or dots
    and markers at staggered points, and it gets markers when a horizontal line lies on it.
    Styles only: the data are untouched."""
    lo, hi = ax.get_ylim()
    y0, y1 = _on_axis([lo, hi], logy)
    tol = NEAR * abs(y1 - y0)
    ys = [_on_axis(y, logy) for y in series]
    levs = [float(v) for v in _on_axis(levels, logy)] if levels else []

    def near(a, b):
        with np.errstate(invalid="ignore"):
            return np.isfinite(a) & (np.abs(a - b) <= tol)

    gapped: set[int] = set()
    marked: set[int] = set()
    under: set[int] = set()
    for j, yj in enumerate(ys):
        m = int(np.isfinite(yj).sum())
        if not m:
            continue
        over = {k: near(yj, ys[k]) for k in range(j + 1, len(ys)) if ys[k].shape == yj.shape}
        on_levels = np.zeros(yj.shape, bool)
        for lev in levs:
            on_levels |= near(yj, lev)
        covered = on_levels.copy()
        for c in over.values():
            covered |= c
        if covered.sum() < HIDDEN * m:
            continue
        if on_levels.sum() >= SHARE * m:
            marked.add(j)
        for k in sorted(over, key=lambda k: -int(over[k].sum())):
            solid = np.zeros(yj.shape, bool)
            for i in over.keys() - gapped:
                solid |= over[i]
            if solid.sum() < HIDDEN * m:
                break
            gapped.add(k)
        dashed = np.zeros(yj.shape, bool)
        for k in gapped & over.keys():
            dashed |= over[k]
        if dashed.sum() >= WIDEN * m:
            under.add(j)
    marked |= gapped
    n = max((len(y) for y in ys), default=1)
    step = max(n // 12, 1)
    dashes = sorted(gapped)
    for j in under - gapped:
        lines[j].set_linewidth(2.2)
    for rank, k in enumerate(sorted(marked)):
        line = lines[k]
        if k in gapped:
            line.set_linestyle(GAPPED[dashes.index(k) % len(GAPPED)])
            line.set_linewidth(1.3)
        line.set_marker(MARKERS[rank % len(MARKERS)])
        line.set_markevery(((rank * step) // len(marked), step))
        line.set_markersize(5)
        line.set_markerfacecolor("none")


def series_figure(t, series, ylabel: str, title: str, *, labels=None, hlines=None,
                  note: str | None = None, logy: bool = False):
    """The figure :func:`plot_series` saves (a matplotlib ``Figure``; the caller closes it).

    Curves are solid in the colour cycle's order and the horizontal ``hlines`` black
    (dashed, dotted, dash-dotted), drawn over them. Where curves lie on each other or on a
    horizontal line (within :data:`NEAR` of the axis), :func:`_separate` gives them line
    styles and markers, so that every legend entry stays visible; a curve that equals an
    earlier one (within 0.1 % of its range) is also labelled "(on <earlier>)". With more
    than three legend entries, or a ``note``, the legend goes under the axes (it then hides
    no curve) and ``note`` under it; ``logy`` draws a log y axis."""
    entries = (len(labels) if labels else 0) + len(hlines or [])
    below = entries > 3 or bool(note)
    rows = (entries + 1) // 2 if below else 0
    note_lines = textwrap.wrap(note, 95) if note else []
    extra = 0.22 * rows + 0.14 * len(note_lines) + (0.1 if below else 0)
    fig, (ax, lax) = plt.subplots(2, 1, figsize=(5.6, 3.4 + extra), layout="constrained",
                                  height_ratios=[3.4, max(extra, 1e-3)])
    lax.axis("off")
    lines = []
    for k, y in enumerate(series):
        lab = None if labels is None else labels[k]
        same = [j for j in range(k) if _coincides(y, series[j])]
        if same and lab is not None:
            lab = f"{lab} (on {labels[same[0]]})"
        lines += ax.plot(t, y, lw=1.4, label=lab, zorder=2.0)
    for k, (y, lab) in enumerate(hlines or []):
        ax.axhline(y, color="k", ls=("--", ":", "-.")[k % 3], lw=1, label=lab, zorder=2.5)
    if logy:
        ax.set_yscale("log")
    _separate(ax, series, lines, [y for y, _ in hlines or []], logy)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    if entries and below:
        h, lab = ax.get_legend_handles_labels()
        lax.legend(h, lab, loc="upper center", ncol=2, fontsize=7.5, frameon=False,
                   borderaxespad=0.0)
    elif entries:
        ax.legend(fontsize=8)
    if note_lines:
        lax.text(0.5, 0.0, "\n".join(note_lines), fontsize=6.5, ha="center", va="bottom",
                 transform=lax.transAxes)
    return fig


def plot_series(t, series, ylabel: str, title: str, path, *, labels=None, hlines=None,
                note: str | None = None, logy: bool = False) -> Path:
    """One panel: each of ``series`` against time ``t`` (s), saved to ``path`` (PNG);
    the figure is :func:`series_figure`'s."""
    fig = series_figure(t, series, ylabel, title, labels=labels, hlines=hlines, note=note,
                        logy=logy)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_run(result, out_dir, *, length_unit: str = "m", prefix: str = "") -> list[Path]:
    """Position error, orientation error, condition number, joint angles and (when the run
    has obstacles or self pairs) distances and |q_dot|. Position errors are drawn in
    ``length_unit`` (``"m"`` or ``"mm"``) to match the book's figure."""
    out = Path(out_dir)
    c = result.columns
    t = c["t"]
    s = 1000.0 if length_unit == "mm" else 1.0
    files = [
        plot_series(
            t,
            [c["epx"] * s, c["epy"] * s, c["epz"] * s],
            f"position error ({length_unit})",
            "Position error",
            out / f"{prefix}position_error.png",
            labels=["x", "y", "z"],
        ),
        plot_series(
            t,
            [c["eox"], c["eoy"], c["eoz"]],
            "orientation error (rad)",
            "Orientation error",
            out / f"{prefix}orientation_error.png",
            labels=["x", "y", "z"],
        ),
        plot_series(
            t,
            [c["cond"]],
            "condition number",
            "Condition number of [J_P; J_O]",
            out / f"{prefix}condition.png",
        ),
    ]
    n = sum(1 for k in c if k.startswith("q") and k[1:].isdigit())
    files.append(
        plot_series(
            t,
            [np.degrees(c[f"q{i + 1}"]) for i in range(n)],
            "joint angle (deg)",
            "Joint angles",
            out / f"{prefix}joints.png",
            labels=[f"q{i + 1}" for i in range(n)],
        )
    )
    if np.any(np.isfinite(c["dmin_obstacle"])) or np.any(np.isfinite(c["dmin_self"])):
        ser, lab = [], []
        for name in ("dmin_obstacle", "dmin_self"):
            if np.any(np.isfinite(c[name])):
                ser.append(np.where(np.isfinite(c[name]), c[name], np.nan) * s)
                lab.append(name)
        files.append(
            plot_series(
                t,
                ser,
                f"distance ({length_unit})",
                "Minimum distances",
                out / f"{prefix}distances.png",
                labels=lab,
                hlines=[(0.0, "contact")],
            )
        )
        files.append(
            plot_series(
                t,
                [c["qd_norm"]],
                "|q_dot| (rad/s)",
                "Joint-velocity norm",
                out / f"{prefix}qd_norm.png",
            )
        )
    return files
