"""``redundancy reproduce``: the book's Figures 3.12-3.17 on the REDIESTRO stand-in, with a
summary that checks each of the book's claims against our runs.

Each figure is a set of scenario files (``scenarios/``) plus the panels the book draws. The
book's numbers come from the real REDIESTRO (its Table A-1 is not available); ours from the
stand-in arm (docs/rediestro.md). Every claim row lists *checks*: each names the quantities
it compares (run, log columns, reduction), so that the verdict can be recomputed from the
logs in ``runs/*.csv`` (tests/test_claims.py does). A check is either an order between two
of our quantities (the book's "smaller", "larger", "collides") or a magnitude: ours against
the book's number, which holds when the ratio ours/book lies within a factor
:data:`FACTOR` (3, see docs/rediestro.md, "How the claims are checked"). The verdict is
"holds" when every check passes, "does not hold" when none does, "partly" otherwise; the
row says why a check fails. Position errors are shown in the unit the book plots them in.
"""

from __future__ import annotations

import json
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np

from .compiled import layout as L
from .outputs.log import run_summary, write_log
from .outputs.plots import plot_series
from .scenario import build_scenario, load_scenario

FACTOR = 3.0
"""A magnitude holds when ours / book lies in [1 / FACTOR, FACTOR]: the stand-in's link
lengths are a guess (docs/rediestro.md), so lengths, speeds and condition numbers can differ
from the real arm's by the ratio of the two arms' sizes; 3x separates "the same order" from
"a different regime"."""

VERDICTS = ("holds", "partly", "does not hold")


def scenario_dir() -> Path:
    """The directory of the shipped scenario files."""
    return Path(str(resources.files("redundancy") / "data" / "scenarios"))


def _toml(name: str) -> dict:
    return tomllib.loads((scenario_dir() / f"{name}.toml").read_text())


QP_SUFFIX = "+qp"
#: The hard limits added to a shipped run for the side-by-side figures (ours, not the book's):
#: the book's objective unchanged, under joint position and speed limits and collision
#: dampers (d_s = 10 mm, d_i = 100 mm, xi = 500 mm/s, in these files' mm units); for Fig 3.15
#: the hard joint limit is the JLA task's q4 >= 80 deg and there is no JLA task.
QP_TABLES = {
    "default": {
        "solver": {"mode": "qp"},
        "limits": {
            "joint_position": {},
            "joint_velocity": {},
            "obstacles": {"safety": 10.0, "influence": 100.0, "speed": 500.0},
        },
    },
    "fig3_15_nojla": {
        "solver": {"mode": "qp"},
        "limits": {
            "joint_position": {"lower_deg": [-170, -170, -170, 80, -170, -170, -170]},
            "joint_velocity": {},
        },
    },
}


class _Runs:
    """Runs each scenario once and keeps the result."""

    def __init__(self, progress: bool):
        self.cache: dict[str, tuple] = {}
        self.progress = progress

    def __call__(self, name: str):
        if name not in self.cache:
            if name.endswith(QP_SUFFIX):  # a shipped run, with hard limits added
                base = name[: -len(QP_SUFFIX)]
                raw = _toml(base)
                raw["name"] = name
                raw.update(QP_TABLES.get(base, QP_TABLES["default"]))
                sc = build_scenario(raw, scenario_dir(), f"{name}.toml")
            else:
                sc = load_scenario(scenario_dir() / f"{name}.toml")
            self.cache[name] = (sc, sc.run(progress=self.progress))
        return self.cache[name]

    def columns(self) -> dict:
        return {n: r.columns for n, (_, r) in self.cache.items()}


# ---------------------------------------------------------------- quantities and checks
REDUCTIONS = ("max", "min", "final", "absmax", "maxstep", "at_min_of")


def Q(run: str, *cols: str, red: str = "max", scale: float = 1.0, offset: float = 0.0,
      key: str | None = None, label: str = "") -> dict:
    """A named quantity of a run's log: ``red`` over the finite values of ``cols``, then
    ``* scale + offset``. ``absmax``: largest |x| over all ``cols``; ``maxstep``: largest
    |x[k+1] - x[k]|; ``at_min_of``: x at the step where column ``key`` is smallest."""
    assert red in REDUCTIONS, red
    return {"run": run, "cols": list(cols), "red": red, "scale": scale, "offset": offset,
            "key": key, "label": label or f"{red} {'/'.join(cols)} ({run})"}


def evaluate(q: dict, columns: dict) -> float:
    """The value of quantity ``q`` in ``columns`` (run name -> log columns)."""
    c = columns[q["run"]]
    xs = [np.asarray(c[k], float) for k in q["cols"]]
    red = q["red"]
    if red == "final":
        v = xs[0][-1]
    elif red == "maxstep":
        v = np.nanmax(np.abs(np.diff(xs[0])))
    elif red == "at_min_of":
        key = np.asarray(c[q["key"]], float)
        v = xs[0][np.nanargmin(np.where(np.isfinite(key), key, np.nan))]
    else:
        fin = np.concatenate([x[np.isfinite(x)] for x in xs])
        v = {"max": np.max, "min": np.min, "absmax": lambda a: np.max(np.abs(a))}[red](fin)
    return float(v) * q["scale"] + q["offset"]


