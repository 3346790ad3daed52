"""The figures as drawn (matplotlib Figure objects, Agg, no pixels): every legend entry of
``redundancy reproduce``'s panels can be seen where curves lie on each other or on a
reference line, and the sweep maps carry the axes' units (a speed in mm/s, the colour bar
in the axes' length unit) and say what their white contour is.

Figures are caught at ``plt.close`` (both ``plot_series`` and the sweep report close each
figure they save), so these tests read what the saved PNGs show.
"""

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pyarrow as pa  # noqa: E402
import pytest  # noqa: E402
from matplotlib.contour import ContourSet  # noqa: E402

from redundancy.outputs.plots import plot_series  # noqa: E402

NEAR = 0.01  # two lines closer than 1 % of the y axis's span are drawn on top of each other
HIDDEN = 0.5  # a line under another over half of its extent needs telling apart


@pytest.fixture
def drawn(monkeypatch):
    """The figures closed while the test runs (kept open, and closed at its end)."""
    figs, close = [], plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: figs.append(fig))
    yield figs
    for f in figs:
        close(f)


# ------------------------------------------------------------------ curves told apart
def _data_axes(fig):
    return [ax for ax in fig.axes if _labelled(ax)]


def _labelled(ax):
    return [ln for ln in ax.get_lines() if not ln.get_label().startswith("_")]


def _gapped(line) -> bool:
    return line.get_linestyle() not in ("-", "solid")


def _marked(line) -> bool:
    return line.get_marker() not in (None, "None", "none", "", " ")


def _legend_labels(fig) -> set[str]:
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend()] + list(fig.legends)
    return {t.get_text() for leg in legends for t in leg.get_texts()}


def _sampled(line, grid, f):
    """``line``'s y (through ``f``, the axis's spacing) at the x values of ``grid``."""
    y = np.asarray(line.get_ydata(), float)
    if len(y) <= 2 and np.all(y == y[0]):  # a horizontal line across the axes
        return np.full(grid.shape, f(y[0]))
    x = np.asarray(line.get_xdata(), float)
    return np.interp(grid, x, f(y), left=np.nan, right=np.nan)


def hidden_lines(fig) -> list[str]:
    """What keeps a legend entry from being seen: for each pair of labelled lines where the
    one drawn later lies within NEAR of the earlier over HIDDEN of the earlier's extent,
    the later must leave gaps (not solid), the two must differ in (line style, marker), and
    one of them must carry markers, so that which curve is there can be read off without
    colour (a colour under another line does not show). Also: a labelled line missing from
    the legend. Returns the problems (empty: every entry visible)."""
    problems = []
    for ax in _data_axes(fig):
        lines = _labelled(ax)
        order = sorted(range(len(lines)), key=lambda i: (lines[i].get_zorder(), i))
        lines = [lines[i] for i in order]
        log = ax.get_yscale() == "log"
        f = (lambda v: np.log10(np.where(np.asarray(v, float) > 0, v, np.nan))) if log \
            else (lambda v: np.asarray(v, float))
        lo, hi = f(ax.get_ylim())
        tol = NEAR * abs(hi - lo)
        curves = [ln for ln in lines if len(ln.get_xdata()) > 2]
        x0 = min(np.nanmin(np.asarray(c.get_xdata(), float)) for c in curves)
        x1 = max(np.nanmax(np.asarray(c.get_xdata(), float)) for c in curves)
        grid = np.linspace(x0, x1, 801)

        ys = [_sampled(ln, grid, f) for ln in lines]
        for a in range(len(lines)):
            fin = np.isfinite(ys[a])
            if not fin.any():
                continue
            for b in range(a + 1, len(lines)):
                with np.errstate(invalid="ignore"):
                    on = np.mean(np.abs(ys[a][fin] - ys[b][fin]) <= tol)
                if on < HIDDEN:
                    continue
                A, B = lines[a], lines[b]
                what = f"{B.get_label()!r} lies on {A.get_label()!r} ({on:.0%})"
                if not _gapped(B):
                    problems.append(f"{what}, drawn solid over it")
                if (A.get_linestyle(), A.get_marker()) == (B.get_linestyle(), B.get_marker()):
                    problems.append(f"{what}, in the same line style and marker")
                if not (_marked(A) or _marked(B)):
                    problems.append(f"{what}, neither with markers")
        missing = {ln.get_label() for ln in lines} - _legend_labels(fig)
        problems += [f"{m!r} not in the legend" for m in sorted(missing)]
    return problems


