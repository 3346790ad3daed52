"""Everything ``redundancy run`` writes for one run: log, summary, plots, replay, video."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from .log import run_summary, write_log, write_summary
from .plots import plot_run


def replay_data(result, robot, title: str = ""):
    """The :class:`~redundancy.outputs.replay.ReplayData` of a simulation result."""
    from .replay import ReplayData

    c = result.columns
    return ReplayData(
        t=c["t"],
        frames=result.frames,
        bodies=np.array(robot.bodies, dtype=float),
        obstacles=result.obstacles,
        obstacle_soi=result.obstacle_soi,
        ee_desired=result.desired,
        ee_actual=np.stack([c["px"], c["py"], c["pz"]], axis=1),
        critical=result.critical,
        title=title,
        # depth inside an obstacle or the arm itself (m), from the true distances
        penetration=np.maximum(0.0, -np.fmin(c["dmin_obstacle"], c["dmin_self"])),
    )


def write_run(result, scenario, out_dir, *, replay: bool = True, video: bool = False) -> dict:
    """Write log.csv, summary.json, plots, replay.html (and replay.mp4/gif) into out_dir."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_log(result, out / "log.csv")
    summary = run_summary(result, scenario)
    summary["title"] = scenario.title
    summary["units_of_weights"] = scenario.units
    write_summary(summary, out / "summary.json")
    plot_run(result, out, length_unit=scenario.units)
    if len(result) and (replay or video):
        data = replay_data(result, scenario.robot, scenario.title)
        if replay:
            from .replay import write_replay

            write_replay(out / "replay.html", data)
        if video:
            from .video import write_video

            target = out / ("replay.mp4" if shutil.which("ffmpeg") else "replay.gif")
            write_video(target, data)
            summary["video"] = target.name
    return summary
