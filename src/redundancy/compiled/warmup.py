"""First run: numba compiles the control kernels once (about a minute on 2 cores) and caches
them next to the sources; later runs load them in well under a second. So that a first run
is not a silent minute, :func:`announce` prints one line to stderr, once per process, when
the cache of the step kernel is missing, and :func:`done` reports how long it took."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

_state = {"announced": False, "t0": 0.0}


def cache_is_cold() -> bool:
    """True when no cached version of :func:`redundancy.compiled.step.step` exists."""
    tag = f"py{sys.version_info.major}{sys.version_info.minor}"
    roots = [Path(__file__).resolve().parent / "__pycache__"]
    if os.environ.get("NUMBA_CACHE_DIR"):
        roots = [Path(os.environ["NUMBA_CACHE_DIR"])]
    pattern = f"step.step-*.{tag}.nbi"
    return not any(any(r.rglob(pattern)) for r in roots if r.is_dir())


def announce() -> bool:
    """Print the first-run line if the kernels are not compiled yet; True when printed."""
    if _state["announced"]:
        return False
    _state["announced"] = True
    if not cache_is_cold():
        return False
    print(
        "redundancy: compiling the control kernels (first run only, about a minute on 2 "
        "cores, longer on a busy machine; later runs start in about a second) ...",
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