def order(a: dict, rel: str, b, text: str, unit: str = "", disp: float = 1.0) -> dict:
    """Check ``a rel b`` (``rel`` one of < <= > >=); ``b`` a quantity or a number (SI)."""
    return {"kind": "order", "a": a, "rel": rel, "b": b, "text": text, "unit": unit,
            "disp": disp}


def magnitude(a: dict, book, text: str, unit: str = "", disp: float = 1.0) -> dict:
    """Check that ``a`` is within :data:`FACTOR` of the book's value ``book`` (SI): a number,
    or a (low, high) range (the ratio is then taken to the nearer end, 1 inside)."""
    return {"kind": "magnitude", "a": a, "book": book, "text": text, "unit": unit,
            "disp": disp}


def ratio_to(value: float, book) -> float:
    """ours / book; for a (low, high) range, to the nearer end (1 inside the range)."""
    if isinstance(book, list | tuple):
        lo, hi = book
        return 1.0 if lo <= value <= hi else value / (lo if value < lo else hi)
    return value / book


def passes(check: dict) -> bool:
    """Whether a check (with its values filled in) passes."""
    if check["kind"] == "magnitude":
        r = check["ratio"]
        return bool(1.0 / FACTOR <= r <= FACTOR)
    a, b = check["a_val"], check["b_val"]
    return bool({"<": a < b, "<=": a <= b, ">": a > b, ">=": a >= b}[check["rel"]])


def verdict_of(checks: list[dict]) -> str:
    ok = [c["ok"] for c in checks]
    return "holds" if all(ok) else ("does not hold" if not any(ok) else "partly")


def _fmt(x: float) -> str:
    a = abs(x)
    return f"{x:.2e}" if (a and (a < 1e-2 or a >= 1e4)) else f"{x:.3g}"


def _fill(check: dict, columns: dict) -> dict:
    d, u = check["disp"], check["unit"]
    check["a_val"] = evaluate(check["a"], columns)
    if check["kind"] == "order":
        b = check["b"]
        check["b_val"] = evaluate(b, columns) if isinstance(b, dict) else float(b)
        check["ok"] = passes(check)
        check["shown"] = (f"{check['text']}: {_fmt(check['a_val'] * d)} {check['rel']} "
                          f"{_fmt(check['b_val'] * d)} {u}".rstrip()
                          + (" ✓" if check["ok"] else " ✗"))
    else:
        book = check["book"]
        check["ratio"] = ratio_to(check["a_val"], book)
        check["ok"] = passes(check)
        bk = (f"{_fmt(book[0] * d)}..{_fmt(book[1] * d)}" if isinstance(book, list | tuple)
              else _fmt(book * d))
        us = f" {u}" if u else ""
        check["shown"] = (f"{check['text']}: {_fmt(check['a_val'] * d)} vs book {bk}{us}, "
                          f"ours/book {check['ratio']:.2f}"
                          + (f" (within {FACTOR:g}×) ✓" if check["ok"]
                             else f" (outside {FACTOR:g}×) ✗"))
    return check


def _row(fig, claim, book, checks, why="", units=""):
    """A claim row; its checks are evaluated in :func:`reproduce` once every run is done."""
    return {"figure": fig, "claim": claim, "book": book, "checks": checks, "why": why,
            "units": units}


MM = {"unit": "mm", "disp": 1e3}
DEG = 180.0 / np.pi


# ---------------------------------------------------------------- the figures
def _lag_bound(name: str) -> tuple[float, float]:
    """Steady-state lag of the orientation task on ANY 7-joint arm, for the mean desired rate:
    the damped solution passes the fraction (W σ²) / (W σ² + w) of the reference rate along
    each singular direction, and σ_max² <= trace(J_O J_O^T) = 7 (unit joint axes), so at least
    f = w / (7 W + w) is lost; the loop e' = f ω - (1 - f) K e then settles at
    e = f ω / ((1 - f) K). Returns (bound, K)."""
    t = _toml(name)
    w_o = float(t["tasks"]["orientation"]["weight"])
    k = float(t["tasks"]["orientation"]["gain"])
    w_v = float(t["damping"]["value"])
    # the book's rotation: 146 deg in 2 s (the path's own angle is computed by path.py)
    omega = np.radians(145.6) / 2.0
    f = w_v / (7.0 * w_o + w_v)
    return f * omega / ((1.0 - f) * k), k


