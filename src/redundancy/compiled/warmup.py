"""First run: numba compiles the control kernels once and caches them next to the sources;
later runs load them in about a second. By default a first run does not wait for it:

* on ``import redundancy`` with a cold cache and a way to start a process,
  :func:`start_background` starts one that compiles every kernel the library calls from
  Python into the cache (:func:`compile_all`, about a minute), holding a lock file there so
  that other processes (a second script, Dask workers) wait for it instead of compiling too;
* until it is done, :func:`kernel` and :func:`call` hand out the same kernels run by the
  interpreter (:mod:`redundancy.compiled.interpreted`: same source, same buffers, about 2 ms
  a step instead of 7 us), with one line on stderr saying so, and the compiled kernels once
  the cache is complete, with a second line; the background process goes on if the program
  ends first, so the next run starts compiled.

``REDUNDANCY_FIRST_RUN=compile`` (the tests set it) waits for the compile instead, in this
process, as follows; so does a process that cannot start another:

* :func:`announce` prints one line to stderr, once per process, when the cache of the step
  kernel is missing, a progress line follows each of the three groups (leaf kernels, the
  distance kernel, the step: :func:`compile_leaves`, :func:`compiled_step`), and
  :func:`done` reports how long the compile took; a distance query before any controller
  says that it waits for, or compiles, the distance kernel;
* with a second core, :func:`start_background` (called on ``import redundancy``) compiles
  the distance kernel (GJK/EPA and the closed-form pairs: about a third of the compile CPU)
  in a child process, into the same cache, while this process goes on. Whoever needs the
  distance kernel first calls :func:`distance_ready`, which meanwhile compiles the step's
  other leaf kernels (kinematics, linear algebra, the QP solver) here, then waits for the
  child and loads its result from the cache instead of compiling it a second time.

Our design (numba has no parallel compile); docs/performance.md, "First run", has the
measurements. ``REDUNDANCY_BACKGROUND_COMPILE=0`` turns every child off (and so the
interpreted first steps).
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import os
import subprocess
import sys
import time
from pathlib import Path

_state = {"announced": False, "t0": 0.0, "dist": False}
_bg: dict = {"proc": None, "started": False}
_ENV = "REDUNDANCY_BACKGROUND_COMPILE"
_MODE = "REDUNDANCY_FIRST_RUN"  # "interpret" (default) or "compile"
# interpreted first steps: on while the background compile runs
_tw: dict = {"proc": None, "t0": 0.0, "next": 0.0, "said": False, "retried": False}
TWIN = False  # True while the interpreted kernels are on (a module global: one cheap check)
_COMPILE_ALL = "from redundancy.compiled.warmup import compile_all; compile_all()"


_HERE = Path(__file__).resolve().parent


@functools.cache
def _cache_dirs() -> list[Path]:
    """Where numba keeps this package's kernels, asked of numba's own cache locator (the
    ``__pycache__`` beside the sources, ``NUMBA_CACHE_DIR``, or a user-wide folder when the
    install is read-only): the layer's folder and its ``stages`` folder."""
    from .stages import _locate as stages_probe

    dirs = []
    for probe, folder in ((_locate, _HERE), (stages_probe, _HERE / "stages")):
        try:
            from numba.core.caching import CacheImpl

            for cls in CacheImpl._locator_classes:  # numba's own order
                loc = cls.from_function(probe, str(folder / "__init__.py"))
                if loc is not None:
                    dirs.append(Path(loc.get_cache_path()))
                    break
            else:
                dirs.append(folder / "__pycache__")
        except Exception:  # a numba without this (private) API: its default layout
            dirs.append(folder / "__pycache__")
    return dirs


def _locate() -> None:
    """A plain function of this folder: numba's locator is asked where its kernels go."""


