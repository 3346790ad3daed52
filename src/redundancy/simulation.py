"""Kinematic simulation (Sec. 3.3.2.3): integrate the controller's q_dot with a fixed step.

    q_{k+1} = q_k + dt q_dot(q_k, t_k)       (explicit Euler, dt = 10 ms in the book)

The simulator drives the same compiled :class:`~redundancy.Controller` a robot would run.

Memory is bounded for any duration: the steps are gathered in chunks of :data:`LOG_CHUNK`
rows, each handed to an optional log sink (``redundancy run`` streams them to ``log.csv``,
see :class:`redundancy.outputs.log.LogWriter`), and the returned :class:`SimResult` keeps
every step of runs up to :data:`MAX_SAMPLES` steps, and every ``stride``-th step (plus the
last) of longer ones; min/max of every column over *all* steps are in ``SimResult.stats``.

A run that is interrupted (Ctrl-C, SIGTERM, SIGHUP under the CLI) or diverges keeps every
step logged so far and says where and why it stopped. Divergence (see :func:`divergence`):
non-finite rates; a joint rate above :data:`RATE_FACTOR` x the robot's speed limit
``robot.velocity`` (or above :data:`RATE_BOUND` rad/s for a joint without one); a step
dt |q_dot_i| above :data:`STEP_BOUND` rad; or a tracking error that grows without bound
(more than doubles in each of :data:`GROWTH_WINDOWS` consecutive windows of
:data:`GROWTH_WINDOW` s while above :data:`GROWTH_FLOOR`). Reference: docs/scenarios.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from ._validate import as_array, as_scalar
from .compiled import layout as L
from .controller import _STATUS, Controller
from .exceptions import DivergenceError, InputError

#: Steps a :class:`SimResult` keeps in full (about 2 kB each for a 7-joint arm with a few
#: obstacles); a longer run keeps every stride-th step and the last one.
MAX_SAMPLES = 100_000
#: Rows gathered before they are handed to the log sink (and the log file is written).
LOG_CHUNK = 1000
#: Most steps one run may take.
MAX_STEPS = 1_000_000_000
#: A joint rate above RATE_FACTOR x its speed limit (rad/s) is a diverged run.
RATE_FACTOR = 100.0
#: ... and above RATE_BOUND rad/s (about 160 turns per second) for a joint without a limit.
RATE_BOUND = 1e3
#: A step that turns a joint by more than STEP_BOUND rad (dt |q_dot_i|) is no integration of
#: a motion any more (dt = 10 s, say): the run has diverged.
STEP_BOUND = 1.0
#: Tracking-error growth test: window length (s), windows in a row, error floor (m or rad).
GROWTH_WINDOW = 0.1
GROWTH_WINDOWS = 5
GROWTH_FLOOR = 1e-3


@dataclass
class SimResult:
    """The log of a run.

    Attributes:
        columns: name -> array over the kept steps (see :func:`log_names`).
        frames: (T, n+1, 4, 4) world frames at each kept step (m).
        obstacles, obstacle_soi: (T, o, 8) world obstacle rows per kept step.
        desired: (T, 3) desired end-effector positions (m).
        critical: (T, c, 7) active critical-point pairs [pa, pb, h] (NaN rows when unused).
        active: per kept step, a ';'-joined list of the active constraints.
        completed: True when the run reached its end time.
        stop_reason: why it stopped early ('' when completed).
        steps: steps taken (rows of the full log); ``len(result)`` is the kept ones.
        stride: 1 when every step is kept, else the kept steps are 0, stride, 2 stride, ...
            and the last one.
        stats: ``{"min": {name: value}, "max": {...}}`` over every step taken (NaN ignored).
        write_error: the OSError of a log sink that failed (the run stopped there), or None.
    """

    columns: dict
    frames: np.ndarray
    obstacles: np.ndarray
    obstacle_soi: np.ndarray
    desired: np.ndarray
    critical: np.ndarray
    active: list = field(default_factory=list)
    completed: bool = True
    stop_reason: str = ""
    steps: int = -1
    stride: int = 1
    stats: dict = field(default_factory=dict)
    write_error: OSError | None = None

    def __post_init__(self) -> None:
        if self.steps < 0:
            self.steps = len(self)

    @property
    def t(self) -> np.ndarray:
        return self.columns["t"]

    def __len__(self) -> int:
        return len(self.columns["t"])


def log_names(n: int) -> list[str]:
    """The numeric columns of a run's log, in order, for an arm of ``n`` joints."""
    return (
        ["t"]
        + [f"q{i + 1}" for i in range(n)]
        + [f"qd{i + 1}" for i in range(n)]
        + [
            "px",
            "py",
            "pz",
            "ep_norm",
            "eo_norm",
            "cond",
            "wv",
            "cond_scaled",
            "sigma_min",
            "epx",
            "epy",
            "epz",
            "eox",
            "eoy",
            "eoz",
            "pdx",
            "pdy",
            "pdz",
            "dmin_obstacle",
            "dmin_self",
            "qd_norm",
            "n_active",
            "penetration",
            "relaxed",
            "n_limits",
            "levels_solved",
            "residual_0",
        ]
    )


