"""``redundancy reproduce``: the book's Figures 3.12-3.17 on the REDIESTRO stand-in, with a
summary that puts the book's claim and number beside ours.

Each figure is a set of scenario files (``scenarios/``) plus the panels the book draws. The
book's numbers come from the real REDIESTRO (Table A-1, not available); ours from the
stand-in arm (docs/rediestro.md), so the claims are compared qualitatively and the numbers
side by side. Units: position errors are shown in the unit the book plots them in.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np

from .compiled import layout as L
from .outputs.log import run_summary, write_log
from .outputs.plots import plot_series
from .scenario import load_scenario


def scenario_dir() -> Path:
    """The directory of the shipped scenario files."""
    return Path(str(resources.files("redundancy") / "data" / "scenarios"))


class _Runs:
    """Runs each scenario once and keeps the result."""

    def __init__(self, progress: bool):
        self.cache: dict[str, tuple] = {}
        self.progress = progress

    def __call__(self, name: str):
        if name not in self.cache:
            sc = load_scenario(scenario_dir() / f"{name}.toml")
            self.cache[name] = (sc, sc.run(progress=self.progress))
        return self.cache[name]


def _row(fig, claim, book, ours, holds, units=""):
    return {
        "figure": fig,
        "claim": claim,
        "book": book,
        "ours": ours,
        "holds": holds,
        "units": units,
    }


def fig_3_12(runs, out: Path):
    sa, ra = runs("fig3_12ab")
    sc, rc = runs("fig3_12cd")
    a, c = ra.columns, rc.columns
    files = [
        plot_series(
            a["t"],
            [a["epx"], a["epy"], a["epz"]],
            "position error (m)",
            "Fig. 3.12(a): position error, position sub-task only",
            out / "fig3_12a.png",
            labels=["x", "y", "z"],
        ),
        plot_series(
            a["t"],
            [a["eox"], a["eoy"], a["eoz"]],
            "orientation error (rad)",
            "Fig. 3.12(b): orientation error (not tracked)",
            out / "fig3_12b.png",
            labels=["x", "y", "z"],
        ),
        plot_series(
            c["t"],
            [c["epx"] * 1e3, c["epy"] * 1e3, c["epz"] * 1e3],
            "position error (mm)",
            "Fig. 3.12(c): position error (not tracked)",
            out / "fig3_12c.png",
            labels=["x", "y", "z"],
        ),
        plot_series(
            c["t"],
            [c["eox"], c["eoy"], c["eoz"]],
            "orientation error (rad)",
            "Fig. 3.12(d): orientation error, orientation sub-task only",
            out / "fig3_12d.png",
            labels=["x", "y", "z"],
        ),
    ]
    ep_a, eo_a = a["ep_norm"].max(), a["eo_norm"].max()
    ep_c, eo_c = c["ep_norm"].max(), c["eo_norm"].max()
    rows = [
        _row(
            "3.12(a)",
            "position sub-task alone tracks position within a few mm",
            "within about +-6e-3 m",
            f"max ‖e_P‖ = {ep_a:.2e} m",
            bool(ep_a < 1e-2),
            "m",
        ),
        _row(
            "3.12(b)",
            "orientation is not tracked when W_O = 0",
            "orientation error -0.6..0.8 rad",
            f"max ‖e_O‖ = {eo_a:.2f} rad",
            bool(eo_a > 0.1),
            "rad",
        ),
        _row(
            "3.12(c)",
            "position is not tracked when W_P = 0",
            "up to about 450 mm",
            f"max ‖e_P‖ = {ep_c * 1e3:.0f} mm",
            bool(ep_c > 0.05),
            "mm",
        ),
        _row(
            "3.12(d)",
            "orientation sub-task alone tracks orientation",
            "within about +-5e-4 rad",
            f"max ‖e_O‖ = {eo_c:.2e} rad",
            bool(eo_c < 0.1 * eo_a),
            "rad",
        ),
    ]
    return files, rows


def fig_3_13(runs, out: Path):
    files, rows = [], []
    res = {}
    for tag, name, wv in (("abc", "fig3_13abc", 1), ("def", "fig3_13def", 20)):
        _, r = runs(name)
        c = r.columns
        res[wv] = c
        p = [f"fig3_13{x}.png" for x in tag]
        files += [
            plot_series(
                c["t"],
                [c["epx"] * 1e3, c["epy"] * 1e3, c["epz"] * 1e3],
                "position error (mm)",
                f"Fig. 3.13({tag[0]}): position error, W_v = {wv} I",
                out / p[0],
                labels=["x", "y", "z"],
            ),
            plot_series(
                c["t"],
                [c["eox"], c["eoy"], c["eoz"]],
                "orientation error (rad)",
                f"Fig. 3.13({tag[1]}): orientation error, W_v = {wv} I",
                out / p[1],
                labels=["x", "y", "z"],
            ),
            plot_series(
                c["t"],
                [c["cond"]],
                "condition number",
                f"Fig. 3.13({tag[2]}): condition number of [J_P; J_O], W_v = {wv} I",
                out / p[2],
            ),
        ]
    c1, c20 = res[1], res[20]
    rows += [
        _row(
            "3.13(c,f)",
            "damping W_v = 20 I keeps the arm better conditioned than W_v = I",
            "max cond 403 (W_v = I) vs <= 105 (W_v = 20 I)",
            f"max cond {c1['cond'].max():.1f} vs {c20['cond'].max():.1f} (SI units)",
            bool(c20["cond"].max() < c1["cond"].max()),
            "-",
        ),
        _row(
            "3.13(a,d)",
            "larger damping: smaller maximum position error",
            "much smaller maximum errors with W_v = 20 I",
            f"max ‖e_P‖ {c1['ep_norm'].max() * 1e3:.2f} mm vs {c20['ep_norm'].max() * 1e3:.2f} mm",
            bool(c20["ep_norm"].max() < c1["ep_norm"].max()),
            "mm",
        ),
        _row(
            "3.13(e)",
            "but larger damping leaves error at the end of the trajectory",
            "considerable error at the end with W_v = 20 I",
            f"final ‖e_O‖ {c1['eo_norm'][-1]:.3f} rad vs {c20['eo_norm'][-1]:.3f} rad",
            bool(c20["eo_norm"][-1] > c1["eo_norm"][-1]),
            "rad",
        ),
    ]
    return files, rows


def fig_3_14(runs, out: Path):
    _, rf = runs("fig3_13def")
    _, rv = runs("fig3_14_variable")
    _, rg = runs("fig3_14_gerschgorin")
    f, v, g = rf.columns, rv.columns, rg.columns
    lab = ["fixed W_v = 20 I", "variable W_v (SVD)", "variable W_v (Gerschgorin)"]
    files = [
        plot_series(
            f["t"],
            [f["eo_norm"], v["eo_norm"], g["eo_norm"]],
            "‖e_O‖ (rad)",
            "Fig. 3.14(a): orientation error, fixed vs time-varying W_v",
            out / "fig3_14a.png",
            labels=lab,
        ),
        plot_series(
            f["t"],
            [f["ep_norm"] * 1e3, v["ep_norm"] * 1e3, g["ep_norm"] * 1e3],
            "‖e_P‖ (mm)",
            "Fig. 3.14(b): position error",
            out / "fig3_14b.png",
            labels=lab,
        ),
        plot_series(
            f["t"],
            [f["wv"], v["wv"], g["wv"]],
            "W_v (diagonal)",
            "Fig. 3.14(c): damping used",
            out / "fig3_14c.png",
            labels=lab,
        ),
    ]
    rows = [
        _row(
            "3.14",
            "time-varying W_v performs better than fixed W_v",
            "better tracking with the time-varying W_v",
            f"max ‖e_O‖ {f['eo_norm'].max():.3f} (fixed) vs {v['eo_norm'].max():.3f} rad "
            f"(variable); final ‖e_P‖ {f['ep_norm'][-1] * 1e3:.3f} vs "
            f"{v['ep_norm'][-1] * 1e3:.3f} mm",
            bool(v["eo_norm"].max() < f["eo_norm"].max()),
            "rad",
        ),
        _row(
            "3.14",
            "time-varying W_v: small far from singularity, grows near one",
            "W_v ~ 1 / sigma_min",
            f"W_v from {v['wv'].min():.2f} to {v['wv'].max():.2f}",
            bool(v["wv"].max() > 2 * v["wv"].min()),
            "-",
        ),
        _row(
            "3.14 (variant)",
            "Gerschgorin bound as a cheap sigma_min",
            "suggested for real time",
            f"bound min {np.nanmin(g['sigma_min']):.3f} vs true min "
            f"{np.nanmin(v['sigma_min']):.3f}:"
            f" on this arm the bound is vacuous and W_v stays at its maximum",
            None,
            "-",
        ),
    ]
    return files, rows


def fig_3_15(runs, out: Path):
    s0, r0 = runs("fig3_15_nojla")
    s1, r1 = runs("fig3_15_jla")
    a, b = r0.columns, r1.columns
    lim = np.degrees(s1.controller.prm[L.P_SCALARS + L.B_JLO * s1.robot.n + 3])  # q4_min
    files = [
        plot_series(
            a["t"],
            [np.degrees(a["q4"]), np.degrees(b["q4"])],
            "q4 (deg)",
            "Fig. 3.15(a): joint 4 without and with JLA",
            out / "fig3_15a.png",
            labels=["without JLA", "with JLA"],
            hlines=[(lim, "q4_min")],
        ),
        plot_series(
            b["t"],
            [b["ep_norm"] * 1e3],
            "‖e_P‖ (mm)",
            "Fig. 3.15(b): position error with JLA",
            out / "fig3_15b.png",
        ),
        plot_series(
            b["t"],
            [b["eo_norm"]],
            "‖e_O‖ (rad)",
            "Fig. 3.15(c): orientation error with JLA",
            out / "fig3_15c.png",
        ),
    ]
    q4a, q4b = np.degrees(a["q4"].min()), np.degrees(b["q4"].min())
    rows = [
        _row(
            "3.15",
            "without JLA q4 goes below the limit",
            "q4 reaches a minimum of 67 deg",
            f"q4 min {q4a:.1f} deg",
            bool(q4a < lim),
            "deg",
        ),
        _row(
            "3.15",
            "with JLA q4 stays above its limit",
            "q4 >= 80 deg (limit 80 deg)",
            f"q4 min {q4b:.1f} deg (limit {lim:.0f} deg)",
            bool(q4b >= lim - 1e-9),
            "deg",
        ),
        _row(
            "3.15",
            "tracking errors converge to small values with JLA",
            "small except a short transition",
            f"final ‖e_P‖ {b['ep_norm'][-1] * 1e3:.2f} mm, final ‖e_O‖ {b['eo_norm'][-1]:.3f} rad",
            bool(b["ep_norm"][-1] < 5e-3),
            "mm",
        ),
    ]
    return files, rows


def fig_3_17(runs, out: Path):
    names = [
        ("fig3_17_w1e-2", "W_c = 1e-2"),
        ("fig3_17_w1e-4", "W_c = 1e-4"),
        ("fig3_17_w1e-5", "W_c = 1e-5"),
        ("moca_smooth", "smooth W_c (ours)"),
    ]
    cols = [runs(n)[1].columns for n, _ in names]
    sc = runs(names[0][0])[0]
    ob = sc.controller.obstacle_task.obstacles[0]
    r_obj, r_soi = ob.row[7], ob.soi_row[7]
    labels = [lab for _, lab in names]
    t = cols[0]["t"]
    # the book's "critical distance": from the object's centre to the arm's surface
    files = [
        plot_series(
            t,
            [(c["dmin_obstacle"] + r_obj) * 1e3 for c in cols],
            "critical distance (mm)",
            "Fig. 3.17(a): moving obstacle, critical distance",
            out / "fig3_17a.png",
            labels=labels,
            hlines=[(r_obj * 1e3, "object boundary"), (r_soi * 1e3, "SOI")],
        ),
        plot_series(
            t,
            [c["qd_norm"] for c in cols],
            "‖q_dot‖ (rad/s)",
            "Fig. 3.17(b): 2-norm of the joint velocities",
            out / "fig3_17b.png",
            labels=labels,
        ),
    ]
    d = [c["dmin_obstacle"].min() for c in cols]
    pulse = [c["qd_norm"].max() for c in cols]
    rows = [
        _row(
            "3.17",
            "the smallest weight lets the object collide with the arm",
            "W_c = 1e-5: collision",
            f"min distance {d[2] * 1e3:.1f} mm",
            bool(d[2] < 0),
            "mm",
        ),
        _row(
            "3.17",
            "the two larger weights avoid it",
            "W_c = 1e-2, 1e-4: no collision",
            f"min distance {d[0] * 1e3:.1f} mm, {d[1] * 1e3:.1f} mm",
            bool(min(d[:2]) > 0),
            "mm",
        ),
        _row(
            "3.17",
            "the largest weight costs a sharp pulse in joint velocity",
            "sharp pulse with W_c = 1e-2 (max about 0.45 rad/s on the plot)",
            f"max ‖q_dot‖ {pulse[0]:.2f} vs {pulse[1]:.2f} vs {pulse[2]:.2f} rad/s",
            bool(pulse[0] > pulse[1] > pulse[2]),
            "rad/s",
        ),
        _row(
            "3.17 (ours)",
            "a weight scheduled with depth avoids it with a smaller pulse",
            "-",
            f"min distance {d[3] * 1e3:.1f} mm, max ‖q_dot‖ {pulse[3]:.2f} rad/s",
            bool(d[3] > 0 and pulse[3] < pulse[0]),
            "mm",
        ),
    ]
    return files, rows


def fig_avoidance(runs, out: Path):
    """Stationary obstacle (SOCA) and self collision (SCA): the same construction."""
    so, sn = runs("soca_off")[1].columns, runs("soca_on")[1].columns
    co, cn = runs("sca_off")[1].columns, runs("sca_on")[1].columns
    files = [
        plot_series(
            so["t"],
            [so["dmin_obstacle"] * 1e3, sn["dmin_obstacle"] * 1e3],
            "distance to obstacle (mm)",
            "Stationary obstacle: arm-obstacle distance",
            out / "soca.png",
            labels=["without avoidance", "with avoidance"],
            hlines=[(0.0, "contact")],
        ),
        plot_series(
            co["t"],
            [co["dmin_self"] * 1e3, cn["dmin_self"] * 1e3],
            "smallest self distance (mm)",
            "Self collision: smallest distance",
            out / "sca.png",
            labels=["without SCA", "with SCA"],
            hlines=[(0.0, "contact")],
        ),
    ]
    rows = [
        _row(
            "SOCA",
            "a standing obstacle in the way is hit without avoidance, missed with it",
            "Sec. 3.3.3 (no figure in the seed)",
            f"min distance {so['dmin_obstacle'].min() * 1e3:.1f} mm without, "
            f"{sn['dmin_obstacle'].min() * 1e3:.1f} mm with",
            bool(so["dmin_obstacle"].min() < 0 < sn["dmin_obstacle"].min()),
            "mm",
        ),
        _row(
            "SCA",
            "driving the arm into itself: contact without SCA, clear with it",
            "Sec. 3.3.3 (no figure in the seed)",
            f"min self distance {co['dmin_self'].min() * 1e3:.1f} mm without, "
            f"{cn['dmin_self'].min() * 1e3:.1f} mm with",
            bool(co["dmin_self"].min() < 0 < cn["dmin_self"].min()),
            "mm",
        ),
    ]
    return files, rows


def fig_panda(runs, out: Path):
    """The same experiments on the Franka Panda (modified DH)."""
    tr = runs("panda_track")[1].columns
    j0, j1 = runs("panda_jla_off")[1].columns, runs("panda_jla_on")[1].columns
    m0, m1 = runs("panda_moca_w10")[1].columns, runs("panda_moca_w1e4")[1].columns
    s0, s1 = runs("panda_sca_off")[1].columns, runs("panda_sca_on")[1].columns
    lim = np.radians(-10.0)
    files = [
        plot_series(
            tr["t"],
            [tr["ep_norm"] * 1e3],
            "‖e_P‖ (mm)",
            "Panda: position error",
            out / "panda_track.png",
        ),
        plot_series(
            j0["t"],
            [np.degrees(j0["q2"]), np.degrees(j1["q2"])],
            "q2 (deg)",
            "Panda: joint 2 without and with JLA",
            out / "panda_jla.png",
            labels=["without JLA", "with JLA"],
            hlines=[(-10.0, "q2_max")],
        ),
    ]
    rows = [
        _row(
            "Panda 3.13",
            "pose tracking",
            "-",
            f"max ‖e_P‖ {tr['ep_norm'].max() * 1e3:.2f} mm, "
            f"max ‖e_O‖ {tr['eo_norm'].max():.3f} rad",
            bool(tr["ep_norm"].max() < 5e-3),
            "mm",
        ),
        _row(
            "Panda 3.15",
            "JLA keeps q2 below -10 deg",
            "-",
            f"q2 max {np.degrees(j0['q2'].max()):.1f} deg without, "
            f"{np.degrees(j1['q2'].max()):.1f} deg with",
            bool(j0["q2"].max() > lim >= j1["q2"].max()),
            "deg",
        ),
        _row(
            "Panda 3.17",
            "moving obstacle: small weight collides, large avoids",
            "-",
            f"min distance {m0['dmin_obstacle'].min() * 1e3:.1f} mm (W_c = 10), "
            f"{m1['dmin_obstacle'].min() * 1e3:.1f} mm (W_c = 1e4)",
            bool(m0["dmin_obstacle"].min() < 0 < m1["dmin_obstacle"].min()),
            "mm",
        ),
        _row(
            "Panda SCA",
            "self collision avoided",
            "-",
            f"min self distance {s0['dmin_self'].min() * 1e3:.1f} mm without, "
            f"{s1['dmin_self'].min() * 1e3:.1f} mm with",
            bool(s0["dmin_self"].min() < 0 < s1["dmin_self"].min()),
            "mm",
        ),
    ]
    return files, rows


FIGURES = {
    "3.12": fig_3_12,
    "3.13": fig_3_13,
    "3.14": fig_3_14,
    "3.15": fig_3_15,
    "3.17": fig_3_17,
    "avoidance": fig_avoidance,
    "panda": fig_panda,
}


def _markdown(rows) -> str:
    out = [
        "# The book's figures reproduced on the REDIESTRO stand-in",
        "",
        "Book numbers: Patel & Shadpey, Sec. 3.3, on the real REDIESTRO. Ours: the stand-in "
        "arm of docs/rediestro.md, SI units unless stated; each figure's weights are in the "
        "units its scenario file states (Figures 3.12: metres; 3.13-3.17: millimetres, as "
        "READING.md infers), converted to SI by W[SI] = 1e6 W[mm].",
        "",
        "| figure | claim | book | ours | holds |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        h = {True: "yes", False: "**no**", None: "n/a"}[r["holds"]]
        out.append(f"| {r['figure']} | {r['claim']} | {r['book']} | {r['ours']} | {h} |")
    return "\n".join(out) + "\n"


def reproduce(out_dir, only=None, progress: bool = False) -> dict:
    """Run the figures (all, or the ids in ``only``) into ``out_dir``; write summary.md/json."""
    from .exceptions import InputError

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    keys = list(FIGURES) if not only else only
    for k in keys:
        if k not in FIGURES:
            raise InputError(f"--only: unknown figure {k!r}; choose from {list(FIGURES)}")
    runs = _Runs(progress)
    files, rows = [], []
    for k in keys:
        f, r = FIGURES[k](runs, out)
        files += f
        rows += r
    runs_dir = out / "runs"
    runs_dir.mkdir(exist_ok=True)
    summaries = {}
    for name, (sc, res) in runs.cache.items():
        write_log(res, runs_dir / f"{name}.csv")
        summaries[name] = run_summary(res, sc)
    (out / "summary.md").write_text(_markdown(rows))
    report = {"rows": rows, "runs": summaries, "files": [p.name for p in files]}
    (out / "summary.json").write_text(json.dumps(report, indent=2, default=lambda x: None))
    return report