def fig_3_12(runs, out: Path):
    sa, ra = runs("fig3_12ab")
    sc, rc = runs("fig3_12cd")
    a, c = ra.columns, rc.columns
    xyz = ["x", "y", "z"]
    files = [
        plot_series(a["t"], [a["epx"], a["epy"], a["epz"]], "position error (m)",
                    "Fig. 3.12(a): position error, position sub-task only",
                    out / "fig3_12a.png", labels=xyz),
        plot_series(a["t"], [a["eox"], a["eoy"], a["eoz"]], "orientation error (rad)",
                    "Fig. 3.12(b): orientation error (not tracked)", out / "fig3_12b.png",
                    labels=xyz),
        plot_series(c["t"], [c["epx"] * 1e3, c["epy"] * 1e3, c["epz"] * 1e3],
                    "position error (mm)", "Fig. 3.12(c): position error (not tracked)",
                    out / "fig3_12c.png", labels=xyz),
        plot_series(c["t"], [c["eox"], c["eoy"], c["eoz"]], "orientation error (rad)",
                    "Fig. 3.12(d): orientation error, orientation sub-task only",
                    out / "fig3_12d.png", labels=xyz),
    ]
    EP, EO = ("epx", "epy", "epz"), ("eox", "eoy", "eoz")
    bound, k_o = _lag_bound("fig3_12cd")
    rows = [
        _row("3.12(a)", "the position sub-task alone tracks position within a few mm",
             "components within about ±6e-3 m",
             [order(Q("fig3_12ab", "ep_norm"), "<", Q("fig3_12cd", "ep_norm"),
                    "max ‖e_P‖ tracked (a) < untracked (c)", **MM),
              magnitude(Q("fig3_12ab", *EP, red="absmax"), 6e-3, "max |e_P component|",
                        "m")]),
        _row("3.12(b)", "orientation is not tracked when W_O = 0",
             "components -0.6..0.8 rad",
             [order(Q("fig3_12ab", "eo_norm"), ">", Q("fig3_12cd", "eo_norm"),
                    "max ‖e_O‖ untracked (b) > tracked (d)", "rad"),
              magnitude(Q("fig3_12ab", *EO, red="absmax"), 0.8, "max |e_O component|",
                        "rad")]),
        _row("3.12(c)", "position is not tracked when W_P = 0", "components up to about 450 mm",
             [order(Q("fig3_12cd", "ep_norm"), ">", Q("fig3_12ab", "ep_norm"),
                    "max ‖e_P‖ untracked (c) > tracked (a)", **MM),
              magnitude(Q("fig3_12cd", *EP, red="absmax"), 0.45, "max |e_P component|",
                        **MM)],
             why="The drift of the untracked position comes from the arm's geometry (how "
                 "far the tool point sits from the joints that turn it); the stand-in's "
                 "equal 0.25 m links are a guess (docs/rediestro.md)."),
        _row("3.12(d)", "the orientation sub-task alone tracks orientation",
             "components within about ±5e-4 rad",
             [order(Q("fig3_12cd", "eo_norm"), "<", Q("fig3_12ab", "eo_norm", scale=0.1),
                    "max ‖e_O‖ tracked (d) < 0.1 × untracked (b)", "rad"),
              magnitude(Q("fig3_12cd", *EO, red="absmax"), 5e-4, "max |e_O component|",
                        "rad")],
             why=f"A gain the book does not give: with W_O = 10 I, W_v = I and our "
                 f"K_pO = {k_o:g} 1/s the damping alone leaves a lag of at least "
                 f"{bound:.1e} rad on any 7-joint arm (‖J_O‖_F² = 7), above the book's "
                 f"√3 × 5e-4. K_pO = 150 1/s would bring ours to 9e-4 rad, but one gain "
                 f"that high for position too takes Fig. 3.12(a) more than 20× under the "
                 f"book's ±6e-3 m: the two panels imply different gains, so every book run "
                 f"keeps "
                 f"K = 10 1/s (docs/rediestro.md)."),
    ]
    return files, rows


