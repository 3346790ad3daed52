"""Run a sweep's runs: in this process, or on Dask (a LocalCluster we start, or an
existing scheduler), in chunks, appending each finished chunk to the store.

Only run dicts (scenario documents) travel to the workers and only rows of metrics come
back. ``run_one(scenario, seed) -> row`` is the unit of work; a faster one (e.g. a whole
run in one compiled call) can be passed as ``run_fn`` without touching the rest.
"""

from __future__ import annotations

import copy
import math
import re
import time
from collections.abc import Callable

import numpy as np

from ..exceptions import InputError

RunFn = Callable[..., dict]

# Target compute time of one chunk (s): the per-task overhead of Dask (a few ms) is then
# well under 1 % of it, and an interrupt loses at most this much work per worker.
CHUNK_SECONDS = 2.0


def metrics(result, scenario) -> dict:
    """One row of metrics of a finished simulation (SI units). Extremes come from the
    result's ``stats`` (over every step) when it has them, else from its columns."""
    c = result.columns
    stats = getattr(result, "stats", None) or {}
    kept = len(result)

    def agg(name: str, kind: str) -> float:
        v = stats.get(kind, {}).get(name)
        if v is None and name in c and kept:
            x = c[name][np.isfinite(c[name])]
            v = (x.min() if kind == "min" else x.max()) if x.size else None
        return float(v) if v is not None and np.isfinite(v) else math.nan

    def last(name: str) -> float:
        return float(c[name][-1]) if kept else math.nan

    # smallest distance to a limit over the run: per joint, min q - lower and upper - max q
    lo, hi = np.asarray(scenario.robot.lower), np.asarray(scenario.robot.upper)
    margins = [
        min(agg(f"q{i + 1}", "min") - lo[i], hi[i] - agg(f"q{i + 1}", "max"))
        for i in range(scenario.robot.n)
        if np.isfinite(lo[i]) and np.isfinite(hi[i])
    ]
    margins = [m for m in margins if np.isfinite(m)]
    pen = c["penetration"] if kept else np.zeros(0)
    return {
        "min_obstacle_distance": agg("dmin_obstacle", "min"),
        "min_self_distance": agg("dmin_self", "min"),
        "penetration": bool(agg("penetration", "max") > 0),
        "penetration_steps": int(np.nansum(pen)),  # of the kept steps (all, up to 1e5)
        "max_ep_norm": agg("ep_norm", "max"),
        "final_ep_norm": last("ep_norm"),
        "max_eo_norm": agg("eo_norm", "max"),
        "final_eo_norm": last("eo_norm"),
        "max_qd_norm": agg("qd_norm", "max"),
        "joint_limit_margin": min(margins) if margins else math.nan,
        "steps": int(getattr(result, "steps", kept)),
        "completed": bool(result.completed),
        "stop_reason": result.stop_reason,
    }


def run_one(scenario: dict, seed: int, base_dir: str = ".") -> dict:
    """Build the scenario document with the scenario loader, simulate it, return its
    metrics. ``seed`` is unused today (runs are deterministic) and kept for the interface."""
    import warnings

    from ..exceptions import LimitWarning
    from ..scenario import build_scenario

    sc = build_scenario(copy.deepcopy(scenario), base_dir)
    with warnings.catch_warnings():  # the metrics hold the penetration and relaxation
        warnings.simplefilter("ignore", LimitWarning)
        return metrics(sc.run(), sc)


_FAILED = {
    "min_obstacle_distance": math.nan,
    "min_self_distance": math.nan,
    "penetration": False,
    "penetration_steps": 0,
    "max_ep_norm": math.nan,
    "final_ep_norm": math.nan,
    "max_eo_norm": math.nan,
    "final_eo_norm": math.nan,
    "max_qd_norm": math.nan,
    "joint_limit_margin": math.nan,
    "steps": 0,
    "completed": False,
    "stop_reason": "",
}


def run_chunk(runs: list[dict], run_fn: RunFn = run_one) -> list[dict]:
    """Run each run dict; a run that raises is a row with status 'failed' and its reason."""
    rows = []
    for run in runs:
        t0 = time.perf_counter()
        try:
            m, status, error = run_fn(run["scenario"], run["seed"], run["base_dir"]), "ok", ""
        except Exception as exc:  # a failing run is a result, not the sweep's end
            m, status, error = dict(_FAILED), "failed", f"{type(exc).__name__}: {exc}"
        row = {k: run[k] for k in ("key", "index", "seed", "sample", "repeat")}
        row.update(run["values"])
        row.update(m)
        row.update(status=status, error=error, wall_time=time.perf_counter() - t0)
        rows.append(row)
    return rows


