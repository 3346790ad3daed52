"""Everything ``redundancy run`` writes for one run.

In order: ``log.csv`` (streamed while the run goes, see :mod:`redundancy.outputs.log`),
``summary.json``, ``scene.json`` and ``trace.npz`` (what ``redundancy verify`` needs to
rebuild the run from the directory alone, docs/verify.md), the plots, ``replay.html`` (and
``replay.mp4``/``.gif``). Every file but the log is written under a temporary name and
renamed, and a held signal (a second Ctrl-C) is acted on between two files only.
"""

from __future__ import annotations

import io
import shutil
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..compiled import layout as L
from . import signals
from .log import LogWriter, atomic_write, run_summary, write_log, write_summary

if TYPE_CHECKING:
    from ..robot import Robot
    from ..simulation import SimResult
    from .replay import ReplayData

#: Files a run writes (removed before a new run into the same directory, so that a stopped
#: run never leaves the previous run's summary beside its own log).
RUN_FILES = (
    "log.csv",
    "summary.json",
    "scene.json",
    "trace.npz",
    "verify.json",
    "replay.html",
    "replay.mp4",
    "replay.gif",
)


def prepare_dir(out_dir) -> Path:
    """Create ``out_dir`` and remove the files of an earlier run in it."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for name in RUN_FILES:
        (out / name).unlink(missing_ok=True)
    return out


def run_logged(scenario, out_dir, *, progress: bool = False, log_every: int = 1):
    """Simulate ``scenario`` while streaming its log to ``out_dir/log.csv``, keeping every
    ``log_every``-th step (and the last). A log that would not fit on the disk is refused
    before the run starts (:func:`redundancy.resources.check_log_room`)."""
    from ..resources import check_log_room
    from ..simulation import log_names, step_count

    writer = LogWriter(Path(out_dir) / "log.csv", every=log_every)
    names = log_names(scenario.robot.n)
    check_log_room(out_dir, step_count(scenario.duration, scenario.dt), len(names), log_every)
    reason = "stopped before the first step"
    try:
        writer.start(names)  # the log exists (and is marked) at once
        return scenario.run(progress=progress, log=_Started(writer))
    except MemoryError:
        reason = "out of memory (MemoryError) before the first step"
        raise
    except KeyboardInterrupt as exc:
        reason = f"interrupted ({getattr(exc, 'name', 'SIGINT')}) before the first step"
        raise
    finally:
        if not writer.finished and writer.failed is None and writer.fd is not None:
            try:  # stopped before the loop took over: still say so in the file
                writer.finish(reason)
            except OSError:
                pass


class _Started:
    """A LogWriter whose header is already written (simulate's start() is a no-op)."""

    def __init__(self, writer: LogWriter) -> None:
        self.writer = writer

    def start(self, names) -> None:
        pass

    def write(self, block, active, first=None) -> None:
        self.writer.write(block, active, first)

    def finish(self, reason: str = "") -> None:
        self.writer.finish(reason)


def replay_data(result: SimResult, robot: Robot, title: str = "") -> ReplayData:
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
        # QP mode: how much a hard limit had to give way (m/s or rad/s), when it did
        relaxed=c["relaxed"] if "relaxed" in c and np.nanmax(c["relaxed"], initial=0) > 0 else None,
    )


def _motion(m) -> dict:
    from ..motion import Linear, Periodic, Static, Waypoints

    if isinstance(m, Static):
        return {"type": "static"}
    if isinstance(m, Linear):
        return {
            "type": "linear",
            "velocity": m.velocity_mps.tolist(),
            "t_start": float(m.t_start),
            "t_stop": None if not np.isfinite(m.t_stop) else float(m.t_stop),
        }
    if isinstance(m, Waypoints):
        return {"type": "waypoints", "times": m.times.tolist(), "points": m.points.tolist()}
    if isinstance(m, Periodic):
        return {
            "type": "periodic",
            "amplitude": m.amplitude.tolist(),
            "period": float(m.period),
            "phase": float(m.phase),
        }
    return {"type": "unknown", "class": type(m).__name__}


def _finite_or_none(a) -> list:
    return [float(x) if np.isfinite(x) else None for x in np.asarray(a, float).ravel()]