def fig_3_13(runs, out: Path):
    files = []
    for tag, name, wv in (("abc", "fig3_13abc", "I"), ("def", "fig3_13def", "20 I")):
        _, r = runs(name)
        c = r.columns
        p = [f"fig3_13{x}.png" for x in tag]
        files += [
            plot_series(c["t"], [c["epx"] * 1e3, c["epy"] * 1e3, c["epz"] * 1e3],
                        "position error (mm)",
                        f"Fig. 3.13({tag[0]}): position error, W_v = {wv}", out / p[0],
                        labels=["x", "y", "z"]),
            plot_series(c["t"], [c["eox"], c["eoy"], c["eoz"]], "orientation error (rad)",
                        f"Fig. 3.13({tag[1]}): orientation error, W_v = {wv}", out / p[1],
                        labels=["x", "y", "z"]),
            plot_series(c["t"], [c["cond"]], "condition number",
                        f"Fig. 3.13({tag[2]}): condition number of [J_P; J_O], W_v = {wv}",
                        out / p[2]),
        ]
    A, D = "fig3_13abc", "fig3_13def"
    rows = [
        _row("3.13(c,f)", "damping W_v = 20 I keeps the arm better conditioned than W_v = I",
             "max cond 403 (W_v = I), at most 105 (W_v = 20 I)",
             [order(Q(D, "cond"), "<", Q(A, "cond"), "max cond, 20 I < I"),
              order(Q(D, "cond"), "<=", 105.0, "max cond (20 I) <= 105"),
              magnitude(Q(A, "cond"), 403.0, "max cond (W_v = I)")],
             why="Arm geometry: our stand-in's path passes further from a singular "
                 "configuration than the real REDIESTRO's. Not the units: with J_P in m, mm "
                 "or divided by L the peaks are 63 / 23, 16 144 / 5 414, 77 / 26 against the "
                 "book's 403 / 105 (docs/rediestro.md); no weight or gain moves the singular "
                 "set.", units="-"),
        _row("3.13(a,d)", "W_v = 20 I: both maximum errors much smaller than with W_v = I",
             "much smaller maximum errors with W_v = 20 I",
             [order(Q(D, "ep_norm"), "<", Q(A, "ep_norm", scale=0.5),
                    "max ‖e_P‖, 20 I < 0.5 × I", **MM),
              order(Q(D, "eo_norm"), "<", Q(A, "eo_norm", scale=0.5),
                    "max ‖e_O‖, 20 I < 0.5 × I", "rad")],
             why="W_v = 20 I outweighs W_O = 10 I (J_O is dimensionless, its singular "
                 "values squared sum to 7), while the position task in mm weighs 1e6 times "
                 "more: the damping takes its share from the orientation rate, which lags "
                 "by ~0.7 rad. No orientation gain K_pO from 10 to 100 1/s reverses the "
                 "order (docs/rediestro.md).", units="mm, rad"),
        _row("3.13(a,b,d)", "error magnitudes",
             "a few mm and 0.1-0.2 rad (W_v = I); a few tenths of a mm (W_v = 20 I)",
             [magnitude(Q(A, "ep_norm"), (1e-3, 9e-3), "max ‖e_P‖ (I)", **MM),
              magnitude(Q(A, "eo_norm"), (0.1, 0.2), "max ‖e_O‖ (I)", "rad"),
              magnitude(Q(D, "ep_norm"), (1e-4, 9e-4), "max ‖e_P‖ (20 I)", **MM)],
             why="'A few' read as 1 to 9.", units="mm, rad"),
        _row("3.13(e)", "but W_v = 20 I leaves a considerable error at the end",
             "considerable error at the end with W_v = 20 I",
             [order(Q(D, "eo_norm", red="final"), ">", Q(A, "eo_norm", red="final", scale=2),
                    "final ‖e_O‖, 20 I > 2 × I", "rad")],
             why="The end error is in orientation; the final position error is smaller "
                 "with 20 I (see runs/fig3_13*.csv).", units="rad"),
    ]
    return files, rows


def fig_3_14(runs, out: Path):
    _, ri = runs("fig3_13abc")
    _, rf = runs("fig3_13def")
    _, rv = runs("fig3_14_variable")
    _, rg = runs("fig3_14_gerschgorin")
    i, f, v, g = ri.columns, rf.columns, rv.columns, rg.columns
    lab = ["fixed W_v = I", "fixed W_v = 20 I", "variable W_v (SVD)",
           "variable W_v (Gerschgorin)"]
    note = ("The Gerschgorin bound is 0 at every step on this arm, so its W_v is the maximum "
            "(20 I) and its curve lies on the fixed 20 I one (markers).")
    files = [
        plot_series(f["t"], [i["eo_norm"], f["eo_norm"], v["eo_norm"], g["eo_norm"]],
                    "‖e_O‖ (rad)", "Fig. 3.14(a): orientation error, fixed vs time-varying W_v",
                    out / "fig3_14a.png", labels=lab, note=note),
        plot_series(f["t"], [i["ep_norm"] * 1e3, f["ep_norm"] * 1e3, v["ep_norm"] * 1e3,
                             g["ep_norm"] * 1e3], "‖e_P‖ (mm)", "Fig. 3.14(b): position error",
                    out / "fig3_14b.png", labels=lab, note=note),
        plot_series(f["t"], [i["wv"], f["wv"], v["wv"], g["wv"]], "W_v (diagonal)",
                    "Fig. 3.14(c): damping used", out / "fig3_14c.png", labels=lab, note=note,
                    logy=True),
    ]
    V, names = "fig3_14_variable", (("I", "fig3_13abc"), ("20 I", "fig3_13def"))
    better = []
    for tag, base in names:
        for col, red in (("ep_norm", "max"), ("eo_norm", "max"), ("ep_norm", "final"),
                         ("eo_norm", "final")):
            sym, kw = ("e_P", MM) if col == "ep_norm" else ("e_O", {"unit": "rad"})
            better.append(order(Q(V, col, red=red), "<=", Q(base, col, red=red),
                                f"{red} ‖{sym}‖ variable <= fixed {tag}", **kw))
    G = "fig3_14_gerschgorin"
    rows = [
        _row("3.14", "time-varying W_v performs better than fixed W_v (I and 20 I)",
             "better tracking with the time-varying W_v", better,
             why="No W_v wins all eight: W_v = 20 I holds the position within 0.7 mm by "
                 "letting the orientation lag (0.7 rad). The variable W_v keeps the "
                 "orientation small throughout and both errors small at the end, but its "
                 "small damping (0.05-0.35) lets the arm cross the singular region fast, "
                 "with a 16.5 mm position excursion. Its gain c = 0.02 (the book gives only "
                 "W_v ∝ 1/σ_min) is the best of c = 0.02..2 and L = 0.1..1 m "
                 "(docs/rediestro.md).",
             units="mm, rad"),
        _row("3.14", "time-varying W_v: small far from singularity, grows near one",
             "W_v ∝ 1 / σ_min",
             [order(Q(V, "wv", red="min"), "<", 1.0, "min W_v < 1 (the smaller fixed W_v)"),
              order(Q(V, "wv"), ">=", Q(V, "wv", red="min", scale=2.0),
                    "max W_v >= 2 × min W_v"),
              order(Q(V, "wv", red="at_min_of", key="sigma_min"), ">=", Q(V, "wv"),
                    "W_v where σ_min is smallest >= max W_v")]),
        _row("3.14 (variant)", "the Gerschgorin bound as a cheap σ_min for real time",
             "suggested for real time",
             [order(Q(G, "sigma_min", red="min"), "<=", Q(V, "sigma_min", red="min"),
                    "min bound <= min σ_min (SVD run)"),
              order(Q(G, "sigma_min"), ">", 0.0, "max bound > 0 (informative)")],
             why="The bound is a true lower bound (property test) but it is 0 on every "
                 "step of this path: the Jacobian's J J^T is far from diagonally dominant, "
                 "so its W_v stays at the maximum and the run equals fixed W_v = 20 I."),
    ]
    return files, rows


