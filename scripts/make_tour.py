"""Write examples/tour.ipynb (with nbformat) and execute it in place (with nbclient), so the
notebook on disk carries its outputs and plots.

    python scripts/make_tour.py [--no-execute]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

OUT = Path(__file__).resolve().parent.parent / "examples" / "tour.ipynb"

CELLS = [
    ("md", """# A tour of `redundancy`

Configuration control of a redundant arm by weighted damped least squares (Patel & Shadpey,
Sec. 3.3): an arm from a URDF, its collision pairs and start, a controller with tracking,
joint-limit, obstacle and self-collision tasks, a simulated run, plots and a 3D replay.
Units everywhere: m, rad, s."""),
    ("code", """%matplotlib inline
import matplotlib.pyplot as plt
import numpy as np

import redundancy as rd
from redundancy.model.home import sigma_min
from redundancy.model.pairs import print_report"""),
    ("md", """## An arm from example-robot-data

`rd.robots.arm(name)` loads the URDF (and SRDF) of an installed example-robot-data arm; no
`package_dirs` needed. The self-collision pairs are chosen like MoveIt's setup assistant
does, and the report says which pairs were left out and why."""),
    ("code", """robot = rd.robots.arm("panda")
print(robot, "|", robot.description)
print_report(robot)"""),
    ("md", """## Kinematics

`fk` is the tool pose (4x4, m), `jacobian` the 6 x n geometric Jacobian (linear rows in m/s,
angular rows in rad/s per rad/s of the joints). `robot.home` is a checked start: not
singular (σ_min of the scaled Jacobian) and outside self contact."""),
    ("code", """T0 = robot.fk(robot.home)
J = robot.jacobian(robot.home)
s = sigma_min(robot, robot.home)
print("tool at", T0[:3, 3].round(3), "m; J is", J.shape, "; sigma_min", round(s, 3))"""),
    ("md", """## The same arm from a URDF string

A ROS 2 `robot_description` is URDF text: `Robot.from_urdf` takes it as it takes a path or a
file object."""),
    ("code", """from redundancy.model.urdf import example_robot_data_dir

urdf = (example_robot_data_dir() / rd.robots.ARMS["panda"].urdf).read_text()
same = rd.Robot.from_urdf(urdf, "panda_link0", "panda_hand_tcp")
print(np.abs(same.fk(robot.home) - T0).max(), "m between the two tool poses")"""),
    ("md", """## A controller: follow a line, keep away from a ball that comes closer

Weights are per m² for positions and per rad² for orientations (W of eq. 3.3.7)."""),
    ("code", """p0, R0 = T0[:3, 3], T0[:3, :3]
path = rd.Path.linear(p0, R0, p0 + [0.0, 0.15, -0.1], R0, 3.0)
ball = rd.MovingObstacle(rd.geometry.Sphere(T0[:3, 3] + [0.0, 0.35, 0.05], 0.05),
                         soi_margin=0.08, motion=rd.Linear([0.0, -0.05, 0.0]), name="ball")
ctrl = rd.Controller(robot, [
    rd.PositionTask(path, weight=1e6, gain=10.0),
    rd.OrientationTask(path, weight=10.0, gain=10.0),
    rd.JointLimitTask(robot.lower, robot.upper, buffer=0.15, weight=1e3),
    rd.ObstacleTask([ball], weight=1e6, schedule="smooth"),
    rd.SelfCollisionTask(margin=0.02, weight=1e4),
], rd.VariableDamping(gain=0.5, maximum=20.0))
result = rd.simulate(ctrl, robot.home, 3.0, 0.01)
c = result.columns
print(len(result), "steps; max tool error", round(1e3 * c["ep_norm"].max(), 2), "mm;",
      "closest to the ball", round(1e3 * c["dmin_obstacle"].min(), 1), "mm")"""),
    ("code", """fig, ax = plt.subplots(1, 2, figsize=(10, 3))
ax[0].plot(c["t"], 1e3 * c["ep_norm"])
ax[0].set(xlabel="t (s)", ylabel="|e_P| (mm)")
ax[1].plot(c["t"], 1e3 * c["dmin_obstacle"], label="ball")
ax[1].plot(c["t"], 1e3 * c["dmin_self"], label="self")
ax[1].set(xlabel="t (s)", ylabel="distance (mm)")
ax[1].legend()
plt.tight_layout()"""),
    ("md", """## A 3D replay

The same file `redundancy run` writes, here into a new temporary folder (nothing is left in
the working directory): open the `replay.html` printed below in a browser."""),
    ("code", """import tempfile
from pathlib import Path

from redundancy.outputs.artifacts import replay_data
from redundancy.outputs.replay import write_replay

out = Path(tempfile.mkdtemp(prefix="redundancy-tour-"))
print(write_replay(out / "replay.html", replay_data(result, robot, "tour")))"""),
    ("md", """## Your own loop

`ctrl.step(q, t)` is one compiled call. It returns a view of the controller's buffer, which the
next step overwrites: `.copy()` what you keep."""),
    ("code", """q = robot.home.copy()
kept = []
for k in range(100):
    t = 0.01 * k
    ctrl.update_obstacles(t)        # or ctrl.move_obstacle(0, centre, velocity) from a sensor
    qd = ctrl.step(q, t)
    kept.append(qd.copy())
    q += 0.01 * qd
err = 1e3 * ctrl.value("ep_norm")
print(np.array(kept).shape, "rates kept; error now", round(err, 3), "mm")"""),
]


def build() -> nbformat.NotebookNode:
    nb = new_notebook()
    nb.cells = [new_markdown_cell(s) if k == "md" else new_code_cell(s) for k, s in CELLS]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    return nb


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--no-execute", action="store_true")
    args = ap.parse_args()
    nb = build()
    if not args.no_execute:
        import tempfile

        from nbclient import NotebookClient

        with tempfile.TemporaryDirectory() as tmp:  # the replay it writes is not kept
            os.environ["TMPDIR"] = tmp  # the kernel's tempfile.mkdtemp goes there too
            NotebookClient(nb, timeout=600, kernel_name="python3",
                           resources={"metadata": {"path": tmp}}).execute()
    nbformat.write(nb, OUT)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
