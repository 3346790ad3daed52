"""A sweep's outputs: ``runs.parquet`` (one row per run), ``summary.md`` and PNG plots of
chosen metrics over one or two swept axes, with the book's points marked.

Swept values are in the base scenario's units; metrics are SI (m, rad, rad/s, s) in the
table and summary, and the plots draw length metrics in the base scenario's length unit, the
unit of the swept axes (mm for a ``units = "mm"`` file).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..scenario import UNITS
from .spec import METRICS, SweepSpec, base_value

UNIT = {
    "min_obstacle_distance": "m",
    "min_self_distance": "m",
    "max_ep_norm": "m",
    "final_ep_norm": "m",
    "max_eo_norm": "rad",
    "final_eo_norm": "rad",
    "max_qd_norm": "rad/s",
    "joint_limit_margin": "rad",
    "wall_time": "s",
    "penetration": "fraction of runs",
}


def write_table(table, runs: list[dict], out_dir: Path):
    """``runs.parquet``: the stored rows of this sweep's runs (rows of other sweeps that
    share the directory are left out), in run order. Returns (table, n_foreign)."""
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    if table is None:
        return None, 0
    keys = pa.array([r["key"] for r in runs])
    mine = pc.is_in(table.column("key"), value_set=keys)
    foreign = len(table) - pc.sum(mine).as_py() if len(table) else 0
    table = table.filter(mine)
    table = table.sort_by("index")
    pq.write_table(table, out_dir / "runs.parquet")
    return table, foreign


def _col(table, name) -> np.ndarray:
    return np.asarray(table.column(name).to_numpy(zero_copy_only=False))


def _aggregate(x: np.ndarray, how: str) -> float:
    x = x[np.isfinite(x)]
    if not x.size:
        return np.nan
    return float({"min": np.min, "max": np.max, "median": np.median, "mean": np.mean}[how](x))


def _book_points(spec: SweepSpec) -> dict[str, list[float]]:
    """Per swept column, the values the book uses: [report.book] or the base's own."""
    pts = {}
    for a in spec.grid + spec.random:
        vals = spec.book.get(a.column)
        if vals is None:
            v = base_value(spec, a)
            vals = [float(v)] if v is not None else []
        pts[a.column] = vals
    return pts


# the unit of a scenario field, by the names in its key (docs/scenarios.md, "Units")
_LENGTHS = {"center", "p0", "p1", "radius", "soi_margin", "position", "offset", "points",
            "amplitude", "safety", "influence", "margin", "length", "max_position_error"}
_ANGLES = {"q", "lower", "upper", "reference", "values", "buffer", "zone", "phase"}
_TIMES = {"dt", "duration", "time", "times", "t_start", "t_stop", "period"}
_PER_LENGTH = {"position", "obstacles", "self_collision"}  # tasks weighted per length²


def key_unit(tokens: list, length: str = "m") -> str | None:
    """The unit of the scenario field a sweep key names (``tokens`` from
    :func:`~redundancy.sweep.spec.parse_key`) in a file whose lengths are in ``length``:
    lengths ``length``, a velocity or speed ``length``/s (joint speeds rad/s), times s,
    angles rad (deg for ``*_deg`` keys), gains 1/s, position/obstacle/self-collision
    weights per ``length``², the other weights and W_v per rad². None when unknown."""
    names = [t for t in tokens if isinstance(t, str)]
    if not names:
        return None
    last, parent, top = names[-1], (names[-2] if len(names) > 1 else ""), names[0]
    if last.endswith("_deg"):
        return "deg"
    if parent == "joint_velocity":
        return "rad/s"
    if parent == "joint_acceleration":
        return "rad/s²"
    if parent == "joint_position":
        return "rad" if last in _ANGLES | {"margin"} else None
    if last in ("velocity", "speed"):
        return f"{length}/s"
    if last in _TIMES:
        return "s"
    if last == "weight" and top == "tasks":
        return f"per {length}²" if parent in _PER_LENGTH else "per rad²"
    if last == "gain" and top == "tasks":
        return "1/s"
    if top == "damping":
        return ({"value": "per rad²", "minimum": "per rad²", "maximum": "per rad²",
                 "length": length}).get(last)
    if last in _LENGTHS:
        return length
    if last in _ANGLES:
        return "rad"
    return None