def fig_3_15(runs, out: Path):
    s0, r0 = runs("fig3_15_nojla")
    s1, r1 = runs("fig3_15_jla")
    a, b = r0.columns, r1.columns
    lim = np.degrees(s1.controller.prm[L.P_SCALARS + L.B_JLO * s1.robot.n + 3])  # q4_min
    files = [
        plot_series(a["t"], [np.degrees(a["q4"]), np.degrees(b["q4"])], "q4 (deg)",
                    "Fig. 3.15(a): joint 4 without and with JLA", out / "fig3_15a.png",
                    labels=["without JLA", "with JLA"], hlines=[(lim, "q4_min")]),
        plot_series(b["t"], [b["ep_norm"] * 1e3], "‖e_P‖ (mm)",
                    "Fig. 3.15(b): position error with JLA", out / "fig3_15b.png"),
        plot_series(b["t"], [b["eo_norm"]], "‖e_O‖ (rad)",
                    "Fig. 3.15(c): orientation error with JLA", out / "fig3_15c.png"),
    ]
    N, J = "fig3_15_nojla", "fig3_15_jla"
    rows = [
        _row("3.15", "without JLA q4 goes below the limit", "q4 reaches a minimum of 67 deg",
             [order(Q(N, "q4", red="min", scale=DEG), "<", lim, "min q4 < limit", "deg"),
              magnitude(Q(N, "q4", red="min", scale=DEG), 67.0, "min q4", "deg")],
             units="deg"),
        _row("3.15", "with JLA q4 stays above its limit", f"q4 >= 80 deg (limit {lim:.0f} deg)",
             [order(Q(J, "q4", red="min", scale=DEG), ">=", lim, "min q4 >= limit", "deg")],
             units="deg"),
        _row("3.15", "tracking errors converge to small values with JLA",
             "small except a short transition",
             [order(Q(J, "ep_norm", red="final"), "<=", Q(J, "ep_norm", scale=0.25),
                    "final ‖e_P‖ <= 0.25 × its max", **MM),
              order(Q(J, "eo_norm", red="final"), "<=", Q(J, "eo_norm", scale=0.25),
                    "final ‖e_O‖ <= 0.25 × its max", "rad"),
              order(Q(J, "ep_norm", red="final"), "<=", Q(N, "ep_norm", red="final"),
                    "final ‖e_P‖ with JLA <= without", **MM),
              order(Q(J, "eo_norm", red="final"), "<=", Q(N, "eo_norm", red="final"),
                    "final ‖e_O‖ with JLA <= without", "rad")],
             units="mm, rad"),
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
        plot_series(t, [(c["dmin_obstacle"] + r_obj) * 1e3 for c in cols],
                    "critical distance (mm)", "Fig. 3.17(a): moving obstacle, critical distance",
                    out / "fig3_17a.png", labels=labels,
                    hlines=[(r_obj * 1e3, "object boundary"), (r_soi * 1e3, "SOI")]),
        plot_series(t, [c["qd_norm"] for c in cols], "‖q_dot‖ (rad/s)",
                    "Fig. 3.17(b): 2-norm of the joint velocities", out / "fig3_17b.png",
                    labels=labels),
    ]
    W2, W4, W5, SM = (n for n, _ in names)
    rows = [
        _row("3.17", "the smallest weight lets the object collide with the arm",
             "W_c = 1e-5: collision; critical distance on a 60..150 mm axis, boundary 70 mm",
             [order(Q(W5, "dmin_obstacle", red="min"), "<", 0.0, "min distance (1e-5) < 0",
                    **MM),
              magnitude(Q(W5, "dmin_obstacle", red="min", offset=r_obj), 0.060,
                        "smallest critical distance (1e-5)", **MM)], units="mm"),
        _row("3.17", "the two larger weights avoid it", "W_c = 1e-2, 1e-4: no collision",
             [order(Q(W2, "dmin_obstacle", red="min"), ">", 0.0, "min distance (1e-2) > 0",
                    **MM),
              order(Q(W4, "dmin_obstacle", red="min"), ">", 0.0, "min distance (1e-4) > 0",
                    **MM)], units="mm"),
        _row("3.17", "the largest weight costs a sharp pulse in joint velocity",
             "sharp pulse with W_c = 1e-2; ‖q_dot‖ on a 0..0.45 rad/s axis",
             [order(Q(W2, "qd_norm"), ">", Q(W4, "qd_norm"), "max ‖q_dot‖ 1e-2 > 1e-4",
                    "rad/s"),
              order(Q(W4, "qd_norm"), ">", Q(W5, "qd_norm"), "max ‖q_dot‖ 1e-4 > 1e-5",
                    "rad/s"),
              magnitude(Q(W2, "qd_norm"), 0.45, "max ‖q_dot‖ (1e-2)", "rad/s")],
             why="The book gives neither the object's speed nor its path: ours passes "
                 "the arm at 100 mm/s, starting 150 mm from it (the top of the book's "
                 "axis); at 200 mm/s the pulse is 1.4 rad/s (docs/rediestro.md).",
             units="rad/s"),
        _row("3.17 (ours)", "a weight scheduled with depth avoids it with a smaller pulse",
             "- (our design)",
             [order(Q(SM, "dmin_obstacle", red="min"), ">", 0.0, "min distance > 0", **MM),
              order(Q(SM, "qd_norm"), "<", Q(W2, "qd_norm"), "max ‖q_dot‖ smooth < 1e-2",
                    "rad/s"),
              order(Q(SM, "qd_norm", red="maxstep"), "<", Q(W2, "qd_norm", red="maxstep"),
                    "largest one-step jump of ‖q_dot‖, smooth < 1e-2", "rad/s")],
             why="Smaller, not gone: the weight reaches most of its value within a few mm "
                 "of depth, so ‖q_dot‖ still jumps at SOI entry (docs/design.md).",
             units="mm, rad/s"),
    ]
    return files, rows