def scene(scenario) -> dict:
    """What verify needs to rebuild the run: the arm's chain and bodies, the checked self
    pairs, the obstacles (shape, SOI, motion), the time grid. Lengths m, angles rad."""
    ctrl = scenario.controller
    robot = ctrl.robot
    ob = ctrl.obstacle_task
    return {
        "format": 1,
        "name": scenario.name,
        "source": str(getattr(scenario, "source", "")),
        "dt": float(scenario.dt),
        "duration": float(scenario.duration),
        "exact_below_m": float(ctrl.prm[L.P_DEXACT]),
        "robot": {
            "name": robot.name,
            "n": robot.n,
            "P": np.asarray(robot.P).tolist(),
            "axes": np.asarray(robot.axes).tolist(),
            "lower": _finite_or_none(robot.lower),
            "upper": _finite_or_none(robot.upper),
            "velocity": _finite_or_none(robot.velocity),
            "joint_names": list(robot.joint_names),
            "bodies": np.asarray(robot.bodies).tolist(),
            "self_pairs": np.asarray(ctrl.pairs).tolist(),
        },
        "obstacles": [
            {
                "name": o.name,
                "row": o.row.tolist(),
                "soi_row": o.soi_row.tolist(),
                "motion": _motion(o.motion),
            }
            for o in (ob.obstacles if ob is not None else [])
        ],
    }


def write_trace(result, path) -> Path:
    """``trace.npz``: the kept samples' frames, obstacle rows and critical points."""
    buf = io.BytesIO()
    np.savez_compressed(
        buf,
        t=result.columns["t"],
        frames=result.frames,
        obstacles=result.obstacles,
        obstacle_soi=result.obstacle_soi,
        critical=result.critical,
        stride=np.array(result.stride),
    )
    return atomic_write(path, buf.getvalue())


def solver_summary(result, scenario) -> dict:
    """The solver mode and, for the QP mode, how often and how much the hard limits were
    relaxed (m/s for a collision damper, rad/s for a joint), over every step taken."""
    ctrl = scenario.controller
    out: dict = {"solver": ctrl.solver}
    if ctrl.solver == "qp":
        relaxed = result.columns.get("relaxed", np.zeros(0))
        out["max_relaxed"] = float(result.stats.get("max", {}).get("relaxed", 0.0) or 0.0)
        out["relaxed_steps"] = int(np.count_nonzero(relaxed > 0))
        k = np.flatnonzero(relaxed > 0)
        out["first_relaxed_t_s"] = float(result.columns["t"][k[0]]) if k.size else None
        out["limits"] = [type(lim).__name__ for lim in ctrl.limits]
    return out


def write_run(
    result,
    scenario,
    out_dir,
    *,
    replay: bool = True,
    video: bool = False,
    log_written: bool = False,
) -> dict:
    """Write the run's files into out_dir (see the module docstring); ``log_written`` when
    :func:`run_logged` already streamed log.csv. Returns the summary."""
    import json

    from .plots import plot_run

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if not log_written:
        write_log(result, out / "log.csv")
    summary = run_summary(result, scenario)
    summary["title"] = scenario.title
    summary["units_of_weights"] = scenario.units
    summary.update(solver_summary(result, scenario))
    signals.checkpoint()
    write_summary(summary, out / "summary.json")
    signals.checkpoint()
    atomic_write(out / "scene.json", json.dumps(scene(scenario)))
    signals.checkpoint()
    write_trace(result, out / "trace.npz")
    signals.checkpoint()
    with signals.deferred():  # (a first signal here waits for the plots)
        plot_run(result, out, length_unit=scenario.units)
    if len(result) and (replay or video):
        data = replay_data(result, scenario.robot, scenario.title)
        if replay:
            from .replay import write_replay

            signals.checkpoint()
            with signals.deferred():
                write_replay(out / "replay.html", data)
        if video:
            from .video import write_video

            signals.checkpoint()
            target = out / ("replay.mp4" if shutil.which("ffmpeg") else "replay.gif")
            write_video(target, data)
            summary["video"] = target.name
    return summary
