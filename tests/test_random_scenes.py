"""The seeded scene generator of benchmarks/random_scenes.py (benchmarks/_random_scenes.py):
deterministic, inside the limits, reachable targets, spheres aimed through the unavoided
sweep, and a "free" flag that agrees with coal and with our reference distance."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import _random_scenes as G  # noqa: E402

from redundancy.reference.distance import prim_distance  # noqa: E402

SEED = 7
COUNT = 3


@pytest.fixture(scope="module")
def scenes():
    return {arm: G.make_scenes(arm, COUNT, SEED) for arm in G.ARMS}


def _same(a: G.Scene, b: G.Scene) -> bool:
    return a.to_dict() == b.to_dict()


def test_deterministic(scenes):
    for arm in G.ARMS:
        again = G.make_scenes(arm, COUNT, SEED)
        assert all(_same(a, b) for a, b in zip(scenes[arm], again, strict=True))
        # scene i does not depend on how many are drawn, and the seed matters
        assert _same(G.make_scene(arm, COUNT - 1, SEED), scenes[arm][-1])
        assert not _same(G.make_scene(arm, 0, SEED + 1), scenes[arm][0])


def test_inside_limits_and_reachable(scenes):
    for arm in G.ARMS:
        for sc in scenes[arm]:
            r = sc.robot
            lo, hi = G.inner_box(r)
            for q in (sc.q0, sc.q1):
                assert np.all(q >= lo) and np.all(q <= hi)
                assert np.all(q > r.lower) and np.all(q < r.upper)
            T0, T1 = r.fk(sc.q0), r.fk(sc.q1)
            np.testing.assert_allclose(T0[:3, 3], sc.p0, atol=1e-12)
            np.testing.assert_allclose(T1[:3, 3], sc.p1, atol=1e-12)  # the target is q1's pose
            np.testing.assert_allclose(T1[:3, :3], sc.R1, atol=1e-12)
            angle = G.rotation_angle(sc.R1 @ sc.R0.T)
            assert angle <= G.MAX_ROTATION + 1e-12
            assert sc.rotation == pytest.approx(angle)
            p, R = sc.target(G.T_END)  # the path ends at the target and holds it
            np.testing.assert_allclose(p, sc.p1, atol=1e-12)
            np.testing.assert_allclose(R, sc.R1, atol=1e-9)


def _ref_min(W, rows) -> float:
    return min((prim_distance(w, o)[0] for w in W for o in rows), default=np.inf)


def test_spheres_cross_the_sweep_and_start_clear(scenes):
    n_spheres = 0
    for arm in G.ARMS:
        for sc in scenes[arm]:
            r = sc.robot
            W0 = r.bodies_world(sc.q0)
            self0 = min(prim_distance(W0[a], W0[b])[0] for a, b in r.self_pairs)
            assert self0 >= G.START_SELF_CLEAR
            if not sc.spheres:
                continue
            sweep = G.nominal_sweep(r, sc.q0, sc.path())
            for s in sc.spheres:
                n_spheres += 1
                assert int(r.bodies[s.body, 0]) >= 2  # not the base, not link 1
                assert _ref_min(W0, [s.row(0.0)]) >= G.START_OBST_CLEAR
                # its centre is on the aimed body at t_hit: depth at least its radius
                Wh = r.bodies_world(sweep[int(round(s.t_hit / G.DT))])
                d = prim_distance(Wh[s.body], s.row(s.t_hit))[0]
                assert d <= -s.radius + 1e-9
                if s.kind == "standing":
                    assert not np.any(s.velocity)
    assert n_spheres > 0


def _free_by(scene: G.Scene, self_d, obst_d) -> tuple[bool, bool]:
    return self_d > G.FLOOR_SELF, obst_d > G.FLOOR_OBS


def test_free_flag_agrees_with_our_reference_distance(scenes):
    flags = []
    for arm in G.ARMS:
        for sc in scenes[arm]:
            r = sc.robot
            W1 = r.bodies_world(sc.q1)
            self_d = min(prim_distance(W1[a], W1[b])[0] for a, b in r.self_pairs)
            ks = range(int(round(G.T_PATH / G.DT)), G.STEPS + 1)
            obst_d = _ref_min(W1, [s.row(k * G.DT) for s in sc.spheres for k in ks])
            free_self, free_obst = _free_by(sc, self_d, obst_d)
            assert (sc.free_self, sc.free_obstacles) == (free_self, free_obst)
            assert sc.free == (free_self and free_obst)
            flags.append(sc.free)
    assert any(flags) and not all(flags)  # both kinds among these scenes: the check bites


def test_free_flag_agrees_with_coal(scenes):
    pytest.importorskip("pinocchio")
    pytest.importorskip("coal")
    import random_scenes as B

    for arm in G.ARMS:
        for sc in scenes[arm]:
            oracle = B.Oracle(sc, 0)
            _, ds, _ = oracle.at(sc.q1, 0.0)
            obst = [
                oracle.at(sc.q1, k * G.DT)[2].min() if sc.spheres else np.inf
                for k in range(int(round(G.T_PATH / G.DT)), G.STEPS + 1)
            ]
            assert (sc.free_self, sc.free_obstacles) == _free_by(sc, ds.min(), min(obst))
            T, _, _ = oracle.at(sc.q1, 0.0)
            np.testing.assert_allclose(T[:3, 3], sc.p1, atol=1e-9)


def test_mink_model_is_the_same_arm(scenes):
    pytest.importorskip("mink")
    mujoco = pytest.importorskip("mujoco")
    import random_scenes as B

    for arm in G.ARMS:
        sc = scenes[arm][0]
        m = mujoco.MjModel.from_xml_string(B.mjcf(sc))
        d = mujoco.MjData(m)
        d.qpos[:] = sc.q1
        mujoco.mj_kinematics(m, d)
        sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tip")
        np.testing.assert_allclose(d.site_xpos[sid], sc.p1, atol=1e-9)
