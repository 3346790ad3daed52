"""Run the controller at 1 kHz for 10 s against a simulated Panda and a moving obstacle.

    python examples/realtime_loop.py [--seconds 10] [--rate 1000]

Each period: read the (simulated) joint angles, update the obstacle from a (simulated)
sensor with its velocity, compute q_dot in one compiled call, integrate, then sleep until the
next deadline. Reports deadline misses and the step-time distribution.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import redundancy as rd


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--rate", type=float, default=1000.0, help="control rate (Hz)")
    args = ap.parse_args()
    robot = rd.robots.panda()
    T0 = robot.fk(robot.home)
    # a slow circle of the end effector, 0.1 m radius, 4 s period, orientation held
    times = np.linspace(0, args.seconds, 41)
    pts = T0[:3, 3] + 0.1 * np.stack(
        [np.zeros_like(times), np.sin(2 * np.pi * times / 4), np.cos(2 * np.pi * times / 4) - 1],
        axis=1,
    )
    path = rd.Path.waypoints(times, pts, [T0[:3, :3]] * len(times))
    centre = np.array([0.0, 0.5, 0.65])  # m
    ball = rd.MovingObstacle(rd.geometry.Sphere(centre, 0.07), soi_margin=0.05)
    ctrl = rd.Controller(
        robot,
        [
            rd.PositionTask(path, 1e7, 10.0),
            rd.OrientationTask(path, 10.0, 10.0),
            rd.JointLimitTask(robot.lower, robot.upper, 0.15, 1e3, 5.0),
            rd.ObstacleTask([ball], 1e4, 1.0, "smooth"),
            rd.SelfCollisionTask(0.04, 1e4, 2.0),
        ],
        rd.VariableDamping(0.5, 0.01, 20.0),
        diagnostics=False,
    )
    dt = 1.0 / args.rate
    q = robot.home.copy()
    rd.wait_compiled()  # a first run: not on the interpreted kernels (about 2 ms a step)
    ctrl.step(q, 0.0)  # load the kernel before the loop
    n = int(args.seconds * args.rate)
    step_us = np.empty(n)
    misses = 0
    dmin = np.inf
    start = time.perf_counter()
    for k in range(n):
        t = k * dt
        # simulated sensor: the ball swings through the arm's workspace
        c = np.array([0.0, 0.5 * np.cos(2 * np.pi * t / 5), 0.65])
        v = np.array([0.0, -0.5 * 2 * np.pi / 5 * np.sin(2 * np.pi * t / 5), 0.0])
        t0 = time.perf_counter()
        ctrl.move_obstacle(0, c, v)  # the sensor's reading: centre (m), velocity (m/s)
        qd = ctrl.step(q, t)
        step_us[k] = (time.perf_counter() - t0) * 1e6
        dmin = min(dmin, ctrl.value("dmin_obstacle"))
        q += dt * qd  # the simulated arm follows the command exactly
        deadline = start + (k + 1) * dt
        now = time.perf_counter()
        if now > deadline:
            misses += 1
        else:
            while time.perf_counter() < deadline:  # sleep() is too coarse for 1 ms
                pass
    print(f"{n} steps at {args.rate:.0f} Hz: {misses} deadline misses ({100 * misses / n:.2f} %)")
    print(
        "step time (us, sensor update + controller): "
        f"median {np.median(step_us):.1f}, p99 {np.percentile(step_us, 99):.1f}, "
        f"max {step_us.max():.1f}"
    )
    print(
        f"final position error {ctrl.value('ep_norm') * 1e3:.2f} mm, "
        f"closest approach to the ball {dmin * 1e3:.1f} mm"
    )


if __name__ == "__main__":
    main()
