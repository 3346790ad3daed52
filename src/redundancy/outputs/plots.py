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


def plot_series(t, series, ylabel: str, title: str, path, *, labels=None, hlines=None,
                note: str | None = None, logy: bool = False) -> Path:
    """One panel: each of ``series`` against time ``t`` (s).

    A curve that lies on an earlier one (within 0.1 % of its range) is drawn dashed with
    sparse markers and labelled "(on <earlier>)", so that every legend entry stays visible.
    With more than three legend entries, or a ``note``, the legend goes under the axes (it
    then hides no curve) and ``note`` under it; ``logy`` draws a log y axis."""
    entries = (len(labels) if labels else 0) + len(hlines or [])
    below = entries > 3 or bool(note)
    rows = (entries + 1) // 2 if below else 0
    note_lines = textwrap.wrap(note, 95) if note else []
    extra = 0.22 * rows + 0.14 * len(note_lines) + (0.1 if below else 0)
    fig, (ax, lax) = plt.subplots(2, 1, figsize=(5.6, 3.4 + extra), layout="constrained",
                                  height_ratios=[3.4, max(extra, 1e-3)])
    lax.axis("off")
    n = len(t)
    markers = "ods^v<>"
    for k, y in enumerate(series):
        lab = None if labels is None else labels[k]
        same = [j for j in range(k) if _coincides(y, series[j])]
        if same:
            if lab is not None:
                lab = f"{lab} (on {labels[same[0]]})"
            ax.plot(t, y, lw=1.2, ls="--", marker=markers[k % len(markers)],
                    markevery=(k * max(n // 40, 1), max(n // 12, 1)), ms=5, mfc="none",
                    label=lab)
        else:
            ax.plot(t, y, lw=1.4, label=lab)
    for k, (y, lab) in enumerate(hlines or []):
        ax.axhline(y, color="k", ls=("--", ":", "-.")[k % 3], lw=1, label=lab)
    if logy:
        ax.set_yscale("log")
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