def _label(axis, spec: SweepSpec) -> str:
    """An axis label: the swept column and its unit (in the base scenario's units)."""
    units = spec.base.get("units", "m")
    u = key_unit(axis.tokens, units)
    return f"{axis.column} ({u})" if u else f"{axis.column}  (scenario units: {units})"


def _metric_scale(m: str, spec: SweepSpec) -> tuple[float, str | None]:
    """(factor, unit) a metric is drawn in: lengths in the base scenario's length unit (the
    swept axes'), everything else as stored (SI)."""
    unit = UNIT.get(m)
    if unit == "m":
        length = spec.base.get("units", "m")
        return 1.0 / UNITS[length], length
    return 1.0, unit


def _metric_label(m: str, unit: str | None = None) -> str:
    unit = unit or UNIT.get(m)
    return f"{m} ({unit})" if unit else m


def plot(table, spec: SweepSpec, out_dir: Path) -> list[str]:
    """Heat maps (two scalar grid axes) or line plots (one) of the chosen metrics."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.patheffects as pe
    import matplotlib.pyplot as plt

    # the zero-distance contour: white, outlined in black so that it shows on light cells
    # and in the legend
    outline = [pe.withStroke(linewidth=3.5, foreground="k")]

    def numeric(vals):
        return all(isinstance(v, int | float) and not isinstance(v, bool) for v in vals)

    by_key = {a.key: a for a in spec.grid}
    axes = [by_key[k] for k in spec.plot_axes if numeric(by_key[k].values)]
    if table is None or not len(table):
        return []
    if not axes:
        scatter = [a for a in spec.random if a.dist != "choice" or numeric(a.bounds)]
        return _scatter(table, spec, scatter[0], out_dir, plt) if scatter else []
    ok = _col(table, "status") == "ok"
    book = _book_points(spec)
    files = []
    for m in spec.metrics:
        how = METRICS[m]
        scale, unit = _metric_scale(m, spec)
        z_all = _col(table, m).astype(float) * scale
        fig, ax = plt.subplots(figsize=(7, 5))
        if len(axes) == 2:
            ax_x, ax_y = axes
            xs, ys = sorted(set(ax_x.values)), sorted(set(ax_y.values))
            cx, cy = _col(table, ax_x.column), _col(table, ax_y.column)
            Z = np.full((len(ys), len(xs)), np.nan)
            for i, y in enumerate(ys):
                for j, x in enumerate(xs):
                    sel = ok & (cx == x) & (cy == y)
                    Z[i, j] = _aggregate(z_all[sel], how)
            ex, ey = _edges(xs, ax_x.log), _edges(ys, ax_y.log)
            mesh = ax.pcolormesh(ex, ey, Z, shading="flat")
            fig.colorbar(mesh, ax=ax, label=f"{_metric_label(m, unit)}, {how} per cell")
            if m.endswith("distance") and np.nanmin(Z) < 0 < np.nanmax(Z):
                # distance 0: the arm touches (negative: penetration depth)
                ax.contour(xs, ys, Z, levels=[0.0], colors="w", linewidths=1.5,
                           path_effects=outline)
                ax.plot([], [], color="w", lw=1.5, path_effects=outline,
                        label=f"{m} = 0 {unit}: contact (below 0: penetration)")
            bx = [x for x in book[ax_x.column] if min(xs) <= x <= max(xs)]
            by = [y for y in book[ax_y.column] if min(ys) <= y <= max(ys)]
            pts = [(x, y) for x in bx for y in by]
            if pts:
                px, py = zip(*pts, strict=True)
                ax.plot(px, py, "*", ms=14, mfc="w", mec="k", label="book")
            if ax.get_legend_handles_labels()[0]:  # under the map: it hides no cell
                ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2,
                          fontsize=8, facecolor="0.8", framealpha=1.0)
            ax.set_ylabel(_label(ax_y, spec))
            if ax_y.log:
                ax.set_yscale("log")
            ax.set_xlim(ex[0], ex[-1])  # whole edge cells (the contour would crop them)
            ax.set_ylim(ey[0], ey[-1])
        else:
            (ax_x,) = axes
            xs = sorted(set(ax_x.values))
            cx = _col(table, ax_x.column)
            ys = [_aggregate(z_all[ok & (cx == x)], how) for x in xs]
            ax.plot(xs, ys, "o-", label=f"{how} over runs")
            bx = [x for x in book[ax_x.column] if min(xs) <= x <= max(xs)]
            for x in bx:
                ax.axvline(x, color="k", ls=":", lw=1)
            if bx:
                ax.plot([], [], "k:", label="book")
            ax.set_ylabel(_metric_label(m, unit))
            ax.grid(True, alpha=0.3)
            ax.legend()
        ax.set_xlabel(_label(ax_x, spec))
        if ax_x.log:
            ax.set_xscale("log")
        ax.set_title(f"{spec.title}: {m}", fontsize=10)
        fig.tight_layout()
        name = f"{m}.png"
        fig.savefig(out_dir / name, dpi=110)
        plt.close(fig)
        files.append(name)
    return files


def _scatter(table, spec: SweepSpec, axis, out_dir: Path, plt) -> list[str]:
    """Random samples without a grid: each metric against the first random axis."""
    ok = _col(table, "status") == "ok"
    x = _col(table, axis.column).astype(float)
    files = []
    for m in spec.metrics:
        fig, ax = plt.subplots(figsize=(7, 5))
        scale, unit = _metric_scale(m, spec)
        ax.plot(x[ok], _col(table, m).astype(float)[ok] * scale, ".", alpha=0.6)
        for b in _book_points(spec).get(axis.column, []):
            ax.axvline(b, color="k", ls=":", lw=1)
        ax.set_xlabel(_label(axis, spec))
        ax.set_ylabel(_metric_label(m, unit))
        if axis.log:
            ax.set_xscale("log")
        ax.grid(True, alpha=0.3)
        ax.set_title(f"{spec.title}: {m}", fontsize=10)
        fig.tight_layout()
        fig.savefig(out_dir / f"{m}.png", dpi=110)
        plt.close(fig)
        files.append(f"{m}.png")
    return files


def _edges(vals: list[float], log: bool) -> np.ndarray:
    v = np.log10(vals) if log else np.asarray(vals, float)
    if len(v) == 1:
        e = np.array([v[0] - 0.5, v[0] + 0.5])
    else:
        mid = (v[1:] + v[:-1]) / 2
        e = np.r_[v[0] - (mid[0] - v[0]), mid, v[-1] + (v[-1] - mid[-1])]
    return 10**e if log else e


def _cell(s: str) -> str:
    """Text safe inside a Markdown table cell (a '|' would end the cell)."""
    return s.replace("|", "\\|").replace("\n", " ")


def _fmt(v) -> str:
    if isinstance(v, float):
        return "—" if not np.isfinite(v) else f"{v:.4g}"
    return str(v)


def summary(table, spec: SweepSpec, out_dir: Path, info: dict, plots: list[str]) -> Path:
    """``summary.md``: counts, the axes, metric ranges, the book's points, failures."""
    lines = [f"# Sweep {spec.name}", "", spec.title, ""]
    lines += [
        f"- base scenario: `{spec.base_path.resolve()}` (units: {spec.base.get('units', 'm')})",
        f"- command: `{info.get('command', '')}`",
        f"- date (UTC): {info.get('date', '')}; executor: {info.get('executor', '')}",
        f"- runs planned: {info['planned']}, run now: {info['ran']}, "
        f"skipped (already finished): {info['skipped']}, lost: {info['lost']}",
        f"- wall time of this invocation: {info.get('wall', 0.0):.1f} s ("
        + ", ".join(f"{k} {v:.1f} s" for k, v in info.get("phases_s", {}).items())
        + f"); runs per chunk: {info.get('chunk_size', 0)}",
        "",
    ]
    n = len(table) if table is not None else 0
    if n:
        status = _col(table, "status")
        ok = status == "ok"
        completed = _col(table, "completed").astype(bool)
        pen = _col(table, "penetration").astype(bool)
        lines += [
            f"Rows: {n} — ok {int(ok.sum())}, failed {int((~ok).sum())}, "
            f"stopped early {int((ok & ~completed).sum())}, penetrated {int((ok & pen).sum())}.",
            "",
            "## Axes (values in the base scenario's units)",
            "",
            "| column | kind | values | book / base |",
            "|---|---|---|---|",
        ]
        book = _book_points(spec)
        for a in spec.grid:
            vals = a.values
            rng = (
                f"{len(vals)}: {_fmt(vals[0])} … {_fmt(vals[-1])}"
                if len(vals) > 1
                else _fmt(vals[0])
            )
            lines.append(f"| `{_cell(a.column)}` | grid | {rng} | {book.get(a.column)} |")
        for a in spec.random:
            lines.append(f"| `{_cell(a.column)}` | {a.dist} | {a.bounds} | {book.get(a.column)} |")
        if spec.scenes is not None:
            s = spec.scenes
            vel = f"speed {s.speed} aimed at the arm" if s.speed else "velocity box"
            lines.append(f"| `obstacles[{s.obstacle}]` start, velocity | scene | {vel} | |")
        lines += [
            "",
            f"samples per grid point: {spec.samples}, repeats: {spec.repeats}, seed: {spec.seed}",
            "",
            "## Metrics over the ok runs (SI units)",
            "",
            "| metric | min | median | mean | max |",
            "|---|---|---|---|---|",
        ]
        for m in METRICS:
            x = _col(table, m).astype(float)[ok]
            x = x[np.isfinite(x)]
            if x.size:
                lines.append(
                    f"| {_metric_label(m)} | {x.min():.4g} | {np.median(x):.4g} | {x.mean():.4g} "
                    f"| {x.max():.4g} |"
                )
        lines += _book_rows(table, spec, book, ok)
        if (~ok).any():
            lines += [
                "",
                "## Failed runs (first 10)",
                "",
                "| index | key | error |",
                "|---|---|---|",
            ]
            idx, keys, err = _col(table, "index"), _col(table, "key"), _col(table, "error")
            for i in np.flatnonzero(~ok)[:10]:
                lines.append(f"| {idx[i]} | {keys[i]} | {_cell(str(err[i])[:160])} |")
    if plots:
        lines += ["", "## Plots", ""] + [f"![{p}]({p})" for p in plots]
    path = out_dir / "summary.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def _book_rows(table, spec, book, ok) -> list[str]:
    """Metrics at the grid points the book uses (exact grid values only)."""
    axes = [a for a in spec.grid if book.get(a.column)]
    if not axes or len(axes) != len(spec.grid):
        return []
    import itertools

    combos = list(itertools.product(*[book[a.column] for a in axes]))
    cols = {a.column: _col(table, a.column) for a in axes}
    out = [
        "",
        "## At the book's points",
        "",
        "| "
        + " | ".join(f"`{_cell(a.column)}`" for a in axes)
        + " | runs | "
        + " | ".join(spec.metrics)
        + " |",
        "|" + "---|" * (len(axes) + 1 + len(spec.metrics)),
    ]
    found = False
    for combo in combos:
        sel = ok.copy()
        for a, v in zip(axes, combo, strict=True):
            sel &= np.isclose(cols[a.column].astype(float), v, rtol=1e-9, atol=0)
        if not sel.any():
            continue
        found = True
        vals = [
            _fmt(_aggregate(_col(table, m).astype(float)[sel], METRICS[m])) for m in spec.metrics
        ]
        out.append(
            "| "
            + " | ".join(_fmt(v) for v in combo)
            + f" | {int(sel.sum())} | "
            + " | ".join(vals)
            + " |"
        )
    return out if found else []
