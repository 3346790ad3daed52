"""Issue 24, "Hard limits where they could hold": where the QP relaxes on a slow obstacle
(seeded scenes of benchmarks/crossing_scenes.py, the README's controller in QP mode), it
relaxes only because a joint limit or the geometry leaves the arm no escape, and then by the
least amount the joint intervals allow (docs/qp.md, "When the QP relaxes on a slow
obstacle"). Every relaxed step's QP is rebuilt in numpy and examined by solvers other than
ours (scipy's HiGHS, daqp)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

pytest.importorskip("qpsolvers")
pytest.importorskip("daqp")
pytest.importorskip("scipy")
pytest.importorskip("coal")

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import crossing_scenes as CS  # noqa: E402

SEED = 0


def _relaxed_rows(step) -> float:
    return max((r[4] for r in step["relaxed_rows"] if r[0] != "joint"), default=0.0)


@pytest.fixture(scope="module")
def pinned():
    """REDIESTRO scene 71: a sphere at 0.119 m/s across link 3 while joint 1 sits at its
    upper limit (170 deg); the arm flees with the other joints until they cannot."""
    return CS.run_scene(CS.make_scene("rediestro", 71, SEED))


def test_pinned_joint_keeps_the_floor(pinned):
    """Before the least-relaxation fix the slack QP let the tasks pull the row open: 60 relaxed
    steps, 2.75 mm from the sphere (7.3 mm below the 10 mm floor). Now 4 steps, 9.19 mm."""
    assert 0 < pinned["relaxed_steps"] <= 6
    assert pinned["min_obst_clear"] > 0.009
    assert pinned["max_limit_violation"] == 0.0


def test_pinned_joint_is_the_cause(pinned):
    """Every relaxed step is infeasible (HiGHS and daqp agree) because joint 1 is at its
    position limit: the damper row cannot hold even alone against the joint box, and with
    joint 1's position limit left out it could."""
    for s in pinned["relaxed_detail"]:
        a = s["why"]
        assert a["check"] < 1e-9  # the rebuilt QP is the controller's
        assert a["full"] > CS.FEAS_TOL and not a["daqp_feasible"]
        assert a["cause"] == "joint at its position limit"
        assert a["cf"]["position"] <= CS.FEAS_TOL
        worst = max(a["rows"], key=lambda e: e["need"] - e["best"])
        joints = {i: room for i, room, _ in worst["position_joints"]}
        assert list(joints) == [0] and joints[0] < 1e-9


def test_relaxation_is_the_least(pinned):
    """Each relaxed row gives up no more than the least-squares least slack the joint
    intervals allow (computed independently with daqp); the single slack QP with a finite
    weight gave up 0.060 m/s at the first relaxed step where 0.009 m/s was needed."""
    assert pinned["relaxed_detail"]
    for s in pinned["relaxed_detail"]:
        least = s["why"]["least_slack"]
        assert least > 0.0
        assert _relaxed_rows(s) <= least + 1e-6, (s["k"], _relaxed_rows(s), least)
        assert _relaxed_rows(s) >= least - 1e-6


@pytest.mark.parametrize(
    ("arm", "index", "cause"),
    [
        ("panda", 9, "base or link 1 (no joint moves the point away)"),
        ("rediestro", 8, "speed limit"),
    ],
)
def test_other_slow_relaxations_have_their_cause(arm, index, cause):
    """The other kinds found: a sphere reaching the Panda's link 1 (whose bodies no joint
    moves away from it), and one reaching a point of REDIESTRO's link 2 so close to the
    shoulder's axes that the joints at their speed limits cannot outrun 0.109 m/s. The
    relaxation starts with that cause, every relaxed step is really infeasible, and the
    rows give up no more than the least."""
    res = CS.run_scene(CS.make_scene(arm, index, SEED))
    assert res["relaxed_steps"] > 0
    assert res["onset_causes"][0] == cause
    for s in res["relaxed_detail"]:
        a = s["why"]
        assert a["full"] > CS.FEAS_TOL and not a["daqp_feasible"]
        assert a["cause"] != "solver"
        assert _relaxed_rows(s) <= a["least_slack"] + 1e-6


@pytest.mark.parametrize(("arm", "index"), [("panda", 1), ("panda", 4), ("rediestro", 3),
                                          ("rediestro", 4)])  # fmt: skip
def test_slow_scenes_that_could_hold_do(arm, index):
    """Scenes where no joint limit or body near the base is in the way (92 of 100 Panda and
    97 of 100 REDIESTRO scenes at 0.05-0.15 m/s): nothing relaxes, and coal finds the arm at
    the floor (10 mm, less 0.1 mm of linearisation) at every step."""
    res = CS.run_scene(CS.make_scene(arm, index, SEED), analyse=False)
    assert res["relaxed_steps"] == 0
    assert res["min_obst_clear"] > 0.0099, res["min_obst_clear"]
    assert res["min_self_clear"] > 0.0049
    assert res["max_limit_violation"] == 0.0
