"""``redundancy sweep SWEEP.toml --out DIR [--scheduler ADDRESS] [--workers N]``.

Checks the whole sweep file (every swept value built by the scenario loader) before any
run, warms numba's on-disk cache in this process, then runs the runs not yet in DIR on a
Dask LocalCluster (one single-threaded worker process per core, started and stopped here),
on an existing scheduler (``--scheduler`` or ``DASK_SCHEDULER_ADDRESS``), or in this
process (``--workers 0``). Exit 0 when every run has a row (failed runs included), 1 when
chunks were lost (rerun to finish them), 2 on a user mistake.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import signal
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from ..exceptions import InputError


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand to an argparse subparsers object."""
    p = subparsers.add_parser("sweep", help="run a sweep of scenarios (Dask); see docs/sweep.md")
    p.add_argument("sweep", help="sweep TOML file (see docs/sweep.md)")
    p.add_argument("--out", required=True, help="output directory; rerun to resume")
    p.add_argument(
        "--scheduler",
        default=None,
        help="address of a running Dask scheduler, e.g. tcp://host:8786 "
        "(default: $DASK_SCHEDULER_ADDRESS, else a LocalCluster)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="LocalCluster worker processes (default: one per core; 0: run in this process)",
    )
    p.add_argument("--chunk-size", type=int, default=None, help="runs per task (default: auto)")
    p.add_argument("--no-plots", action="store_true", help="write no PNG plots")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=main)
    return p


def _command(args) -> str:
    parts = ["redundancy", "sweep", args.sweep, "--out", args.out]
    if args.scheduler:
        parts += ["--scheduler", args.scheduler]
    if args.workers is not None:
        parts += ["--workers", str(args.workers)]
    if args.chunk_size:
        parts += ["--chunk-size", str(args.chunk_size)]
    return " ".join(shlex.quote(p) for p in parts)


def _sigterm(signum, frame):  # a kill is an interrupt: finished chunks are already on disk
    raise KeyboardInterrupt


def main(args) -> int:
    """Run the sweep described by parsed ``args`` (see :func:`add_parser`)."""
    from ..scenario import build_scenario
    from .plan import expand
    from .runner import chunk_size, chunks, connect, execute, local_cluster, warm, warm_worker
    from .spec import check_values, parse_sweep
    from .store import Store

    t0 = time.perf_counter()
    phases: dict[str, float] = {}

    def lap(name: str) -> None:
        phases[name] = time.perf_counter() - t0 - sum(phases.values())

    if args.workers is not None and args.workers < 0:
        raise InputError(f"--workers: must be >= 0, got {args.workers}")
    if args.chunk_size is not None and args.chunk_size < 1:
        raise InputError(f"--chunk-size: must be >= 1, got {args.chunk_size}")
    address = args.scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS") or None
    source = "--scheduler" if args.scheduler else "DASK_SCHEDULER_ADDRESS"
    if address and args.workers is not None:
        raise InputError("--workers: only for the LocalCluster, not with --scheduler")

    spec = parse_sweep(args.sweep)
    check_values(spec, build_scenario)  # every swept value, before any run
    runs = expand(spec)
    out = Path(args.out)
    store = Store(out)
    (out / "sweep.toml").write_text(Path(args.sweep).read_text())
    finished = store.finished_keys()
    todo = [r for r in runs if r["key"] not in finished]
    n_workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    lap("check_and_plan")

    try:
        old = signal.signal(signal.SIGTERM, _sigterm)
    except ValueError:  # not the main thread: leave signals alone
        old = None
    client = cluster = bar = None
    result = {"rows": 0, "lost": 0, "lost_reason": ""}
    executor, size, t_run = "nothing to run (all finished)", 0, float("nan")
    try:
        if todo:
            if address:  # first, so that a wrong address fails in seconds
                client = connect(address, source)
                executor = f"Dask scheduler {address}"
                n_workers = max(1, len(client.scheduler_info().get("workers", {})))
            t_run = warm(spec.base, spec.base_dir)  # fills numba's cache before any worker
            lap("warm_client")
            if client is None and n_workers > 0:
                cluster, client = local_cluster(n_workers)
                executor = f"Dask LocalCluster, {n_workers} worker processes x 1 thread"
            elif client is None:
                executor = "in process (serial)"
            if client is not None:
                warm_s = client.run(warm_worker, spec.base, spec.base_dir)
                executor += f"; worker warm-up (numba cache load) max {max(warm_s.values()):.1f} s"
            lap("start_workers")
            size = args.chunk_size or chunk_size(len(todo), max(n_workers, 1), t_run)
            from tqdm import tqdm

            bar = tqdm(
                total=len(runs), initial=len(runs) - len(todo), unit="run", disable=args.quiet
            )
            result = execute(chunks(todo, size), store, client, bar=bar)
            lap("runs")
    finally:
        if bar is not None:
            bar.close()
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
        if old is not None:
            signal.signal(signal.SIGTERM, old)
        # whatever happened, runs.parquet holds every finished row
        from .report import write_table

        table, foreign = write_table(store.read(), runs, out)
    lap("stop_workers")

    from .report import plot, summary

    plots = [] if args.no_plots else plot(table, spec, out)
    lap("report")
    info = {
        "command": _command(args),
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M"),
        "executor": executor,
        "workers": n_workers,
        "chunk_size": size,
        "seconds_per_run_in_client": t_run,
        "planned": len(runs),
        "ran": result["rows"],
        "skipped": len(runs) - len(todo),
        "lost": result["lost"],
        "phases_s": phases,
        "wall": time.perf_counter() - t0,
    }
    summary(table, spec, out, info, plots)
    (out / "sweep.json").write_text(json.dumps(info, indent=2))
    n = len(table) if table is not None else 0
    failed = sum(1 for s in table.column("status").to_pylist() if s != "ok") if n else 0
    print(
        f"{spec.name}: {n}/{len(runs)} runs in {out}/runs.parquet "
        f"({result['rows']} run now, {failed} failed), {info['wall']:.1f} s"
    )
    if foreign:
        print(f"note: {foreign} rows in {out}/parts are from another sweep; not in runs.parquet")
    if result["lost"]:
        print(
            f"error: {result['lost']} runs lost ({result['lost_reason']}); rerun to finish them",
            file=sys.stderr,
        )
        return 1
    return 0
