"""Seeded random scenes for checks and studies: a sphere crossing the arm on a line.

:func:`crossing_scene` aims a sphere at a point of the arm (a body's centre at the start
configuration, plus a random offset) from a random direction, so that without avoidance it
passes through or very near the arm; the end effector holds its start pose. Used by the
hard-limit tests and ``benchmarks/hard_limits.py``; lengths m, speeds m/s, times s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import Sphere
from .motion import Linear
from .path import Path
from .robot import Robot
from .tasks import ObstacleTask, OrientationTask, PositionTask
from .tasks.obstacles import MovingObstacle


@dataclass
class CrossingScene:
    """The tasks and the obstacle of one scene; ``speed`` m/s, ``duration`` s."""

    tasks: list
    obstacle: MovingObstacle
    speed: float
    duration: float
    seed: int


def crossing_scene(
    robot: Robot,
    seed: int,
    *,
    speed: tuple[float, float] = (0.05, 0.4),
    radius: tuple[float, float] = (0.04, 0.08),
    soi_margin: float = 0.05,
    approach: float = 0.35,
    duration: float | None = None,
    obstacle_weight: float = 1e4,
) -> CrossingScene:
    """A sphere (radius drawn in ``radius``, m) that starts ``approach`` m from a point of
    the arm, clear of every body by its SOI and 5 cm more, and reaches that point at mid-run
    (``duration`` = 2 approach / speed unless given, s), moving at a speed drawn in
    ``speed`` (m/s); the pose is held with the README's weights."""
    from .compiled import warmup

    warmup.distance_ready()
    prim_distance = warmup.kernel("distance", "prim_distance")[0]
    rng = np.random.default_rng(seed)
    q0 = robot.home
    T0 = robot.fk(q0)
    W = robot.bodies_world(q0)
    # bodies past the third joint: a point at the shoulder cannot move out of the way
    movable = [j for j in range(W.shape[0]) if robot.bodies[j, 0] >= 3]
    v = float(rng.uniform(*speed))
    r = float(rng.uniform(*radius))
    out = np.empty(10)
    for _ in range(1000):
        j = int(rng.choice(movable))
        target = 0.5 * (W[j, 1:4] + W[j, 4:7]) + rng.normal(0.0, 0.02, 3)
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        start = target - d * approach
        row = Sphere(start, r).packed()
        if min(prim_distance(w, row, out) for w in W) > soi_margin + 0.05:
            break
    if duration is None:
        duration = 2.0 * approach / v
    ball = MovingObstacle(Sphere(start, r), soi_margin=soi_margin, motion=Linear(d * v))
    path = Path.hold(T0[:3, 3], T0[:3, :3])
    tasks = [
        PositionTask(path, weight=1e7, gain=10.0),
        OrientationTask(path, weight=10.0, gain=10.0),
        ObstacleTask([ball], weight=obstacle_weight, schedule="smooth"),
    ]
    return CrossingScene(tasks, ball, v, duration, seed)