T = np.linspace(0.0, 4.0, 401)
BUMP = 0.035 * np.clip(np.sin(np.pi * (T - 0.5) / 3.5), 0.0, None)  # Fig 3.17's e_P shape


def test_near_equal_curves_are_told_apart(tmp_path, drawn):
    """fig3_17_qp_c's case: W_c = 1e-2 with and without hard limits differ by up to 3 % of
    their peak (more than the 0.1 % that the "(on ...)" label needs) yet lie on each
    other; a third curve elsewhere stays solid."""
    series = [BUMP, BUMP * (1.0 + 0.03 * np.sin(3 * T)), 0.4 * BUMP]
    plot_series(T, series, "‖e_P‖ (mm)", "near-equal", tmp_path / "a.png",
                labels=["1e-2 WDLS", "1e-2 QP", "1e-5"])
    (fig,) = drawn
    assert hidden_lines(fig) == []
    (ax,) = _data_axes(fig)
    lines = _labelled(ax)
    for ln, y in zip(lines, series, strict=True):  # styles only: the data as given
        assert np.array_equal(ln.get_ydata(), y)
    assert not _gapped(lines[2]) and not _marked(lines[2])  # apart from the others: plain


def test_a_curve_on_a_reference_line_has_markers(tmp_path, drawn):
    """fig3_17a's case: the W_c = 1e-2 critical distance stays on the SOI line."""
    soi = 100.0
    on_soi = np.where(T < 0.5, 150.0 - 100.0 * T, soi - 0.4 * np.sin(T))
    away = np.where(T < 0.5, 150.0 - 100.0 * T, 100.0 - 12.0 * (T - 0.5))
    plot_series(T, [on_soi, away], "critical distance (mm)", "on a line", tmp_path / "b.png",
                labels=["W_c = 1e-2", "W_c = 1e-4"],
                hlines=[(70.0, "object boundary"), (soi, "SOI")])
    (fig,) = drawn
    assert hidden_lines(fig) == []
    (ax,) = _data_axes(fig)
    assert _marked(_labelled(ax)[0])


def test_the_check_sees_a_hidden_curve(drawn):
    """The checker itself: two equal solid curves are a problem, a dashed one with markers
    on top of a solid one is not."""
    fig, ax = plt.subplots()
    ax.plot(T, BUMP, label="a")
    ax.plot(T, BUMP, label="b")
    ax.legend()
    assert len(hidden_lines(fig)) == 3
    ax.get_lines()[1].set_linestyle("--")
    ax.get_lines()[1].set_marker("o")
    assert hidden_lines(fig) == []
    plt.close(fig)


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    """Every panel ``redundancy reproduce`` draws (the sweep maps aside): the report and,
    per figure in drawing order, what :func:`hidden_lines` finds in it."""
    from redundancy import reproduce as R

    only = [k for k in R.FIGURES if k != "3.17-map"]
    out = tmp_path_factory.mktemp("figures")
    found, close = [], plt.close

    def check_and_close(fig=None):
        found.append(hidden_lines(fig))
        close(fig)

    mp = pytest.MonkeyPatch()
    mp.setattr(plt, "close", check_and_close)
    try:
        report = R.reproduce(out, only=only)
    finally:
        mp.undo()
    return report, found


def test_every_reproduced_figure_shows_every_legend_entry(reproduced):
    report, found = reproduced
    assert len(found) == len(report["files"]) >= 26
    problems = {path: p for path, p in zip(report["files"], found, strict=True) if p}
    assert not problems, "\n".join(f"{k}: {m}" for k, v in problems.items() for m in v)


# ------------------------------------------------------------------ the sweep maps
SWEEP = """
name = "units"
base = "fig3_17_w1e-2"
[grid]
"tasks.obstacles.weight" = [1e-5, 1e-4, 1e-3, 1e-2]
"obstacles[0].motion.velocity" = { values = [100.0, 400.0, 700.0], set = "magnitude" }
[report]
metrics = ["min_obstacle_distance", "max_qd_norm"]
"""


