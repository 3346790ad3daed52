"""Scenario files and the task stack: `priority` on every task table, `[tasks.posture]`,
`[tasks.joints]`, `link` / `offset` on the position and orientation tasks; old files keep
working (one level). Each built controller is checked against the same tasks built in Python."""

from __future__ import annotations

import copy

import numpy as np
import pytest

import redundancy as rd
from redundancy import build_scenario
from redundancy.exceptions import ScenarioError

BASE = {
    "name": "stack",
    "robot": "panda",
    "dt": 0.01,
    "path": {"waypoints": [{"time": 1.0, "position": [0.35, 0.1, 0.5],
                            "rotation": [[1, 0, 0], [0, -1, 0], [0, 0, -1]]}]},  # fmt: skip
    "tasks": {"position": {"weight": 1e7}, "orientation": {"weight": 1e3}},
}


def _doc(**tasks):
    raw = copy.deepcopy(BASE)
    raw["tasks"].update(tasks)
    return raw


def test_old_files_are_one_level():
    sc = build_scenario(_doc())
    assert sc.controller.n_levels == 1
    assert all(t.priority == 0 for t in sc.controller.tasks)


def test_priorities_posture_joints_link_offset_build_the_stack():
    raw = _doc(posture={"weight": 2.0, "gain": 3.0, "priority": 2},
               joints={"joints": [1, 7], "values_deg": [10.0, 30.0], "priority": 1})  # fmt: skip
    raw["tasks"]["orientation"].update(link="link7", priority=0)
    raw["tasks"]["position"].update(link=7, offset=[0.0, 0.0, 0.1])
    sc = build_scenario(raw)
    ctrl = sc.controller
    kinds = {type(t).__name__: t for t in ctrl.tasks}
    assert ctrl.n_levels == 3
    post, joints = kinds["PostureTask"], kinds["JointTask"]
    assert (post.priority, post.weight, post.gain) == (2, 2.0, 3.0)
    assert joints.joints == [0, 6] and np.allclose(joints.values, np.radians([10.0, 30.0]))
    pos = kinds["PositionTask"]
    assert pos.link == 7 and np.allclose(pos.offset[:3, 3], [0.0, 0.0, 0.1])
    # the same tasks built in Python give the same step
    q = sc.q0.copy()
    ref = rd.Controller(sc.robot, ctrl.tasks, ctrl.damping).step(q.copy(), 0.3).copy()
    assert np.allclose(ctrl.step(q.copy(), 0.3), ref, atol=1e-12)
    res = sc.run()
    assert res.completed and "levels_solved" in res.columns and "residual_0" in res.columns
    assert np.all(res.columns["levels_solved"][1:] >= 1)


def test_offset_is_in_the_files_length_unit():
    raw = _doc()
    raw["units"] = "mm"
    raw["path"]["waypoints"][0]["position"] = [350.0, 100.0, 500.0]
    raw["tasks"]["position"] = {"weight": 10.0, "offset": [0.0, 0.0, 100.0]}
    raw["tasks"]["orientation"] = {"weight": 10.0}
    pos = [t for t in build_scenario(raw).controller.tasks if isinstance(t, rd.PositionTask)][0]
    assert np.allclose(pos.offset[:3, 3], [0.0, 0.0, 0.1])


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda r: r["tasks"]["position"].update(priority=7), r"tasks\.position\.priority"),
        (lambda r: r["tasks"]["position"].update(priority=1.5), r"tasks\.position\.priority"),
        (lambda r: r["tasks"]["position"].update(priority=True), r"tasks\.position\.priority"),
        (lambda r: r["tasks"]["orientation"].update(link="nolink"), r"tasks\.orientation\.link"),
        (lambda r: r["tasks"]["orientation"].update(link=99), r"tasks\.orientation\.link"),
        (lambda r: r["tasks"]["position"].update(offset=[1.0, 2.0]), r"tasks\.position\.offset"),
        (lambda r: r["tasks"].update(posture={"priority": -1}), r"tasks\.posture\.priority"),
        (lambda r: r["tasks"].update(joints={"joints": [9], "values": [0.0]}),
         r"tasks\.joints\.joints"),
        (lambda r: r["tasks"].update(joints={"joints": [1], "values": [0.0, 1.0]}),
         r"tasks\.joints\.values"),
        (lambda r: r["tasks"].update(posture={"wieght": 1.0}), r"tasks\.posture\.wieght"),
    ],
)
def test_bad_stack_keys_are_one_line_errors_naming_the_field(edit, match):
    raw = _doc()
    edit(raw)
    with pytest.raises(ScenarioError, match=match) as e:
        build_scenario(raw)
    assert "\n" not in str(e.value)
