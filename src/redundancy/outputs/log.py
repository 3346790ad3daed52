"""A run's log: ``log.csv`` (one row per step, SI units) and ``summary.json``.

``log.csv`` is a CSV file: a header line, one row per step (numbers with 17 significant
digits, so they read back exactly, then the ``active`` constraints), and one last line that
says how the run ended:

* ``# complete: <steps> steps`` -- the run reached its end time;
* ``# stopped: <reason>`` -- it stopped early (interrupted, diverged, out of reach, a write
  error) and every row before the line is a step it took.

A file without either line was cut off (the process was killed, the disk filled up):
:func:`read_log` refuses it unless asked for what it holds (``allow_incomplete=True``).
:class:`LogWriter` writes the log as the run goes, :data:`~redundancy.simulation.LOG_CHUNK`
rows at a time, each chunk with one ``write`` system call that no signal of the CLI
interrupts (:func:`redundancy.outputs.signals.deferred`).
"""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path

import numpy as np

from ..exceptions import InputError
from . import signals

COMPLETE = "# complete"
STOPPED = "# stopped:"


def _row_text(block: np.ndarray, active) -> str:
    buf = io.StringIO()
    for row, tag in zip(block.tolist(), active, strict=True):
        buf.write(",".join(map(repr, row)))  # shortest text that reads back exactly
        buf.write(f",{tag}\n")
    return buf.getvalue()


def _one_line(reason: str) -> str:
    return " ".join(str(reason).split())


class LogWriter:
    """Writes ``log.csv`` as a run goes (the sink of :func:`redundancy.simulate`).

    Every method raises OSError (with the file name) when the file cannot be written; after
    a failed chunk the file is cut back to the last whole row and, if the disk takes it, ended
    with ``# stopped: cannot write ...``; otherwise it has no end marker (incomplete).
    """

    def __init__(self, path: str | Path, every: int = 1) -> None:
        """``every``: keep every ``every``-th step (0, every, 2 every, ...) and the last one,
        for runs whose full log would not fit on the disk (``redundancy run --log-every``);
        1 keeps them all."""
        if isinstance(every, bool) or not isinstance(every, int | np.integer) or every < 1:
            raise InputError(f"every: must be an integer >= 1, got {every!r}")
        self.path = Path(path)
        self.every = int(every)
        self.fd: int | None = None
        self.size = 0  # bytes of whole rows written
        self.rows = 0  # rows in the file
        self.steps = 0  # steps handed to it (rows when every == 1)
        self._last = None  # the last step seen, when not written yet (every > 1)
        self.finished = False
        self.failed: OSError | None = None

    def _write(self, data: bytes) -> None:
        view = memoryview(data)
        with signals.deferred():
            try:
                while view:
                    done = os.write(self.fd, view)
                    view = view[done:]
            except OSError as exc:
                self._fail(exc)
        self.size += len(data)

    def _fail(self, exc: OSError):
        err = OSError(exc.errno, exc.strerror or str(exc), str(self.path))
        self.failed = err
        try:  # cut the torn row off and say so, if the file system lets us
            os.ftruncate(self.fd, self.size)
            note = f"{STOPPED} cannot write {self.path}: {err.strerror}\n".encode()
            os.write(self.fd, note)
        except OSError:
            pass
        self.close()
        raise err from None

    def start(self, names: list[str]) -> None:
        """Create (or truncate) the file and write the header."""
        try:
            self.fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        except OSError as exc:
            raise OSError(exc.errno, exc.strerror, str(self.path)) from None
        self.ncols = len(names)
        self._write((",".join([*names, "active"]) + "\n").encode())

    def write(self, block: np.ndarray, active, first: int | None = None) -> None:
        """Append rows (m, ncols) and their active-constraint tags; ``first`` is the index
        of the block's first row, and rows this file already holds are skipped (so a write
        repeated after a signal never doubles a row)."""
        if self.fd is None:
            raise OSError(9, "the log is not open", str(self.path))
        skip = 0 if first is None else max(0, self.steps - int(first))
        active = list(active)[skip:]
        if not active:
            return
        block = np.asarray(block)[skip:]
        keep = slice(None)
        if self.every > 1:  # the steps k with k % every == 0; the last one at finish()
            keep = np.flatnonzero((self.steps + np.arange(len(active))) % self.every == 0)
            last = (block[-1].copy(), active[-1], self.steps + len(active) - 1)
        with signals.deferred():
            if self.every > 1:
                if len(keep):
                    self._write(_row_text(block[keep], [active[i] for i in keep]).encode())
                self._last = None if last[2] % self.every == 0 else last
            else:
                self._write(_row_text(block, active).encode())
            self.rows += len(active) if self.every == 1 else len(keep)
            self.steps += len(active)

    def finish(self, reason: str = "") -> None:
        """End the log with its marker: complete when ``reason`` is empty, else stopped."""
        if self.fd is None:
            return
        if self._last is not None:  # the run's last step is always in the log
            row, tag, _ = self._last
            with signals.deferred():
                self._write(_row_text(row[None, :], [tag]).encode())
                self.rows += 1
                self._last = None
        if reason:
            line = f"{STOPPED} {_one_line(reason)}\n"
        else:
            kept = f" (every {self.every}th step logged)" if self.every > 1 else ""
            line = f"{COMPLETE}: {self.steps} steps{kept}\n"
        self._write(line.encode())
        self.finished = True
        self.close()

    def close(self) -> None:
        if self.fd is not None:
            fd, self.fd = self.fd, None
            try:
                os.close(fd)
            except OSError:
                pass


