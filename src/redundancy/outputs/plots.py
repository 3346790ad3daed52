"""Plots in the style of the book's figures (matplotlib, Agg backend, PNG files)."""

from __future__ import annotations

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


def plot_series(t, series, ylabel: str, title: str, path, *, labels=None, hlines=None) -> Path:
    """One panel: each of ``series`` against time ``t`` (s)."""
    fig, ax = plt.subplots(figsize=(5.2, 3.4))
    for k, y in enumerate(series):
        ax.plot(t, y, lw=1.4, label=None if labels is None else labels[k])
    for k, (y, lab) in enumerate(hlines or []):
        ax.axhline(y, color="k", ls=("--", ":", "-.")[k % 3], lw=1, label=lab)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    if labels or hlines:
        ax.legend(fontsize=8)
    return _save(fig, Path(path))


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
