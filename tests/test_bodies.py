"""The arms' collision-body models: they move with their links; no self contact at home."""

import numpy as np
import pytest

import redundancy as rd
from redundancy.reference.distance import prim_distance


@pytest.mark.parametrize("name", ["rediestro", "panda"])
def test_bodies_move_with_their_links(name):
    robot = rd.robots.load(name)
    rng = np.random.default_rng(0)
    for _ in range(10):
        q = rng.uniform(-2, 2, robot.n)
        F = robot.frames(q)
        W = robot.bodies_world(q)
        for row, w in zip(robot.bodies, W, strict=True):
            T = F[int(row[0])]
            assert np.allclose(w[1:4], T[:3, :3] @ row[2:5] + T[:3, 3], atol=1e-12)
            assert np.allclose(w[4:7], T[:3, :3] @ row[5:8] + T[:3, 3], atol=1e-12)
        # moving only joints past a body's link leaves the body where it was
        for j, row in enumerate(robot.bodies):
            link = int(row[0])
            q2 = q.copy()
            q2[link:] += 0.3
            assert np.allclose(robot.bodies_world(q2)[j], W[j], atol=1e-12)


def test_rediestro_body_model_matches_the_book():
    robot = rd.robots.rediestro()
    kinds = robot.bodies[:, 1].astype(int)
    assert (kinds == 2).sum() == 14 and (kinds == 0).sum() == 1  # 14 cylinders, 1 sphere
    W = robot.bodies_world(robot.home)
    F = robot.frames(robot.home)
    # the cylinders chain the joint origins: each link's second cylinder ends at the next
    for i in range(7):
        assert np.allclose(W[2 * i + 1, 4:7], F[i + 1, :3, 3], atol=1e-12)
    assert np.allclose(W[14, 1:4], F[7, :3, 3])  # tool sphere at the end effector


@pytest.mark.parametrize("name", ["rediestro", "panda"])
def test_no_self_contact_at_home(name):
    robot = rd.robots.load(name)
    W = robot.bodies_world(robot.home)
    links = robot.bodies[:, 0].astype(int)
    assert len(robot.self_pairs) > 20
    for a, b in robot.self_pairs:
        assert abs(links[a] - links[b]) > 1  # adjacent links are never paired
        assert prim_distance(W[a], W[b])[0] > 0.005


def test_self_pairs_can_be_added_and_dropped():
    robot = rd.robots.panda()
    pairs = [tuple(p) for p in robot.self_pairs]
    r2 = robot.with_self_pairs(drop=[pairs[0]], add=[(0, 1)])
    got = [tuple(p) for p in r2.self_pairs]
    assert pairs[0] not in got and (0, 1) in got and len(got) == len(pairs)
    with pytest.raises(rd.ModelError, match="self_pairs"):
        robot.with_self_pairs(add=[(0, 99)])


def test_robot_bodies_as_primitives():
    robot = rd.robots.panda()
    q = robot.home + 0.1
    shapes = rd.geometry.robot_bodies(robot, q)
    W = robot.bodies_world(q)
    assert len(shapes) == len(W)
    for s, row in zip(shapes, W, strict=True):
        assert np.allclose(s.packed(), row)
    d = rd.geometry.self_distances(robot, q)
    ref = [prim_distance(W[a], W[b])[0] for a, b in robot.self_pairs]
    assert np.allclose(d, ref, atol=1e-12)
