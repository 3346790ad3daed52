"""The obstacle stage's broad phase: the bounding-sphere bound is a lower bound of the exact
distance, and the culled distance loop gives exactly the result of the loop without it."""

from __future__ import annotations

import numpy as np
import pytest

import redundancy as rd
from redundancy.compiled import layout as L
from redundancy.compiled.distance import prim_distance as c_prim_distance
from redundancy.compiled.stages.common import capsule_bound
from redundancy.compiled.stages.obstacles import (
    bounding_sphere,
    obstacle_distances,
    soi_is_inflated,
)
from redundancy.reference.distance import prim_distance


def _row(rng, kind, centre, size):
    c = np.asarray(centre, float) + rng.normal(size=3) * size
    ax = rng.normal(size=3) * rng.uniform(0.0, 2.0) * size
    r = rng.uniform(0.0, 1.0) * size if kind else rng.uniform(0.01, 1.0) * size
    return np.array([float(kind), *(c - ax), *(c + ax), r])


def _sphere_bound(a, b):
    ax, ay, az, ra = bounding_sphere(a)
    bx, by, bz, rb = bounding_sphere(b)
    return float(np.sqrt((ax - bx) ** 2 + (ay - by) ** 2 + (az - bz) ** 2) - ra - rb)


def test_bounding_sphere_bound_is_a_lower_bound():
    rng = np.random.default_rng(11)
    tight = 0
    for _ in range(3000):
        a = _row(rng, rng.integers(0, 3), np.zeros(3), 0.1)
        b = _row(rng, rng.integers(0, 3), rng.normal(size=3) * 0.15, 0.1)
        exact = prim_distance(a, b)[0]
        sb = _sphere_bound(a, b)
        assert sb <= exact + 1e-12, (a, b, sb, exact)
        tight += abs(sb - exact) < 1e-12 * max(1.0, abs(exact))
    # two spheres: the bound is their distance (a too large radius would fail here)
    for _ in range(200):
        a = _row(rng, 0, np.zeros(3), 0.1)
        b = _row(rng, 0, rng.normal(size=3) * 0.3, 0.1)
        assert _sphere_bound(a, b) == pytest.approx(prim_distance(a, b)[0], abs=1e-14)
    assert tight > 0


def _unculled(W, obst, prm):
    """The distance loop without the broad phase (the contract of obstacle_distances)."""
    m, no = W.shape[0], obst.shape[0]
    dexact = prm[L.P_DEXACT]
    dlim = prm[L.P_LODI] if prm[L.P_LOON] > 0 else -np.inf
    soft = prm[L.P_OON] > 0 and prm[L.P_OW] > 0
    odist = np.zeros((m * no, L.DREC))
    dres = np.zeros(10)
    dobs = np.inf
    for k in range(no):
        ob = obst[k]
        if ob[L.O_ON] <= 0:
            continue
        real = ob[L.O_REAL : L.O_REAL + 8]
        infl = soft and soi_is_inflated(ob)
        margin = ob[L.O_SOI + 7] - ob[L.O_REAL + 7]
        for j in range(m):
            need = dlim
            if infl and (W[j, 0] != 2.0 or W[j, 7] == 0.0):
                need = max(need, margin + 1e-9)
            lbr = capsule_bound(W[j], real)
            if lbr < need or (lbr < dobs and lbr < dexact):
                dr = c_prim_distance(W[j], real, dres)
                odist[j * no + k, 0] = 1.0
                odist[j * no + k, 1:] = dres
            else:
                dr = lbr
            dobs = min(dobs, dr)
    return dobs, odist


@pytest.mark.parametrize("arm", ["panda", "rediestro"])
def test_culled_distances_equal_the_unculled_loop(arm):
    robot = rd.robots.load(arm)
    rng = np.random.default_rng(5 if arm == "panda" else 6)
    skipped = exact = 0
    for trial in range(60):
        q = robot.home + rng.normal(size=robot.n) * 0.4
        W = np.ascontiguousarray(robot.bodies_world(q)[:, :8])
        no = int(rng.integers(1, 17))
        obst = np.zeros((no, L.OBST))
        for k in range(no):
            kind = int(rng.integers(0, 3))
            j = int(rng.integers(0, W.shape[0]))
            near = 0.5 * (W[j, 1:4] + W[j, 4:7])
            real = _row(rng, kind, near, rng.choice([0.05, 0.2, 0.6]))
            soi = real.copy()
            if rng.uniform() < 0.7:
                soi[7] += rng.uniform(0.005, 0.1)  # inflated
            else:
                soi = _row(rng, rng.integers(0, 3), real[1:4], 0.2)  # a primitive of its own
            obst[k, L.O_REAL : L.O_REAL + 8] = real
            obst[k, L.O_SOI : L.O_SOI + 8] = soi
            obst[k, L.O_ON] = 0.0 if rng.uniform() < 0.1 else 1.0
        prm = np.zeros(L.P_SCALARS + L.N_BLOCKS * robot.n)
        prm[L.P_DEXACT] = rng.choice([0.0, 0.1, np.inf])
        prm[L.P_LOON] = float(rng.uniform() < 0.7)
        prm[L.P_LODI] = rng.uniform(0.02, 0.2)
        prm[L.P_OON] = float(rng.uniform() < 0.7)
        prm[L.P_OW] = rng.choice([0.0, 1e4])
        odist = np.full((W.shape[0] * no, L.DREC), 7.0)  # stale values must not survive
        dobs = obstacle_distances(W, obst, prm, np.zeros(10), odist)
        ref_dobs, ref = _unculled(W, obst, prm)
        assert dobs == ref_dobs, trial
        valid = ref[:, 0] > 0
        np.testing.assert_array_equal(odist[:, 0] > 0, valid)
        np.testing.assert_array_equal(odist[valid], ref[valid])
        exact += int(valid.sum())
        # pairs the broad phase skipped: no exact result and a sphere bound above the
        # threshold (counted to show the test exercises the culling)
        for p in np.flatnonzero(~valid):
            j, k = divmod(int(p), no)
            if obst[k, L.O_ON] > 0 and _sphere_bound(W[j], obst[k, :8]) >= ref_dobs:
                skipped += 1
    assert exact > 100 and skipped > 100
