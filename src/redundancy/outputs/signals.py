"""SIGINT, SIGTERM and SIGHUP for the command line: stop the run, never cut a file in half.

:func:`handled` installs one handler for the three signals (and restores the previous ones
on exit). The first signal raises :class:`Interrupted` (a ``KeyboardInterrupt``) where the
program is, unless it is inside :func:`deferred` (a file being written): then it is raised
when that block ends. Every later signal is held until :func:`checkpoint` (called between
output files), so a run stopped by one signal still writes its log marker and summary, and a
second Ctrl-C skips the remaining files without cutting the one being written. A third
signal ends the process at once (exit 128 + signal number); the log then has no end marker
and reads as incomplete. Without :func:`handled` (the Python API) nothing changes:
Ctrl-C is Python's KeyboardInterrupt.
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager

SIGNALS = tuple(getattr(signal, s) for s in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, s))


class Interrupted(KeyboardInterrupt):
    """A stop requested by a signal; ``signum`` is its number, ``name`` e.g. ``'SIGTERM'``."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        self.signum = int(signum)
        self.name = signal.Signals(self.signum).name
        super().__init__(self.name)

    @property
    def exit_code(self) -> int:
        """The shell's convention: 128 + the signal number (130 for Ctrl-C)."""
        return 128 + self.signum


#: The modules ``python -m`` runs as the command line (the console script is ``redundancy``).
CLI_MODULES = ("redundancy", "redundancy.cli", "redundancy.__main__")


def _is_command_line() -> bool:
    """Whether this process is the ``redundancy`` command (console script or ``python -m``)."""
    if sys.argv and os.path.basename(sys.argv[0]) == "redundancy":
        return True
    argv = list(getattr(sys, "orig_argv", ()))  # during ``-m``'s import, sys.argv[0] is "-m"
    return "-m" in argv[:-1] and argv[argv.index("-m") + 1] in CLI_MODULES


def _startup_handler(signum, frame) -> None:
    os.write(2, f"error: interrupted: {signal.Signals(signum).name}\n".encode())
    os._exit(128 + signum)  # nothing is written yet: no cleanup to do


def guard_startup() -> None:
    """For the command line only: Ctrl-C while the package imports numpy and numba (the
    first second) exits 130 with one line, as :func:`handled` does later, instead of a
    traceback. The Python API keeps Python's KeyboardInterrupt."""
    import threading

    if _is_command_line() and threading.current_thread() is threading.main_thread():
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            signal.signal(signal.SIGINT, _startup_handler)


_state = {"installed": False, "depth": 0, "count": 0, "pending": 0, "first": 0, "raised": False}


def _handler(signum, frame) -> None:
    _state["count"] += 1
    _state["first"] = _state["first"] or signum
    if _state["count"] >= 3:
        os._exit(128 + signum)  # the user insists: no cleanup (see the module docstring)
    if _state["depth"] > 0 or _state["raised"]:
        _state["pending"] = signum
        return
    _state["raised"] = True
    raise Interrupted(signum)


@contextmanager
def handled() -> Iterator[None]:
    """Install the handler for SIGINT, SIGTERM and SIGHUP while the block runs."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield  # signal.signal works in the main thread only
        return
    old = {s: signal.getsignal(s) for s in SIGNALS}
    _state.update(installed=True, depth=0, count=0, pending=0, first=0, raised=False)
    for s in SIGNALS:
        signal.signal(s, _handler)
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)
        _state.update(installed=False, depth=0, count=0, pending=0, first=0, raised=False)


@contextmanager
def deferred() -> Iterator[None]:
    """A block no signal interrupts (a file being written); a signal that arrives inside it
    is raised when the block ends."""
    _state["depth"] += 1
    try:
        yield
    finally:
        _state["depth"] -= 1
    if _state["depth"] == 0 and _state["pending"] and not _state["raised"]:
        # the first stop request: raise it now, even when a second signal came during the
        # same write (that one stays held for checkpoint(): skip the remaining files)
        signum = _state["pending"]
        if _state["count"] < 2:
            _state["pending"] = 0
        _state["raised"] = True
        raise Interrupted(signum)


def checkpoint() -> None:
    """Raise a held signal (between two output files)."""
    if _state["pending"] and _state["depth"] == 0:
        signum, _state["pending"] = _state["pending"], 0
        _state["raised"] = True
        raise Interrupted(signum)


def received() -> int:
    """How many signals arrived since :func:`handled` began."""
    return _state["count"]


def first() -> int:
    """The number of the first signal received under :func:`handled` (0 for none)."""
    return _state["first"]