_names = log_names  # (old private name)

# diagnostics copied into each row after t, q, q_dot: (first diag index, count)
_DIAG_SLICES = (
    (L.D_P, 3),
    (L.D_EPN, 1),
    (L.D_EON, 1),
    (L.D_COND, 1),
    (L.D_WV, 1),
    (L.D_CONDS, 1),
    (L.D_SMIN, 1),
    (L.D_EP, 3),
    (L.D_EO, 3),
    (L.D_PD, 3),
    (L.D_DOBS, 1),
    (L.D_DSELF, 1),
    (L.D_QDN, 1),
    (L.D_NACT, 1),
    (L.D_PEN, 1),
    (L.D_RELAX, 1),  # QP mode: largest relaxation of a hard limit (m/s or rad/s), else 0
    (L.D_NLIM, 1),  # QP mode: hard limits active at the solution, else 0
    (L.D_LSOLVED, 1),  # priority levels solved (1 with one level)
    (L.D_RES, 1),  # the first level's weighted rate residual
)


def rate_bounds(velocity: np.ndarray) -> np.ndarray:
    """Per-joint |q_dot| (rad/s) above which a run has diverged (see the module docstring)."""
    v = np.asarray(velocity, float)
    return np.where(np.isfinite(v) & (v > 0), RATE_FACTOR * v, RATE_BOUND)


class _Growth:
    """The tracking-error growth test: an error that more than doubles in each of
    GROWTH_WINDOWS consecutive windows, while above GROWTH_FLOOR, grows without bound."""

    def __init__(self, dt: float) -> None:
        self.every = max(1, int(round(GROWTH_WINDOW / dt)))
        self.window = self.every * dt
        self.dt = dt
        self.ref = np.full(2, np.nan)
        self.runs = np.zeros(2, dtype=int)

    def check(self, k: int, err: np.ndarray) -> int:
        """Feed step ``k``'s (|e_P|, |e_O|); the index of a diverging one, else -1."""
        if k % self.every:
            return -1
        grew = (err > 2.0 * self.ref) & (err > GROWTH_FLOOR)
        self.runs = np.where(grew, self.runs + 1, 0)
        self.ref = err.copy()
        hit = np.flatnonzero(self.runs >= GROWTH_WINDOWS)
        return int(hit[0]) if hit.size else -1


