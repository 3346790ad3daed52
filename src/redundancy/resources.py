"""What a run will need of the machine, checked before it is taken: the step's workspace in
memory, a log's room on disk.

A run that cannot fit is refused with one line giving the size and the limit, instead of a
``MemoryError`` traceback from numpy or a log cut short by a full disk.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from .exceptions import ResourceError

GIB = 1024.0**3


def gib(nbytes: float) -> str:
    """A size for a message: GiB to 0.1 (MiB below 0.1 GiB)."""
    return f"{nbytes / GIB:.1f} GiB" if nbytes >= 0.1 * GIB else f"{nbytes / 1024**2:.1f} MiB"


def available_memory() -> int | None:
    """Bytes of memory a new allocation can take without swapping: Linux's ``MemAvailable``
    (free memory plus reclaimable caches), else the free physical pages; ``None`` where
    neither is known (then nothing is refused)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, OSError, ValueError):
        return None


def check_workspace(nbytes: int, bodies: int, obstacles: int, pairs: int, solver: str) -> None:
    """Refuse a controller whose packed step buffers (``nbytes``) exceed the memory
    available. Under ``solver="qp"`` the relaxed QP is dense in one slack per collision row
    (bodies x obstacles + self pairs), so its scratch grows with the square of the rows."""
    avail = available_memory()
    if avail is None or nbytes <= avail:
        return
    qp = solver == "qp"
    why = f", dense in its {bodies * obstacles + pairs} rows under solver='qp'" if qp else ""
    raise ResourceError(
        f"obstacles: {obstacles} on {bodies} bodies need a {gib(nbytes)} step workspace{why}; "
        f"{gib(avail)} of memory is available (use fewer obstacles"
        + (", or solver='wdls')" if qp else ")")
    )


def free_disk(path: str | os.PathLike) -> int:
    """Free bytes on the file system that holds ``path`` (or its nearest existing parent)."""
    p = Path(path).resolve()
    while not p.exists() and p != p.parent:
        p = p.parent
    return shutil.disk_usage(p).free


#: Bytes a log row takes per column, about: numbers are written with 17 significant digits
#: (``repr``), 17-23 characters and a comma; the ``active`` tags add a few more.
LOG_BYTES_PER_COLUMN = 20


def log_bytes(steps: int, columns: int, every: int = 1) -> int:
    """About how many bytes ``log.csv`` takes for ``steps`` steps of ``columns`` columns,
    keeping every ``every``-th step."""
    rows = -(-int(steps) // int(every)) + 1
    return rows * (columns + 1) * LOG_BYTES_PER_COLUMN


def check_log_room(path: str | os.PathLike, steps: int, columns: int, every: int = 1) -> None:
    """Refuse a run whose log would not fit in the free space of ``path``'s file system,
    naming the size, the free space and a ``--log-every`` that would fit (in half of it)."""
    need = log_bytes(steps, columns, every)
    free = free_disk(path)
    if need <= free:
        return
    fit = next(
        (e for e in (10, 100, 1000, 10_000, 100_000) if log_bytes(steps, columns, e) <= free / 2),
        None,
    )
    at = f" at --log-every {every}" if every > 1 else ""
    hint = f"keep every {fit}th step with --log-every {fit}, or " if fit and fit > every else ""
    raise ResourceError(
        f"log.csv: {steps} steps need about {gib(need)} of log{at}; {gib(free)} is free in "
        f"{path} ({hint}shorten the run or raise dt)"
    )