def warm(scenario: dict, base_dir: str) -> float:
    """Compile (or load from numba's on-disk cache) the kernels with a 1-step run of
    ``scenario``, then time one full run (s). Called in the client before the workers
    start, so the workers load the cache instead of compiling; on a first run it waits for
    the background compile (not timing the interpreted kernels)."""
    from ..compiled import warmup

    warmup.wait_compiled()
    warm_worker(scenario, base_dir)
    t0 = time.perf_counter()
    try:
        run_one(scenario, 0, base_dir)
    except Exception:  # the base need not be a valid run; its runs say why
        return 0.05  # a guess for the chunk size
    return time.perf_counter() - t0


def warm_worker(scenario: dict, base_dir: str) -> float:
    """A 1-step run of ``scenario`` that loads (or compiles) the kernels; seconds taken."""
    t0 = time.perf_counter()
    try:
        from ..scenario import build_scenario

        doc = copy.deepcopy(scenario)
        doc["duration"] = doc.get("dt", 0.01)
        build_scenario(doc, base_dir).run()
    except Exception:  # a run that fails is reported by its chunk
        pass
    return time.perf_counter() - t0


def chunk_size(n_runs: int, n_workers: int, seconds_per_run: float) -> int:
    """Runs per chunk: about CHUNK_SECONDS of compute, and at least 4 chunks per worker
    (load balance) when there are enough runs."""
    by_time = max(1, int(CHUNK_SECONDS / max(seconds_per_run, 1e-6)))
    by_balance = max(1, math.ceil(n_runs / (4 * max(n_workers, 1))))
    return min(by_time, by_balance)


def chunks(runs: list[dict], size: int) -> list[list[dict]]:
    return [runs[i : i + size] for i in range(0, len(runs), size)]


def connect(
    address: str, source: str = "--scheduler", timeout: float = 3.0, worker_timeout: float = 30.0
):
    """A Client on an existing scheduler (tcp:// or tls://). A malformed address or
    nothing listening is a one-line error after at most ``timeout`` s."""
    import socket

    from distributed import Client

    m = re.fullmatch(r"(?:(tcp|tls)://)?\[?([^\[\]/]+?)\]?:(\d{1,5})/?", address.strip())
    if not m:
        raise InputError(f"{source}: not a scheduler address like tcp://host:8786, got {address!r}")
    host, port = m.group(2), int(m.group(3))
    try:  # a plain TCP probe fails at once on a refused port, unlike Client's retries
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        raise InputError(f"{source} {address}: no scheduler listening ({why})") from None
    try:
        client = Client(address, timeout=f"{timeout}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"{source} {address}: no Dask scheduler answered ({msg})") from None
    try:  # a scheduler without workers would leave the sweep waiting forever
        client.wait_for_workers(1, timeout=worker_timeout)
    except (TimeoutError, OSError):
        client.close()
        raise InputError(
            f"{source} {address}: the scheduler has no workers (waited {worker_timeout:g} s)"
        ) from None
    return client


def local_cluster(n_workers: int):
    """A LocalCluster of ``n_workers`` single-threaded worker processes and its Client."""
    import logging

    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=n_workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.ERROR,
    )
    return cluster, Client(cluster, set_as_default=False)


def execute(
    todo: list[list[dict]],
    store,
    client=None,
    *,
    bar=None,
    run_fn: RunFn = run_one,
) -> dict:
    """Run the chunks ``todo`` (serially when ``client`` is None), writing each finished
    chunk to ``store``; returns counts ``{"rows", "lost", "lost_reason"}``. A chunk whose
    worker died (after Dask's retries) is counted as lost, to be rerun next time."""
    done = lost = 0
    reason = ""
    if client is None:
        for ch in todo:
            rows = run_chunk(ch, run_fn)
            store.write(rows)
            done += len(rows)
            if bar is not None:
                bar.update(len(rows))
        return {"rows": done, "lost": 0, "lost_reason": ""}
    from distributed import as_completed

    futures = client.map(run_chunk, todo, run_fn=run_fn, pure=False)
    sizes = {f.key: len(ch) for f, ch in zip(futures, todo, strict=True)}
    try:
        for fut in as_completed(futures, loop=client.loop):
            try:
                rows = fut.result()
            except Exception as exc:  # a lost worker, a broken pickle...
                lost += sizes[fut.key]
                reason = reason or f"{type(exc).__name__}: {exc}".splitlines()[0]
                continue
            finally:
                fut.release()
            store.write(rows)
            done += len(rows)
            if bar is not None:
                bar.update(len(rows))
    except BaseException:
        client.cancel(futures)
        raise
    return {"rows": done, "lost": lost, "lost_reason": reason}
