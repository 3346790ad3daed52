"""The book's qualitative claims (Sec. 3.3, Figures 3.12-3.15) on the REDIESTRO stand-in
(the full claims table, recomputed from the logs: tests/test_claims.py)."""

import numpy as np
import pytest

import redundancy as rd
from redundancy.reproduce import reproduce


def test_fig_3_12_position_only_tracks_position_not_orientation(runs):
    c = runs("fig3_12ab")
    assert c["ep_norm"].max() < 0.01  # a few mm
    assert c["eo_norm"].max() > 0.3  # the 146 deg rotation is not followed


def test_fig_3_12_orientation_only_is_the_converse(runs):
    c = runs("fig3_12cd")
    assert c["eo_norm"].max() < 0.05
    assert c["ep_norm"].max() > 0.1


def test_fig_3_13_more_damping_better_conditioning(runs):
    assert runs("fig3_13def")["cond"].max() < runs("fig3_13abc")["cond"].max()


def test_fig_3_14_variable_damping_beats_fixed_on_orientation(runs):
    fixed, var = runs("fig3_13def"), runs("fig3_14_variable")
    assert var["eo_norm"].max() < fixed["eo_norm"].max()
    assert var["wv"].max() > var["wv"].min()  # it does vary


def test_fig_3_15_jla_keeps_q4_above_its_limit(runs):
    lim = np.radians(80)
    assert runs("fig3_15_nojla")["q4"].min() < lim - np.radians(5)
    with_jla = runs("fig3_15_jla")
    assert with_jla["q4"].min() >= lim
    assert with_jla["ep_norm"][-1] < 2e-3


def test_cond_column_is_the_condition_number_of_the_jacobian(runs):
    c = runs("fig3_13abc")
    robot = rd.robots.rediestro()
    k = 120
    q = np.array([c[f"q{i}"][k] for i in range(1, 8)])
    s = np.linalg.svd(robot.jacobian(q), compute_uv=False)
    assert np.isclose(c["cond"][k], s[0] / s[-1], rtol=1e-9)


def test_reproduce_writes_figures_and_summary(tmp_path):
    report = reproduce(tmp_path, only=["3.12"])
    for name in (
        "fig3_12a.png",
        "fig3_12b.png",
        "fig3_12c.png",
        "fig3_12d.png",
        "summary.md",
        "summary.json",
    ):
        assert (tmp_path / name).stat().st_size > 100
    # Fig. 3.12 (a-c) hold; (d)'s magnitude is 25x the book's (a gain it does not give)
    assert [r["verdict"] for r in report["rows"]] == ["holds", "holds", "holds", "partly"]
    assert report["headline"] == {"holds": 3, "partly": 1, "does not hold": 0}
    with pytest.raises(rd.InputError, match="unknown figure"):
        reproduce(tmp_path, only=["9.99"])