def sources_stamp() -> str:
    """A hash of every source file of the compiled layer's kernels (not of this module
    nor of the interpreter's loader, which hold none)."""
    h = hashlib.sha1()
    for f in sorted(_HERE.rglob("*.py")):
        if f.parent == _HERE and f.name in ("warmup.py", "interpreted.py"):
            continue
        h.update(f.relative_to(_HERE).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def drop_stale_caches() -> int:
    """Delete the cached kernels when any source of the compiled layer changed since they
    were written; returns how many files went. numba re-checks a kernel's own file only, but
    a kernel's cached code holds its callees, inlined or linked, from other files too: after
    an edit of (or an update to) ``distance.py`` the cached step would still run the old
    distances. Called on ``import redundancy``; a few milliseconds."""
    stamp = sources_stamp()
    dirs = _cache_dirs()
    mark = dirs[0] / "redundancy-sources.sha1"
    try:
        if mark.read_text() == stamp:
            return 0
    except OSError:
        pass
    gone = 0
    for d in dirs:
        for f in [*d.glob("*.nbi"), *d.glob("*.nbc")]:
            try:
                f.unlink()
                gone += 1
            except OSError:
                pass
    try:
        dirs[0].mkdir(parents=True, exist_ok=True)
        mark.write_text(stamp)
    except OSError:  # a read-only install: numba then has no cache here either
        pass
    return gone


def _cached(pattern: str) -> bool:
    tag = f"py{sys.version_info.major}{sys.version_info.minor}"
    return any(any(d.glob(f"{pattern}-*.{tag}.nbi")) for d in _cache_dirs() if d.is_dir())


def cache_is_cold() -> bool:
    """True when no cached version of :func:`redundancy.compiled.step.step` exists."""
    return not _cached("step.step")


def _first_run_mode() -> str:
    """``REDUNDANCY_FIRST_RUN``: "interpret" (the default) or "compile"; any other value is
    said on stderr, naming the variable, and taken as the default."""
    mode = os.environ.get(_MODE, "interpret")
    if mode not in ("interpret", "compile"):
        _say(f"{_MODE} must be 'interpret' or 'compile', got {mode!r}; using 'interpret'")
        return "interpret"
    return mode


def start_background() -> bool:
    """On a cold cache: start the background compile of every kernel, and run interpreted
    until it is done (unless ``REDUNDANCY_FIRST_RUN=compile``); else start compiling the
    distance kernel in a child process when its cache is missing and a second core is there.
    True when a child was started. Called once, on ``import redundancy``."""
    if _bg["proc"] is not None or TWIN or os.environ.get(_ENV, "1") == "0":
        return False
    if _first_run_mode() == "interpret" and cache_is_cold():
        if _start_compile_all():
            return True
        if TWIN:
            return False  # another program's compile runs: interpreted until it is done
    if (os.cpu_count() or 1) < 2 or _cached("distance._pair_distance"):
        return False
    code = "from redundancy.compiled.warmup import distance_kernel; distance_kernel()"
    _bg["proc"] = _spawn(code, env={_ENV: "0"})  # the child must not start one of its own
    if _bg["proc"] is None:  # no child processes here: compile in this process when needed
        return False
    _bg["started"] = True
    return True


def _set_twin(on: bool) -> None:
    global TWIN
    TWIN = on


def _spawn(code: str, log: Path | None = None, env=None, **kw) -> subprocess.Popen | None:
    """``python -c code`` in the background, with this package first on its path (a program
    may have found it by sys.path alone) and ``env`` added; its stderr into ``log``."""
    env = dict(os.environ, **{_MODE: "compile"}, **(env or {}))  # a child never interprets
    root = str(_HERE.parents[1])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    try:
        err = open(log, "w") if log is not None else subprocess.DEVNULL  # noqa: SIM115
    except OSError:
        err = subprocess.DEVNULL
    try:
        return subprocess.Popen(
            [sys.executable, "-c", code],
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=err,
            **kw,
        )
    except OSError:  # no child processes here
        return None
    finally:
        if err is not subprocess.DEVNULL:
            err.close()  # the child has its own copy


def _start_child() -> subprocess.Popen | None:
    """The background compile, in a session of its own (this program's Ctrl-C does not
    stop it), its messages in the cache folder's ``redundancy-compile.log``."""
    return _spawn(_COMPILE_ALL, _lock_path().with_suffix(".log"), start_new_session=True)


def _lock_path() -> Path:
    return _cache_dirs()[0] / "redundancy-compile.lock"


def _compiling() -> bool:
    """True while some process holds the compile lock (False where flock is missing)."""
    try:
        import fcntl
    except ImportError:  # Windows: only our own child's exit tells
        return _tw["proc"] is not None and _tw["proc"].poll() is None
    try:
        with open(_lock_path(), "a") as f:
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                return True
            fcntl.flock(f, fcntl.LOCK_UN)
            return False
    except OSError:  # no cache folder to lock in: numba cannot cache either
        return False


def _start_compile_all() -> bool:
    """Start the background compile (none if another process's is running) and turn the
    interpreted kernels on; False, and nothing on, where no process can be started."""
    try:
        _lock_path().parent.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False  # a read-only install: no cache to fill, compile here as before
    proc = None
    if not _compiling():
        proc = _start_child()
        if proc is None:
            return False
    _tw.update(proc=proc, t0=time.perf_counter(), next=0.0)
    _set_twin(True)
    return proc is not None


def compile_all() -> None:
    """The background compile: every kernel the library calls from Python, with the
    library's own argument types (a controller with every task and limit, a short
    simulation, the robot's kinematics, the self-pair distances), into the cache, holding
    the compile lock. Its own import starts the distance kernel's child, as any compile."""
    lock = None
    try:
        import fcntl

        lock = open(_lock_path(), "a")
        fcntl.flock(lock, fcntl.LOCK_EX)
    except (ImportError, OSError):
        pass
    import numpy as np

    import redundancy as rd
    from redundancy.model.pairs import pair_distances

    robot = rd.robots.panda()  # the kinematics kernels
    q = robot.home.copy()
    T0 = robot.fk(q)
    robot.jacobian(q)
    robot.point_jacobian(q, robot.n, np.zeros(3))
    path = rd.Path.linear(T0[:3, 3], T0[:3, :3], T0[:3, 3] + [0.05, 0, 0], T0[:3, :3], 0.05)
    ball = rd.MovingObstacle(rd.geometry.Sphere([0.3, 0.4, 0.5], 0.07), soi_margin=0.03,
                             motion=rd.Linear([0.0, -0.2, 0.0]))  # fmt: skip
    tasks = [rd.PositionTask(path), rd.OrientationTask(path),
             rd.JointLimitTask(robot.lower, robot.upper), rd.ObstacleTask([ball]),
             rd.SelfCollisionTask()]  # fmt: skip
    # the leaf kernels, the distance kernel (its child), the step and update_obstacles'
    ctrl = rd.Controller(robot, tasks, rd.VariableDamping(0.5, 20.0), solver="qp")
    ctrl.update_obstacles(0.0)
    ctrl.step(q, 0.0)
    ctrl.move_obstacle(0, np.array([0.3, 0.4, 0.5]), np.array([0.0, -0.2, 0.0]))
    pair_distances(robot, q, robot.self_pairs)
    # READY is cached now: the interpreted processes switch; then what simulate() adds
    rd.simulate(ctrl, q, 0.03)
    if lock is not None:
        lock.close()


def _say_twin() -> None:
    if not _tw["said"]:
        _tw["said"] = True
        _say("first run: numba compiles the kernels in a background process (about a minute, "
             "once; later runs start in about a second); meanwhile the same kernels run in the "
             "interpreter, about 2 ms a step")  # fmt: skip


# what a controller and the robot call, compiled first by compile_all: once all are cached,
# an interpreted process switches (simulate's whole-run kernel follows; see run_pending)
READY = (
    "kinematics.frames_into",
    "kinematics.kinematics_into",
    "kinematics.point_jacobian_into",
    "step.step",
    "step.move_obstacle",
    "motion.move_all",
    "distance.prim_distance",
    "distance.batch_distance",
)


def _ready_cached() -> bool:
    return all(_cached(k) for k in READY)


def run_pending() -> bool:
    """True while a process compiles, so that simulate's whole-run kernel may not be
    cached yet: :meth:`redundancy.Controller.run_chunk` then steps one by one."""
    if not _tw["t0"]:
        return False  # this process never ran interpreted (the compile itself, the tests)
    return _tw["proc"] is not None and _tw["proc"].poll() is None or _compiling()


def _twin_ready() -> bool:
    """Poll the background compile (at most every 0.2 s); True once the compiled kernels
    can be used, turning the interpreted ones off for good."""
    now = time.perf_counter()
    if now < _tw["next"]:
        return False
    _tw["next"] = now + 0.2
    ready = _ready_cached()
    if not ready:
        proc = _tw["proc"]
        if proc is not None and proc.poll() is None:
            return False  # ours still runs (it may not hold the lock yet)
        if _compiling():
            return False  # another process's
        if not _tw["retried"]:
            _tw["retried"] = True  # the compile died (killed, out of memory): once more
            _tw["proc"] = _start_child()
            if _tw["proc"] is not None:
                return False
    _set_twin(False)
    if _tw["said"]:
        if not ready:
            _say("the background compile did not finish (its messages: "
                 f"{_lock_path().with_suffix('.log')}): compiling here, about a minute")
        else:
            _say(f"kernels compiled in the background in {now - _tw['t0']:.0f} s (cached); "
                 "compiled from here on")  # fmt: skip
    return True


def wait_compiled() -> None:
    """Wait for the compiled kernels: on a first run (an empty numba cache), block until
    the background compile has cached them, saying so once on stderr (about a minute);
    otherwise return at once. For a real-time loop, which should not start on the
    interpreted kernels (about 2 ms a step), and for batch jobs (``redundancy reproduce``, a
    sweep's client), which finish sooner when both cores compile first."""
    if interpreting():
        if not _tw["said"]:
            _tw["said"] = True
            _say("first run: waiting for numba to compile the kernels in a background process "
                 "(about a minute, once; later runs start in about a second) ...")  # fmt: skip
        while interpreting():
            time.sleep(0.2)


def interpreting() -> bool:
    """True while this process runs the interpreted kernels (a first run, compiling)."""
    return TWIN and not _twin_ready()


@functools.cache
def _compiled_module(mod: str):
    return importlib.import_module(f"redundancy.compiled.{mod}")


def kernel(mod: str, name: str):
    """``(fn, compiled)``: the kernel ``name`` of ``redundancy.compiled.<mod>`` to call from
    Python, compiled, or interpreted while the first run's background compile goes on."""
    if interpreting():
        from . import interpreted

        _say_twin()
        return functools.partial(interpreted.call, getattr(interpreted.module(mod), name)), False
    return getattr(_compiled_module(mod), name), True


def call(mod: str, name: str, *args):
    """Call the kernel ``name`` of ``redundancy.compiled.<mod>`` as :func:`kernel` picks it."""
    return kernel(mod, name)[0](*args)


def distance_kernel() -> None:
    """Compile (or load) the distance kernel: the child's whole job."""
    import numpy as np

    from .distance import prim_distance

    a = np.array([0.0, 0, 0, 0, 0, 0, 0, 0.1])
    prim_distance(a, a.copy(), np.zeros(10))


def leaf_kernels() -> None:
    """Compile (or load) the step's leaf kernels other than the distance kernel, with the
    argument types the step passes them (C-ordered float64 arrays, int64 counts), so the
    step's own compile finds them done."""
    import numpy as np

    from .kinematics import kinematics_into, point_row_into
    from .linalg import cholesky_solve, sym_eigvals
    from .qp import qp_workspace_size, solve_qp

    n = 2
    z1, z3 = np.zeros(n), np.zeros((n + 1, 4, 4))
    P = np.zeros((n + 1, 4, 4))
    P[:, 0, 0] = P[:, 1, 1] = P[:, 2, 2] = P[:, 3, 3] = 1.0
    axes = np.zeros((n, 3))
    axes[:, 2] = 1.0
    Z, O, J = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((6, n))
    kinematics_into(P, axes, z1.copy(), z1.copy(), z3, np.zeros((4, 4)), Z, O, J)
    point_row_into(Z, O, z1.copy(), 1, np.zeros(3), np.array([0.0, 0, 1]), 1.0, z1.copy())
    sym_eigvals(np.eye(n), z1.copy(), np.zeros(3 * n))
    cholesky_solve(np.eye(n), np.ones(n), z1.copy())
    nf, ni = qp_workspace_size(n, 1)
    solve_qp(
        np.eye(n), z1.copy(), -np.ones(n), np.ones(n), np.zeros((1, n)), -np.ones(1),
        np.ones(1), 0, z1.copy(), np.zeros(n + 1), np.zeros(nf), np.zeros(ni, np.int64), 50,
    )  # fmt: skip


def _say(text: str) -> None:
    print(f"redundancy: {text}", file=sys.stderr, flush=True)


def _progress(label: str) -> None:
    """One progress line of the first-run compile, with the time since :func:`announce`
    (only after it printed)."""
    if _state["t0"]:
        _say(f"  {label}: done at {time.perf_counter() - _state['t0']:.0f} s")


def distance_ready() -> None:
    """Before this process first needs the distance kernel: if the child is compiling it,
    compile the other leaf kernels meanwhile, then wait for it (at most 10 minutes; past
    that, or if it failed, this process compiles the kernel itself). A first distance query
    made before any controller says on stderr that it waits for (or compiles) the kernel."""
    if TWIN:
        return  # the background compile's; the interpreted kernels meanwhile
    proc = _bg["proc"]
    if proc is None:
        _distance_here()
        return
    _bg["proc"] = None
    _state["dist"] = True
    t0 = time.perf_counter()
    said = not _state["t0"] and proc.poll() is None  # a query before any controller
    if said:
        _say("compiling the distance kernel on the second core (first run only, about half a "
             "minute) ...")  # fmt: skip
    try:
        leaf_kernels()  # needed next anyway; meanwhile the child works
        _progress("1/3 kinematics, linear algebra, QP solver")
        proc.wait(timeout=600)
        _progress("2/3 distance kernel (GJK/EPA, on the second core)")
        if said:
            _say(f"distance kernel ready after {time.perf_counter() - t0:.0f} s (cached)")
    except subprocess.TimeoutExpired:
        proc.kill()
    except BaseException:  # Ctrl-C while waiting: do not leave the child behind
        proc.kill()
        raise


def _distance_here() -> None:
    """No child: the first distance query of a process, before any controller, on a cold
    cache, compiles the kernel here and says so (once per process)."""
    if _state["dist"]:
        return
    _state["dist"] = True
    if _state["t0"] or _cached("distance._pair_distance"):
        return  # inside the controller's announced compile (compile_leaves), or cached
    _say("compiling the distance kernel (first run only, about half a minute) ...")
    t0 = time.perf_counter()
    distance_kernel()
    _say(f"distance kernel compiled in {time.perf_counter() - t0:.0f} s (cached)")


def compile_leaves() -> None:
    """The first run's leaf kernels, before the step's own compile, each group reported on
    stderr: with the child, as :func:`distance_ready`; without it, here, one after the
    other (the step then finds them compiled)."""
    if _bg["proc"] is not None:
        distance_ready()
        return
    _state["dist"] = True
    leaf_kernels()
    _progress("1/3 kinematics, linear algebra, QP solver")
    distance_kernel()
    _progress("2/3 distance kernel (GJK/EPA)")


def compiled_step() -> None:
    """Report the end of the step's own compile."""
    _progress("3/3 the control step")


def announce() -> bool:
    """Print the first-run line if the kernels are not compiled yet; True when printed."""
    if _state["announced"]:
        return False
    _state["announced"] = True
    if interpreting():
        _say_twin()
        return False
    if not cache_is_cold():
        return False
    cores = "both cores" if _bg["started"] else "one core"
    print(
        f"redundancy: compiling the control kernels (first run only, about a minute on {cores}"
        ", longer on a busy machine; later runs start in about a second) ...",
        file=sys.stderr,
        flush=True,
    )
    _state["t0"] = time.perf_counter()
    return True


def done() -> None:
    """Report the compile time after an :func:`announce` that printed."""
    if _state["t0"]:
        dt = time.perf_counter() - _state["t0"]
        print(f"redundancy: kernels compiled in {dt:.0f} s (cached)", file=sys.stderr, flush=True)
        _state["t0"] = 0.0