def write_log(result, path: str | Path) -> Path:
    """Write ``log.csv`` from a finished :class:`~redundancy.simulation.SimResult` (the
    columns plus ``active``) with its end marker, under a temporary name renamed at the end.
    A result that keeps only every stride-th step writes those (see SimResult.stride)."""
    path = Path(path)
    cols = result.columns
    names = list(cols)
    block = np.column_stack([cols[c] for c in names]) if len(result) else np.zeros((0, 0))
    tmp = path.with_name(path.name + ".part")
    w = LogWriter(tmp)
    try:
        w.start(names)
        if len(result):
            w.write(block, list(result.active))
        w.steps = getattr(result, "steps", len(result))
        w.finish("" if result.completed else result.stop_reason)
        with signals.deferred():
            os.replace(tmp, path)
    finally:
        w.close()
        if tmp.exists():
            tmp.unlink()
    return path


class LogData(dict):
    """The columns of a log (name -> array) with how the run ended.

    Attributes:
        status: ``"complete"``, ``"stopped"`` or ``"incomplete"`` (no end marker).
        reason: the stop reason ('' unless stopped).
    """

    status: str = "complete"
    reason: str = ""

    @property
    def complete(self) -> bool:
        return self.status == "complete"


def read_log(path: str | Path, *, allow_incomplete: bool = False) -> LogData:
    """Read a ``log.csv`` back: numeric columns as float arrays, ``active`` as strings.

    A log without an end marker (``# complete`` or ``# stopped:``) was cut off: an
    InputError, unless ``allow_incomplete`` (then ``status == "incomplete"`` and a torn
    last row is dropped).
    """
    path = Path(path)
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a log written by redundancy (not UTF-8)") from None
    lines = text.splitlines()
    marker = next((ln for ln in reversed(lines) if ln.strip()), "")
    out = LogData()
    if marker.startswith(STOPPED):
        out.status, out.reason = "stopped", marker[len(STOPPED) :].strip()
    elif marker.startswith(COMPLETE):
        out.status = "complete"
    else:
        if not allow_incomplete:
            raise InputError(
                f"{path}: incomplete log (no '# complete' or '# stopped:' line at the end): "
                "the run was cut off"
            )
        out.status = "incomplete"
    rows = [r for r in csv.reader(lines) if r and not r[0].startswith("#")]
    if not rows:
        raise InputError(f"{path}: empty log (no header)")
    head, body = rows[0], rows[1:]
    if out.status == "incomplete":
        body = [r for r in body if len(r) == len(head)]
        if body:  # a torn last row may still have every field, the last one cut short
            try:
                [float(x) for x in body[-1][:-1]]
            except ValueError:
                body = body[:-1]
    bad = next((i for i, r in enumerate(body) if len(r) != len(head)), None)
    if bad is not None:
        raise InputError(f"{path}: row {bad + 2} has {len(body[bad])} fields, not {len(head)}")
    for i, name in enumerate(head):
        vals = [r[i] for r in body]
        if name == "active":
            out[name] = np.array(vals, dtype=object)
        else:
            try:
                out[name] = np.array(vals, float)
            except ValueError:
                raise InputError(f"{path}: column {name}: not numbers") from None
    return out


