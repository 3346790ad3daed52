"""Shared by the per-arm examples: one arm of example-robot-data tracks a circle with its
tool while a ball swings in towards its elbow; writes replay.html (and prints a summary).

    python examples/arm_demo.py ur5 [--seconds 6] [--out out/ur5]

``REDUNDANCY_EXAMPLE_SECONDS`` overrides the duration (the tests run each example briefly).
Units: m, rad, s.
"""

from __future__ import annotations

import argparse
import json
import os
import warnings
from pathlib import Path

import numpy as np

import redundancy as rd
from redundancy.model.home import StartWarning, warn_start
from redundancy.model.pairs import format_report
from redundancy.outputs.artifacts import replay_data
from redundancy.outputs.replay import write_replay


def build(robot: rd.Robot, seconds: float) -> tuple[rd.Controller, rd.MovingObstacle]:
    """The controller: tool on a circle (radius a tenth of the arm's reach, period 4 s,
    orientation held), joint limits, the ball and self collision avoided."""
    q0 = robot.home
    T0 = robot.fk(q0)
    F = robot.frames(q0)
    reach = float(np.sum(np.linalg.norm(np.diff(F[:, :3, 3], axis=0), axis=1)))
    radius = 0.1 * reach
    times = np.linspace(0.0, seconds, max(int(seconds * 10), 2) + 1)
    w = 2 * np.pi * times / 4.0
    # the circle starts at the tool and bends back towards the base (so it stays in reach),
    # in the plane of that direction and the sideways one
    inward = F[0, :3, 3] - T0[:3, 3]
    inward /= np.linalg.norm(inward)
    side = np.cross(inward, [0.0, 0.0, 1.0])
    side = side / np.linalg.norm(side) if np.linalg.norm(side) > 1e-9 else np.array([0, 1.0, 0])
    pts = T0[:3, 3] + radius * (np.outer(np.sin(w), side) + np.outer(1.0 - np.cos(w), inward))
    path = rd.Path.waypoints(times, pts, [T0[:3, :3]] * len(times))
    # a ball (radius 4 % of the reach) starts 0.6 reach away from the elbow, sideways, and
    # moves in at 0.1 reach/s; it stops where, had the arm stayed at home, it would be a
    # third of its Surface of Influence from the arm: the arm has to give way
    elbow = F[robot.n // 2, :3, 3]
    r_ball, soi, speed = 0.04 * reach, 0.1 * reach, 0.1 * reach
    start = elbow + 0.6 * reach * side
    shapes = rd.geometry.robot_bodies(robot, q0)
    travel = 0.0
    for s in np.linspace(0.0, 0.6 * reach, 121):
        probe = rd.geometry.Sphere(start - s * side, r_ball)
        if min(rd.geometry.distance(probe, b).distance for b in shapes) < soi / 3:
            break
        travel = float(s)
    stop = travel / speed
    ball = rd.MovingObstacle(
        rd.geometry.Sphere(start, r_ball),
        soi_margin=soi,
        motion=rd.Linear(-speed * side, 0.0, stop),
        name="ball",
    )
    tasks = [
        rd.PositionTask(path, weight=1e6, gain=10.0),
        rd.OrientationTask(path, weight=10.0, gain=10.0),
        rd.JointLimitTask(robot.lower, robot.upper, buffer=0.15, weight=1e3),
        rd.ObstacleTask([ball], weight=1e6, schedule="smooth"),
        rd.SelfCollisionTask(margin=0.02, weight=1e4),
    ]
    return rd.Controller(robot, tasks, rd.VariableDamping(gain=0.5, maximum=20.0)), ball


def run_arm(name: str, seconds: float, out: str | Path, dt: float = 0.01) -> dict[str, float]:
    """Load the arm, run it for ``seconds`` s, write ``out/replay.html`` and
    ``out/summary.json``; returns the
    largest tool error (m) and the closest approaches to the ball and to itself (m)."""
    robot = rd.robots.arm(name)
    print(format_report(robot).splitlines()[-1])
    ctrl, _ = build(robot, seconds)
    with warnings.catch_warnings():
        warnings.simplefilter("error", category=StartWarning)
        warn_start(robot, robot.home)  # a checked start: raises if it would warn
    result = rd.simulate(ctrl, robot.home, seconds, dt)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_replay(out / "replay.html", replay_data(result, robot, f"{name}: circle and ball"))
    c = result.columns
    summary = {
        "max_ep_norm_m": float(np.max(c["ep_norm"])),
        "min_dmin_obstacle_m": float(np.min(c["dmin_obstacle"])),
        "min_dmin_self_m": float(np.min(c["dmin_self"])),
        "steps": float(len(result)),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    print(
        f"{name}: {len(result)} steps, max tool error {summary['max_ep_norm_m'] * 1e3:.1f} mm, "
        f"closest to the ball {summary['min_dmin_obstacle_m'] * 1e3:.0f} mm, "
        f"to itself {summary['min_dmin_self_m'] * 1e3:.1f} mm -> {out / 'replay.html'}"
    )
    return summary


def main(name: str | None = None, argv: list[str] | None = None) -> dict[str, float]:
    """Command line of the examples (``name`` fixed by a per-arm script)."""
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    if name is None:
        ap.add_argument("arm", choices=sorted(rd.robots.ARMS))
    ap.add_argument("--seconds", type=float, default=6.0, help="duration (s)")
    ap.add_argument("--out", default=None, help="output folder (default out/<arm>)")
    args = ap.parse_args(argv)
    arm = name or args.arm
    seconds = float(os.environ.get("REDUNDANCY_EXAMPLE_SECONDS", args.seconds))
    return run_arm(arm, seconds, args.out or Path("out") / arm)


if __name__ == "__main__":
    main()