def fig_avoidance(runs, out: Path):
    """Stationary obstacle (SOCA) and self collision (SCA): the same construction."""
    so, sn = runs("soca_off")[1].columns, runs("soca_on")[1].columns
    co, cn = runs("sca_off")[1].columns, runs("sca_on")[1].columns
    files = [
        plot_series(so["t"], [so["dmin_obstacle"] * 1e3, sn["dmin_obstacle"] * 1e3],
                    "distance to obstacle (mm)", "Stationary obstacle: arm-obstacle distance",
                    out / "soca.png", labels=["without avoidance", "with avoidance"],
                    hlines=[(0.0, "contact")]),
        plot_series(co["t"], [co["dmin_self"] * 1e3, cn["dmin_self"] * 1e3],
                    "smallest self distance (mm)", "Self collision: smallest distance",
                    out / "sca.png", labels=["without SCA", "with SCA"],
                    hlines=[(0.0, "contact")]),
    ]
    rows = [
        _row("SOCA", "a standing obstacle in the way is hit without avoidance, missed with it",
             "Sec. 3.3.3 (the book shows no figure)",
             [order(Q("soca_off", "dmin_obstacle", red="min"), "<", 0.0,
                    "min distance without < 0", **MM),
              order(Q("soca_on", "dmin_obstacle", red="min"), ">", 0.0,
                    "min distance with > 0", **MM)], units="mm"),
        _row("SCA", "driving the arm into itself: contact without SCA, clear with it",
             "Sec. 3.3.3 (the book shows no figure)",
             [order(Q("sca_off", "dmin_self", red="min"), "<", 0.0,
                    "min self distance without < 0", **MM),
              order(Q("sca_on", "dmin_self", red="min"), ">", 0.0,
                    "min self distance with > 0", **MM)], units="mm"),
    ]
    return files, rows


def fig_panda(runs, out: Path):
    """The same experiments on the Franka Panda (modified DH)."""
    tr = runs("panda_track")[1].columns
    j0, j1 = runs("panda_jla_off")[1].columns, runs("panda_jla_on")[1].columns
    runs("panda_moca_w10"), runs("panda_moca_w1e4"), runs("panda_sca_off"), runs("panda_sca_on")
    lim = np.radians(-10.0)
    files = [
        plot_series(tr["t"], [tr["ep_norm"] * 1e3], "‖e_P‖ (mm)", "Panda: position error",
                    out / "panda_track.png"),
        plot_series(j0["t"], [np.degrees(j0["q2"]), np.degrees(j1["q2"])], "q2 (deg)",
                    "Panda: joint 2 without and with JLA", out / "panda_jla.png",
                    labels=["without JLA", "with JLA"], hlines=[(-10.0, "q2_max")]),
    ]
    rows = [
        _row("Panda 3.13", "pose tracking within 5 mm", "- (not in the book)",
             [order(Q("panda_track", "ep_norm"), "<", 5e-3, "max ‖e_P‖ < 5 mm", **MM)],
             units="mm"),
        _row("Panda 3.15", "JLA keeps q2 below -10 deg", "- (not in the book)",
             [order(Q("panda_jla_off", "q2", scale=DEG), ">", -10.0, "max q2 without > -10",
                    "deg"),
              order(Q("panda_jla_on", "q2", scale=DEG), "<=", np.degrees(lim),
                    "max q2 with <= -10", "deg")], units="deg"),
        _row("Panda 3.17", "moving obstacle: small weight collides, large avoids",
             "- (not in the book)",
             [order(Q("panda_moca_w10", "dmin_obstacle", red="min"), "<", 0.0,
                    "min distance (W_c = 10) < 0", **MM),
              order(Q("panda_moca_w1e4", "dmin_obstacle", red="min"), ">", 0.0,
                    "min distance (W_c = 1e4) > 0", **MM)], units="mm"),
        _row("Panda SCA", "self collision avoided", "- (not in the book)",
             [order(Q("panda_sca_off", "dmin_self", red="min"), "<", 0.0,
                    "min self distance without < 0", **MM),
              order(Q("panda_sca_on", "dmin_self", red="min"), ">", 0.0,
                    "min self distance with > 0", **MM)], units="mm"),
    ]
    return files, rows


