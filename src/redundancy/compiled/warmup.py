"""First run: numba compiles the control kernels once and caches them next to the sources;
later runs load them in about a second. Two things make the first run bearable:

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
measurements. ``REDUNDANCY_BACKGROUND_COMPILE=0`` turns the child off.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import time
from pathlib import Path

_state = {"announced": False, "t0": 0.0, "dist": False}
_bg: dict = {"proc": None, "started": False}
_ENV = "REDUNDANCY_BACKGROUND_COMPILE"


_HERE = Path(__file__).resolve().parent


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
    """A hash of every source file of the compiled layer."""
    h = hashlib.sha1()
    for f in sorted(_HERE.rglob("*.py")):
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


def start_background() -> bool:
    """Start compiling the distance kernel in a child process when its cache is missing and
    a second core is there; True when started. Called once, on ``import redundancy``."""
    if _bg["proc"] is not None or os.environ.get(_ENV, "1") == "0":
        return False
    if (os.cpu_count() or 1) < 2 or _cached("distance._pair_distance"):
        return False
    env = dict(os.environ, **{_ENV: "0"})  # the child must not start one of its own
    code = "from redundancy.compiled.warmup import distance_kernel; distance_kernel()"
    try:
        _bg["proc"] = subprocess.Popen(
            [sys.executable, "-c", code],
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    except OSError:  # no child processes here: compile in this process when needed
        return False
    _bg["started"] = True
    return True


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