def _map(tmp_path, drawn):
    """A W_c x speed map of made-up rows (m, rad/s): penetration at the small weights."""
    from redundancy.sweep.report import plot
    from redundancy.sweep.spec import parse_sweep

    (tmp_path / "units.toml").write_text(SWEEP)
    spec = parse_sweep(tmp_path / "units.toml")
    ws, vs = spec.grid[0].values, spec.grid[1].values
    rows = [(w, v) for w in ws for v in vs]
    dist = [0.02 * math.log10(w / 1e-4) - 1e-5 * v for w, v in rows]  # m
    table = pa.table({
        "key": [f"k{i}" for i in range(len(rows))], "index": list(range(len(rows))),
        "status": ["ok"] * len(rows),
        spec.grid[0].column: [w for w, _ in rows], spec.grid[1].column: [v for _, v in rows],
        "min_obstacle_distance": dist, "max_qd_norm": [0.1 + 1e-4 * v for _, v in rows],
    })  # fmt: skip
    names = plot(table, spec, tmp_path)
    assert len(drawn) == len(names) == 2
    return dict(zip(names, drawn, strict=True)), np.array(dist)


def _main_and_bar(fig):
    bar = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    return [ax for ax in fig.axes if ax not in bar][0], bar[0]


def test_sweep_map_axes_carry_their_units(tmp_path, drawn):
    figs, _ = _map(tmp_path, drawn)
    ax, _ = _main_and_bar(figs["min_obstacle_distance.png"])
    assert ax.get_ylabel().startswith("|obstacles[0].motion.velocity|")
    assert "mm/s" in ax.get_ylabel() and "scenario units" not in ax.get_ylabel()
    assert "per mm²" in ax.get_xlabel()


def test_sweep_map_colour_bar_is_in_the_axes_length_unit(tmp_path, drawn):
    figs, dist = _map(tmp_path, drawn)
    ax, bar = _main_and_bar(figs["min_obstacle_distance.png"])
    assert "(mm)" in bar.get_ylabel() and "(m)" not in bar.get_ylabel()
    (mesh,) = [c for c in ax.collections if hasattr(c, "get_array") and not
               isinstance(c, ContourSet)]
    z = np.asarray(mesh.get_array(), float)
    assert np.isclose(np.nanmin(z), dist.min() * 1e3) and np.isclose(np.nanmax(z),
                                                                      dist.max() * 1e3)
    # a rate keeps its own unit and values
    ax, bar = _main_and_bar(figs["max_qd_norm.png"])
    assert "(rad/s)" in bar.get_ylabel()
    (mesh,) = ax.collections
    assert np.isclose(np.nanmax(np.asarray(mesh.get_array(), float)), 0.1 + 1e-4 * 700.0)


def test_sweep_map_contour_says_what_it_is(tmp_path, drawn):
    figs, _ = _map(tmp_path, drawn)
    ax, _ = _main_and_bar(figs["min_obstacle_distance.png"])
    (cs,) = [c for c in ax.collections if isinstance(c, ContourSet)]
    assert list(cs.levels) == [0.0]
    leg = ax.get_legend()
    assert leg is not None
    texts = [t.get_text() for t in leg.get_texts()]
    entry = [i for i, t in enumerate(texts) if "contact" in t]
    assert len(entry) == 1 and "0 mm" in texts[entry[0]], texts
    handle = leg.legend_handles[entry[0]]
    assert matplotlib.colors.same_color(handle.get_color(), cs.get_edgecolor()[0])


@pytest.mark.parametrize("key, length, unit", [
    ("obstacles[0].motion.velocity", "mm", "mm/s"),
    ("obstacles[0].motion.velocity[1]", "m", "m/s"),
    ("limits.obstacles.speed", "mm", "mm/s"),
    ("limits.joint_velocity.velocity", "mm", "rad/s"),
    ("obstacles[0].radius", "mm", "mm"),
    ("obstacles[0].center[2]", "m", "m"),
    ("tasks.obstacles.weight", "mm", "per mm²"),
    ("tasks.orientation.weight", "mm", "per rad²"),
    ("tasks.position.gain", "mm", "1/s"),
    ("limits.joint_position.margin", "mm", "rad"),
    ("tasks.self_collision.margin", "mm", "mm"),
    ("dt", "mm", "s"),
    ("initial.q_deg", "mm", "deg"),
])  # fmt: skip
def test_a_swept_field_unit_follows_from_its_key(key, length, unit):
    from redundancy.sweep.report import key_unit
    from redundancy.sweep.spec import parse_key

    assert key_unit(parse_key(key, "test"), length) == unit