def fig_hard_limits(runs, out: Path):
    """Ours: Fig 3.17's three weights and Fig 3.15's joint limit, WDLS beside the QP mode."""
    W = ["fig3_17_w1e-2", "fig3_17_w1e-4", "fig3_17_w1e-5"]
    labels = ["W_c = 1e-2", "W_c = 1e-4", "W_c = 1e-5"]
    soft = [runs(n)[1].columns for n in W]
    hard = [runs(n + QP_SUFFIX)[1].columns for n in W]
    sc = runs(W[0])[0]
    r_obj = sc.controller.obstacle_task.obstacles[0].row[7]
    t = soft[0]["t"]
    lab2 = [f"{lb} WDLS" for lb in labels] + [f"{lb} QP" for lb in labels]
    files = [
        plot_series(t, [(c["dmin_obstacle"] + r_obj) * 1e3 for c in soft + hard],
                    "critical distance (mm)",
                    "Fig. 3.17 with and without hard limits: critical distance",
                    out / "fig3_17_qp_a.png", labels=lab2,
                    hlines=[(r_obj * 1e3, "object boundary"), (r_obj * 1e3 + 10, "d_s")]),
        plot_series(t, [c["qd_norm"] for c in soft + hard], "‖q_dot‖ (rad/s)",
                    "Fig. 3.17 with and without hard limits: ‖q_dot‖",
                    out / "fig3_17_qp_b.png", labels=lab2),
        plot_series(t, [c["ep_norm"] * 1e3 for c in soft + hard], "‖e_P‖ (mm)",
                    "Fig. 3.17 with and without hard limits: position error",
                    out / "fig3_17_qp_c.png", labels=lab2),
    ]
    n0, n1 = "fig3_15_nojla", "fig3_15_nojla" + QP_SUFFIX
    a, b = runs(n0)[1].columns, runs(n1)[1].columns
    files.append(
        plot_series(a["t"], [np.degrees(a["q4"]), np.degrees(b["q4"])], "q4 (deg)",
                    "Fig. 3.15 with a hard joint limit q4 >= 80 deg (QP, no JLA task)",
                    out / "fig3_15_qp.png", labels=["WDLS, no JLA", "QP, hard limit"],
                    hlines=[(80.0, "q4_min")])
    )
    Wq = [n + QP_SUFFIX for n in W]
    rows = [
        _row("3.17 (ours)", "with hard limits no weight lets the object reach the arm",
             "- (our design; the book's W_c = 1e-5 collides)",
             [order(Q(q, "dmin_obstacle", red="min"), ">=", 0.009, f"min distance ({lb}, QP)"
                    " >= d_s - 1 mm", **MM) for q, lb in zip(Wq, labels, strict=True)],
             units="mm"),
        _row("3.17 (ours)", "the hard limits avoid at no larger a joint-speed peak than the "
             "soft scheme needs to avoid (W_c = 1e-2, within 1 %)", "-",
             [order(Q(q, "qd_norm"), "<=", Q(W[0], "qd_norm", scale=1.01),
                    f"max ‖q_dot‖ {lb} QP <= 1.01 × 1e-2 WDLS", "rad/s")
              for q, lb in zip(Wq, labels, strict=True)],
             why="The damper lets the object come to d_s and then moves the arm with it, "
                 "where the soft task pushes from the SOI boundary on.",
             units="rad/s"),
        _row("3.15 (ours)", "a hard joint limit holds q4 without a JLA task",
             "q4 >= 80 deg (the book's JLA task)",
             [order(Q(n1, "q4", red="min", scale=DEG), ">=", 80.0 - 1e-6, "min q4 (QP)",
                    "deg"),
              order(Q(n1, "ep_norm", red="final"), "<=", Q(n1, "ep_norm", scale=0.25),
                    "final ‖e_P‖ <= 0.25 × its max", **MM)],
             units="deg, mm"),
    ]
    return files, rows


def sweep_dir() -> Path:
    """The directory of the shipped sweep files."""
    return Path(str(resources.files("redundancy") / "data" / "sweeps"))