def joint_limit_passes(q_min, q_max, lower, upper, names=()) -> list[dict]:
    """Joints that went past a limit during a run: one dict per joint and side, with by how
    much (rad and deg). ``q_min``/``q_max`` (n,) are the extremes reached (rad)."""
    out = []
    for i, (lo, hi, a, b) in enumerate(zip(q_min, q_max, lower, upper, strict=True)):
        for side, depth, limit, reached in (("lower", a - lo, a, lo), ("upper", hi - b, b, hi)):
            if depth is not None and np.isfinite(depth) and depth > 0:
                out.append(
                    {
                        "joint": i + 1,
                        "name": names[i] if i < len(names) else f"q{i + 1}",
                        "side": side,
                        "limit_rad": float(limit),
                        "reached_rad": float(reached),
                        "by_rad": float(depth),
                        "by_deg": float(np.degrees(depth)),
                    }
                )
    return out


def run_summary(result, scenario=None) -> dict:
    """Headline numbers of a run (SI units). Extremes are over every step taken (the
    result's ``stats``), not only the kept samples."""
    c = result.columns
    stats = getattr(result, "stats", None) or {}

    def ext(name, which):
        if stats and name in stats.get(which, {}):
            v = stats[which][name]
            return None if v is None or np.isnan(v) else float(v)
        v = c[name][~np.isnan(c[name])] if name in c else np.array([])
        if not v.size:
            return None
        return float(v.max() if which == "max" else v.min())

    def mx(name):
        return ext(name, "max")

    def mn(name):
        return ext(name, "min")

    n = sum(1 for k in c if k.startswith("q") and k[1:].isdigit())
    steps = getattr(result, "steps", len(result))
    s = {
        "name": getattr(scenario, "name", ""),
        "steps": steps,
        "completed": result.completed,
        "stop_reason": result.stop_reason,
        "max_ep_norm_m": mx("ep_norm"),
        "final_ep_norm_m": float(c["ep_norm"][-1]) if len(result) else None,
        "max_eo_norm_rad": mx("eo_norm"),
        "final_eo_norm_rad": float(c["eo_norm"][-1]) if len(result) else None,
        "max_cond": mx("cond"),
        "max_cond_scaled": mx("cond_scaled"),
        "max_wv": mx("wv"),
        "min_dmin_obstacle_m": mn("dmin_obstacle"),
        "min_dmin_self_m": mn("dmin_self"),
        "max_qd_norm": mx("qd_norm"),
        "q_min_rad": [mn(f"q{i + 1}") for i in range(n)],
        "q_max_rad": [mx(f"q{i + 1}") for i in range(n)],
        "penetration": bool((mx("penetration") or 0.0) > 0) if steps else False,
    }
    robot = getattr(scenario, "robot", None)
    if robot is not None and steps:
        passes = joint_limit_passes(
            s["q_min_rad"], s["q_max_rad"], robot.lower, robot.upper, robot.joint_names
        )
        s["joint_limit_passes"] = passes
        s["max_joint_limit_pass_rad"] = max((p["by_rad"] for p in passes), default=0.0)
    return s


def atomic_write(path: str | Path, data: str | bytes) -> Path:
    """Write a whole file under a temporary name, then rename it: a reader (or a second
    Ctrl-C) never sees half of it. OSError names the file."""
    path = Path(path)
    tmp = path.with_name(path.name + ".part")
    raw = data.encode() if isinstance(data, str) else data
    try:
        with signals.deferred():
            with tmp.open("wb") as fh:
                fh.write(raw)
            os.replace(tmp, path)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def write_summary(summary: dict, path: str | Path) -> Path:
    """Write a summary dict as JSON (inf and NaN become null), atomically."""

    def clean(v):
        if isinstance(v, float) and not np.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [clean(x) for x in v]
        if isinstance(v, np.generic):
            return clean(v.item())
        return v

    return atomic_write(path, json.dumps(clean(summary), indent=2))