def divergence(qd: np.ndarray, bounds: np.ndarray, t: float, dt: float = 0.0) -> str:
    """The reason a step's rates ``qd`` (rad/s) with step ``dt`` (s) mean divergence, or ''."""
    if not np.all(np.isfinite(qd)):
        return f"diverged: non-finite joint rates at t={t:.3f} s"
    over = np.abs(qd) / bounds
    i = int(np.argmax(over))
    if over[i] > 1.0:
        return (
            f"diverged at t={t:.3f} s: |qd{i + 1}| = {abs(qd[i]):.3g} rad/s exceeds the "
            f"bound {bounds[i]:.3g} rad/s"
        )
    i = int(np.argmax(np.abs(qd)))
    if dt * abs(qd[i]) > STEP_BOUND:
        return (
            f"diverged at t={t:.3f} s: one step of dt = {dt:g} s turns joint {i + 1} by "
            f"{dt * abs(qd[i]):.3g} rad (more than {STEP_BOUND} rad): dt is too large"
        )
    return ""


class _Recorder:
    """Rows of a run: a chunk buffer for the log sink, the kept samples, running stats."""

    def __init__(self, controller: Controller, steps: int, max_samples: int, sink) -> None:
        n = controller.robot.n
        self.n = n
        self.names = log_names(n)
        self.sink = sink
        self.stride = max(1, math.ceil(steps / max_samples))
        cap = math.ceil(steps / self.stride) + 1
        o = controller.obst.shape[0]
        cmax = controller.crit.shape[0]
        self.o = o
        self.chunk = np.full((LOG_CHUNK, len(self.names)), np.nan)
        self.chunk_active: list[str] = []
        self.data = np.full((cap, len(self.names)), np.nan)
        self.frames = np.full((cap, n + 1, 4, 4), np.nan)
        self.obst = np.zeros((cap, o, 8))
        self.soi = np.zeros((cap, o, 8))
        self.crit = np.full((cap, cmax, 7), np.nan)
        self.active: list[str] = []
        self.kept = 0  # samples in data[:kept]
        self.taken = 0  # steps recorded
        self.written = 0  # steps handed to the sink
        self.didx = np.concatenate([np.arange(a, a + c) for a, c in _DIAG_SLICES])
        self.lo = np.full(len(self.names), np.nan)
        self.hi = np.full(len(self.names), np.nan)

    def record(self, k: int, t: float, q, qd, controller: Controller) -> None:
        """Step k's row; committed (counted) only once complete."""
        n = self.n
        row = self.chunk[k - self.written]
        row[0] = t
        row[1 : 1 + n] = q
        row[1 + n : 1 + 2 * n] = qd
        row[1 + 2 * n :] = controller.diag[self.didx]
        tags, crit_rows = [], []
        for con in controller.active():
            if con.kind == "joint":
                tags.append(f"joint{con.i + 1}")
            else:
                tags.append(f"{con.kind}:{con.i}-{con.j}")
                crit_rows.append((con.pa, con.pb, con.h))
        tag = ";".join(tags)
        # a step between kept ones goes to the next free slot, overwritten by the next kept
        # step: so the run's last step is always kept (see result())
        self._keep(self.kept, row, tag, crit_rows, controller)
        self.chunk_active.append(tag)
        self.kept += 1 if k % self.stride == 0 else 0
        self.taken = k + 1  # committed
        if self.taken - self.written == LOG_CHUNK:
            self.flush()

    def record_block(self, k0: int, rows, frames, obs, crits) -> None:
        """Steps k0 .. k0 + len(rows) - 1 from a compiled chunk (see
        :func:`redundancy.compiled.run.run_chunk`): the same bookkeeping as :meth:`record`."""
        m = rows.shape[0]
        tags, crit7 = _tags_and_points(crits)
        s = 0
        while s < m:  # up to the next flush of the sink's chunk
            e = min(m, s + LOG_CHUNK - (k0 + s - self.written))
            a, b = k0 + s - self.written, k0 + e - self.written
            self.chunk[a:b] = rows[s:e]
            self.chunk_active.extend(tags[s:e])
            if self.stride == 1:
                i0, i1 = self.kept, self.kept + (e - s)
                self.data[i0:i1] = rows[s:e]
                self.frames[i0:i1] = frames[s:e]
                if self.o:
                    self.obst[i0:i1] = obs[s:e, :, :8]
                    self.soi[i0:i1] = obs[s:e, :, 8:]
                self.crit[i0:i1] = crit7[s:e]
                del self.active[i0:]
                self.active.extend(tags[s:e])
                self.kept = i1
            else:
                for j in range(s, e):
                    i = self.kept
                    self.data[i] = rows[j]
                    self.frames[i] = frames[j]
                    if self.o:
                        self.obst[i], self.soi[i] = obs[j, :, :8], obs[j, :, 8:]
                    self.crit[i] = crit7[j]
                    if i < len(self.active):
                        self.active[i] = tags[j]
                    else:
                        self.active.append(tags[j])
                    self.kept += 1 if (k0 + j) % self.stride == 0 else 0
            self.last = k0 + e - 1
            self.taken = k0 + e
            if self.taken - self.written == LOG_CHUNK:
                self.flush()
            s = e

    def _keep(self, i: int, row, tag: str, crit_rows, controller: Controller) -> None:
        self.data[i] = row
        self.frames[i] = controller.frames  # computed by the step itself
        if self.o:
            self.obst[i] = controller.obst[:, L.O_REAL : L.O_REAL + 8]
            self.soi[i] = controller.obst[:, L.O_SOI : L.O_SOI + 8]
        self.crit[i] = np.nan
        for c, (pa, pb, h) in enumerate(crit_rows):
            self.crit[i, c, :3], self.crit[i, c, 3:6], self.crit[i, c, 6] = pa, pb, h
        if i < len(self.active):
            self.active[i] = tag
        else:
            self.active.append(tag)

    def flush(self) -> None:
        """Hand the rows gathered since the last flush to the sink; update the stats."""
        m = self.taken - self.written
        if m <= 0:
            return
        block = self.chunk[:m]
        self.lo = np.fmin(self.lo, np.fmin.reduce(block, axis=0))
        self.hi = np.fmax(self.hi, np.fmax.reduce(block, axis=0))
        if self.sink is not None:
            # the sink skips rows it already has (index >= its own count): a signal raised
            # at the end of a write (or in the middle of it) never loses or repeats a row
            self.sink.write(block, self.chunk_active[:m], self.written)
        self.written = self.taken
        self.chunk_active = []

    def result(self, stop: str, write_error) -> SimResult:
        # from the committed count only (a signal may land inside record()): the kept steps
        # 0, stride, ... below taken, and the last step in the next slot when not kept
        last = self.taken - 1
        k = 0 if self.taken == 0 else last // self.stride + 1 + (1 if last % self.stride else 0)
        self.active = (self.active + [""] * k)[:k]
        names = self.names
        cols = {name: self.data[:k, i].copy() for i, name in enumerate(names)}
        i = names.index("pdx")
        stats = {
            "min": {nm: float(v) for nm, v in zip(names, self.lo, strict=True)},
            "max": {nm: float(v) for nm, v in zip(names, self.hi, strict=True)},
        }
        return SimResult(
            columns=cols,
            frames=self.frames[:k],
            obstacles=self.obst[:k],
            obstacle_soi=self.soi[:k],
            desired=self.data[:k, i : i + 3].copy(),
            critical=self.crit[:k],
            active=self.active[:k],
            completed=stop == "",
            stop_reason=stop,
            steps=self.taken,
            stride=self.stride,
            stats=stats,
            write_error=write_error,
        )