def fig_3_17_map(runs, out: Path):
    """Fig 3.17 generalised (ours): W_c x object speed, 21 x 20 runs each, with the soft
    scheme and with hard limits, by ``redundancy sweep`` in this process; heat maps with the
    book's three weights marked, and each sweep's summary.md."""
    import argparse

    from .sweep.command import main as sweep_main

    files = []
    for name in ("fig3_17_map", "fig3_17_map_qp"):
        d = out / name
        args = argparse.Namespace(
            sweep=str(sweep_dir() / f"{name}.toml"), out=str(d), scheduler=None, workers=0,
            chunk_size=None, no_plots=False, quiet=not runs.progress,
        )  # fmt: skip
        sweep_main(args)
        files += sorted(d.glob("*.png"))
    return files, []


FIGURES = {
    "3.12": fig_3_12,
    "3.13": fig_3_13,
    "3.14": fig_3_14,
    "3.15": fig_3_15,
    "3.17": fig_3_17,
    "avoidance": fig_avoidance,
    "panda": fig_panda,
    "hard-limits": fig_hard_limits,
    "3.17-map": fig_3_17_map,
}


def headline(rows) -> dict:
    """How many rows have each verdict."""
    return {v: sum(r["verdict"] == v for r in rows) for v in VERDICTS}


def _markdown(rows) -> str:
    h = headline(rows)
    out = [
        "# The book's figures reproduced on the REDIESTRO stand-in",
        "",
        f"**{len(rows)} claims: {h['holds']} hold, {h['partly']} partly, "
        f"{h['does not hold']} do not hold.**",
        "",
        "Book numbers: Patel & Shadpey, Sec. 3.3, on the real REDIESTRO. Ours: the stand-in "
        "arm of docs/rediestro.md. Each figure's weights are in the units its scenario file "
        "states (Figure 3.12: metres; Figures 3.13-3.17: millimetres, the reading under which "
        "the book's error magnitudes come out, docs/rediestro.md), converted to SI by "
        "W[SI] = 1e6 W[mm]. A check ✓ passes, ✗ fails; a magnitude passes when ours/book "
        f"lies within {FACTOR:g}× (docs/rediestro.md, \"How the claims are checked\"). "
        "Verdict: holds (every check), partly (some), does not hold (none).",
        "",
        "| figure | claim | book | ours (checks) | verdict | why |",
        "|---|---|---|---|---|---|",
    ]
    def cell(text: str) -> str:  # a "|" inside a cell would end it
        return text.replace("|", "\\|")

    for r in rows:
        shown = "<br>".join(cell(c["shown"]) for c in r["checks"])
        v = r["verdict"] if r["verdict"] == "holds" else f"**{r['verdict']}**"
        out.append(f"| {r['figure']} | {cell(r['claim'])} | {cell(r['book'])} | {shown} | {v} | "
                   f"{cell(r['why'])} |")
    return "\n".join(out) + "\n"


def _reproduce(out_dir, only=None, progress: bool = False) -> dict:
    """Run the figures (all, or the ids in ``only``) into ``out_dir``; write summary.md/json.

    Each row of the report has ``checks`` (with values), ``verdict`` (one of
    :data:`VERDICTS`), ``holds`` (verdict == "holds") and ``why``; ``headline`` counts the
    verdicts."""
    from .exceptions import InputError

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    keys = list(FIGURES) if not only else only
    for k in keys:
        if k not in FIGURES:
            raise InputError(f"--only: unknown figure {k!r}; choose from {list(FIGURES)}")
    # thousands of steps and two 420-run sweeps: on a first run, waiting for the background
    # compile (both cores) beats stepping interpreted meanwhile (80 s against 122 s cold,
    # docs/performance.md "First run")
    from .compiled import warmup

    warmup.wait_compiled()
    runs = _Runs(progress)
    files, rows = [], []
    for k in keys:
        f, r = FIGURES[k](runs, out)
        files += f
        rows += r
    columns = runs.columns()
    for r in rows:
        r["checks"] = [_fill(c, columns) for c in r["checks"]]
        r["verdict"] = verdict_of(r["checks"])
        r["holds"] = r["verdict"] == "holds"
        r["ours"] = "; ".join(c["shown"] for c in r["checks"])
    runs_dir = out / "runs"
    runs_dir.mkdir(exist_ok=True)
    summaries = {}
    for name, (sc, res) in runs.cache.items():
        write_log(res, runs_dir / f"{name}.csv")
        summaries[name] = run_summary(res, sc)
    (out / "summary.md").write_text(_markdown(rows))
    report = {"headline": headline(rows), "factor": FACTOR, "rows": rows, "runs": summaries,
              "files": [str(p.relative_to(out)) for p in files]}
    (out / "summary.json").write_text(json.dumps(report, indent=2, default=lambda x: None))
    return report


def reproduce(out_dir, only=None, progress: bool = False) -> dict:
    """Every figure run and its claims, as :func:`_reproduce`; the book's WDLS runs that
    penetrate (on purpose: the claims measure it) warn in the summary, not once per run."""
    import warnings

    from .exceptions import LimitWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LimitWarning)
        return _reproduce(out_dir, only=only, progress=progress)