def step_count(duration: float, dt: float) -> int:
    """Steps a run of ``duration`` s at ``dt`` s takes (the start and every dt to the end);
    a one-line error when dt exceeds the duration or makes more than MAX_STEPS."""
    T = as_scalar(duration, "duration", positive=True)
    h = as_scalar(dt, "dt", positive=True)
    if h > T:
        raise InputError(f"dt ({h} s) must not exceed the duration ({T} s)")
    ratio = T / h  # inf for a subnormal dt
    if not ratio < MAX_STEPS:
        raise InputError(
            f"dt: {h:g} s makes duration / dt = {ratio:.3g} steps: more than the "
            f"{MAX_STEPS:.0e} a run may take"
        )
    return int(round(ratio)) + 1


def _checked(controller, q0, duration, dt, max_position_error, max_samples):
    if not isinstance(controller, Controller):
        raise InputError(
            f"simulate needs a controller (redundancy.Controller), got {type(controller).__name__}"
        )
    q = as_array(q0, "q0", (controller.robot.n,)).copy()
    T = as_scalar(duration, "duration", positive=True)
    h = as_scalar(dt, "dt", positive=True)
    steps = step_count(T, h)
    if max_position_error is not None:
        max_position_error = as_scalar(max_position_error, "max_position_error", positive=True)
    if isinstance(max_samples, bool) or not isinstance(max_samples, int) or max_samples < 1:
        raise InputError(f"max_samples must be an integer >= 1, got {max_samples!r}")
    return q, h, steps, max_position_error


def simulate(
    controller: Controller,
    q0: ArrayLike,
    duration: float,
    dt: float = 0.01,
    *,
    max_position_error: float | None = None,
    progress: bool = False,
    log=None,
    max_samples: int = MAX_SAMPLES,
    compiled: bool = True,
    diagnostics: bool = True,
) -> SimResult:
    """Run ``controller`` from ``q0`` (rad) for ``duration`` s with step ``dt`` s.

    Args:
        max_position_error: stop with 'target out of reach' when |e_P| exceeds it (m);
            None never stops on the error.
        progress: show a progress bar (tqdm) when the run takes longer than about 1 s.
        log: a sink for the rows as the run goes (e.g.
            :class:`redundancy.outputs.log.LogWriter`): ``start(names)``; then every
            :data:`LOG_CHUNK` steps ``write(rows, active, first)``, ``first`` the index of
            the first row; then ``finish(reason)`` ('' when the run completed). An OSError
            from it stops the run (``SimResult.write_error``).
        max_samples: steps the result keeps in full (see :data:`MAX_SAMPLES`).
        diagnostics: log the condition number and the smallest self distance at every step
            (about half the step's cost on the REDIESTRO stand-in, 70 cylinder pairs); with
            False those columns are NaN / inf (or the self-collision task's distance).
        compiled: run in compiled chunks of :data:`RUN_CHUNK` steps (obstacle motions, step,
            Euler and logging in one call) when the obstacles move by scripted motions;
            False (or a motion of the user's own) runs the Python loop, the reference.
    """
    q, h, steps, max_err = _checked(controller, q0, duration, dt, max_position_error, max_samples)
    controller.dt = h  # the hard limits look one control period ahead
    controller.diagnostics = bool(diagnostics)  # cond and dmin_self in every row
    bounds = rate_bounds(controller.robot.velocity)
    screen = np.maximum(1.0 / bounds, h / STEP_BOUND)
    growth = _Growth(h)
    rec = _Recorder(controller, steps, max_samples, log)
    bar = None
    stop = ""
    write_error = None
    k = 0
    d = controller.diag
    try:
        if log is not None:
            log.start(rec.names)
        if progress:
            bar = _progress_bar(controller, q, steps)
        ran = None
        if compiled:
            ran = _run_compiled(controller, q, h, steps, rec, bar, bounds, screen, growth, max_err)
        for k in range(steps if ran is None else 0):
            t = k * h
            controller.update_obstacles(t)
            try:
                qd = controller.step(q, t)
            except DivergenceError as exc:
                stop = str(exc)
                break
            rec.record(k, t, q, qd, controller)
            stop = _stop_reason(qd, screen, bounds, t, d, max_err, growth, k)
            if stop:
                break
            q += h * qd
            if bar is not None:
                bar.update(1)
        if ran is not None:
            stop = ran
    except KeyboardInterrupt as exc:
        name = getattr(exc, "name", "SIGINT")
        name = "Ctrl-C" if name == "SIGINT" else name
        stop = f"interrupted ({name}) at t={rec.taken * h:.3f} s"
    except OSError as exc:
        write_error, stop = exc, f"cannot write {exc.filename}: {exc.strerror or exc}"
    finally:
        if bar is not None:
            bar.close()
    write_error = _finish(rec, log, stop, write_error)
    if write_error is not None and not stop:
        stop = f"cannot write {write_error.filename}: {write_error.strerror or write_error}"
    result = rec.result(stop, write_error)
    warn_limits(result)
    return result


def warn_limits(result: SimResult) -> None:
    """One :class:`~redundancy.exceptions.LimitWarning` per run when a hard limit was
    relaxed or a pair penetrated, with the numbers (over every step taken), so that a run
    whose floors gave way is never reported as a clean ``completed`` in silence."""
    import warnings

    from .exceptions import LimitWarning

    lo, hi = result.stats.get("min", {}), result.stats.get("max", {})
    said = []
    relax = hi.get("relaxed", 0.0)
    if np.isfinite(relax) and relax > 0.0:
        said.append(f"hard limits relaxed (largest {relax:.3g} m/s or rad/s)")
    dob, dse = lo.get("dmin_obstacle", np.inf), lo.get("dmin_self", np.inf)
    if dob < 0.0 or dse < 0.0:
        parts = [f"{name} {1e3 * d:.1f} mm" for name, d in (("obstacle", dob), ("self", dse))
                 if d < 0.0]  # fmt: skip
        said.append("the arm penetrated (" + ", ".join(parts) + ")")
    if said:
        warnings.warn("; ".join(said) + " during the run", LimitWarning, stacklevel=3)


_KINDS = {L.C_OBST: "obstacle", L.C_SELF: "self"}
_TAGS: dict[bytes, str] = {}  # active-set tags by the (kind, i, j) rows they come from


def _tags_and_points(crits: np.ndarray) -> tuple[list[str], np.ndarray]:
    """The ``active`` tag of each step of a compiled chunk and its critical points
    [pa, pb, h] (obstacle and self rows only, in order; NaN rows when unused). The step logs
    joint rows first, then obstacle rows, then self rows, each block contiguous."""
    from .compiled.run import critical_points

    m, cmax = crits.shape[0], crits.shape[1]
    n_act = np.count_nonzero(crits[:, :, 0] >= 0, axis=1)
    crit7 = np.empty((m, cmax, 7))
    critical_points(crits, m, crit7)
    tags = [""] * m
    for s in np.flatnonzero(n_act):
        key = crits[s, : n_act[s], :3].tobytes()
        tag = _TAGS.get(key)
        if tag is None:
            parts = []
            for r in crits[s, : n_act[s]]:
                k = int(r[0])
                if k == L.C_JL:
                    parts.append(f"joint{int(r[1]) + 1}")
                else:
                    parts.append(f"{_KINDS[k]}:{int(r[1])}-{int(r[2])}")
            tag = ";".join(parts)
            if len(_TAGS) < 100_000:
                _TAGS[key] = tag
        tags[s] = tag
    return tags, crit7
_DSL = np.array(_DIAG_SLICES, dtype=np.int64)
#: Steps per compiled call of a run (between two calls Python sees Ctrl-C and the log).
RUN_CHUNK = 250


def _run_compiled(controller, q, h, steps, rec, bar, bounds, screen, growth, max_err):
    """The run in compiled chunks; returns the stop reason ('' when it completed), or None
    when the controller cannot run compiled (an obstacle with a motion of the user's own)."""
    n = controller.robot.n
    width = len(rec.names)
    o = controller.obst.shape[0]
    cmax = controller.crit.shape[0]
    m = min(RUN_CHUNK, steps)
    rows = np.full((m, width), np.nan)
    frames = np.zeros((m, n + 1, 4, 4))
    obs = np.zeros((m, o, 16))
    crits = np.zeros((m, cmax, L.CRIT))
    dd = np.zeros(L.DIAG)
    i_ep, i_eo = rec.names.index("ep_norm"), rec.names.index("eo_norm")
    k = 0
    while k < steps:
        c = min(m, steps - k)
        got = controller.run_chunk(q, k, c, h, _DSL, rows, frames, obs, crits)
        if got is None:
            return None
        done, status = got
        # the Python loop's checks, on the recorded rows: the first that stops the run
        stop, upto = "", done
        qd_all = rows[:done, 1 + n : 1 + 2 * n]
        bad = ~(np.max(np.abs(qd_all) * screen, axis=1) <= 1.0)  # (NaN is bad too)
        if max_err is not None:
            bad |= rows[:done, i_ep] > max_err
        bad |= (k + np.arange(done)) % min(growth.every, 2**62) == 0  # the growth test steps
        for s in np.flatnonzero(bad):
            dd[L.D_EPN], dd[L.D_EON] = rows[s, i_ep], rows[s, i_eo]
            qd = rows[s, 1 + n : 1 + 2 * n]
            stop = _stop_reason(qd, screen, bounds, (k + s) * h, dd, max_err, growth, k + int(s))
            if stop:
                upto = int(s) + 1
                break
        rec.record_block(k, rows[:upto], frames[:upto], obs[:upto], crits[:upto])
        if bar is not None:
            bar.update(upto)
        if stop:
            return stop
        if status:
            t = (k + done) * h
            return f"step at t={t:.4f} s: {_STATUS.get(status, status)}"
        k += done
    return ""


def _progress_bar(controller: Controller, q, steps: int):
    from tqdm import tqdm

    try:  # compile (or load) the kernel first, so the bar's rate means something
        controller.update_obstacles(0.0)
        controller.step(q, 0.0)
    except DivergenceError:
        pass  # reported by the loop
    return tqdm(total=steps, unit="step", delay=1.0, leave=False)


def _stop_reason(qd, screen, bounds, t: float, d, max_err, growth: _Growth, k: int) -> str:
    """Why the run stops after step k (its row is logged), or ''. ``screen`` (n,) is per
    joint max(1 / bound, dt / STEP_BOUND): max |q_dot| * screen <= 1 means no divergence."""
    if max_err is not None and d[L.D_EPN] > max_err:
        return (
            f"target out of reach at t={t:.3f} s: position error {d[L.D_EPN]:.3f} m > {max_err} m"
        )
    if not np.max(np.abs(qd) * screen) <= 1.0:  # (NaN fails it too)
        return divergence(qd, bounds, t, growth.dt)
    if k % growth.every:
        return ""
    i = growth.check(k, np.array([d[L.D_EPN], d[L.D_EON]]))
    if i >= 0:
        what = ("position error |e_P|", "orientation error |e_O|")[i]
        return (
            f"diverged at t={t:.3f} s: the {what} more than doubled in each of "
            f"{GROWTH_WINDOWS} windows of {growth.window:.3g} s"
        )
    return ""


def _finish(rec: _Recorder, log, stop: str, write_error):
    """Flush the last rows and end the log with its marker; the first write error."""
    from contextlib import suppress

    if write_error is None:
        try:
            rec.flush()
        except OSError as exc:
            write_error = exc
            stop = stop or f"cannot write {exc.filename}: {exc.strerror or exc}"
        except KeyboardInterrupt:  # (a signal in the middle of the flush: not logged)
            pass
    if log is not None:
        with suppress(OSError):  # the log then has no end marker: it reads as incomplete
            if write_error is None:
                log.finish(stop)
            else:
                log.finish(
                    f"cannot write {write_error.filename}: {write_error.strerror or write_error}"
                )
    return write_error
