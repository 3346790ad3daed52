"""The ``redundancy`` command line: ``run``, ``verify``, ``reproduce``, ``view``.

Exit codes (docs/scenarios.md): 0 success; 1 a run that stopped early (diverged, target out
of reach), penetrated an obstacle or itself, or that ``verify`` finds wrong; 2 a user
mistake or a system failure (bad scenario, missing file, full disk, out of memory), printed
as one line ``error: <field>: <problem>``; 128 + the signal number when SIGINT (130),
SIGTERM (143) or SIGHUP (129) stopped it (the log is kept and marked).
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path

from .exceptions import LimitWarning, RedundancyError
from .outputs import signals

#: Longest error message printed (characters); longer ones are cut and say so.
MAX_MESSAGE = 200


def _cut(text: str, limit: int = MAX_MESSAGE) -> str:
    """One line, at most ``limit`` characters (plus a note of how long it was)."""
    text = " ".join(str(text).split())
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text)} characters)"


def _err(text: str) -> None:
    print(f"error: {_cut(text)}", file=sys.stderr)


def _mm(metres) -> str:
    """A distance for a message: mm, to 0.1 mm (``n/a`` when there was none)."""
    return "n/a" if metres is None else f"{float(metres) * 1000:.1f} mm"


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        v = 0
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}")
    return v


def _limit_warnings(summary: dict) -> None:
    for p in summary.get("joint_limit_passes", []):
        print(
            f"warning: joint {p['joint']} ({p['name']}) passed its {p['side']} limit "
            f"({p['limit_rad']:.4f} rad) by {p['by_deg']:.2f} deg ({p['by_rad']:.4f} rad)",
            file=sys.stderr,
        )


def _run(args) -> int:
    from .outputs.artifacts import prepare_dir, run_logged, write_run
    from .scenario import load_scenario

    sc = load_scenario(args.scenario)
    out = prepare_dir(args.out)
    result = run_logged(sc, out, progress=not args.quiet, log_every=args.log_every)
    if result.write_error is not None:
        e = result.write_error
        _err(f"{e.filename}: {e.strerror or e}; the log is incomplete after {result.steps} steps")
        return 2
    summary = write_run(
        result, sc, out, replay=not args.no_replay, video=args.video, log_written=True
    )
    print(
        f"{sc.name}: {result.steps} steps, max |e_P| "
        f"{(summary['max_ep_norm_m'] or 0.0) * 1000:.3f} mm, "
        f"max |e_O| {summary['max_eo_norm_rad'] or 0.0:.4f} rad -> {Path(args.out)}"
    )
    _limit_warnings(summary)
    if summary.get("max_relaxed"):
        print(
            f"warning: hard limits relaxed in {summary['relaxed_steps']} steps (from "
            f"t={summary['first_relaxed_t_s']:.3f} s; largest {summary['max_relaxed']:.3g} m/s "
            "or rad/s): they could not all hold (log column 'relaxed')",
            file=sys.stderr,
        )
    code = 0
    if summary["penetration"]:
        # Name only the pair kinds the run has: with no obstacle its distance is +inf.
        parts = [f"min {kind} distance {_mm(summary[key])}"
                 for kind, key in (("obstacle", "min_dmin_obstacle_m"), ("self", "min_dmin_self_m"))
                 if summary.get(key) is not None and math.isfinite(summary[key])]
        print(f"warning: the arm penetrated an obstacle or itself ({', '.join(parts)})")
        code = 1
    if not result.completed:
        print(f"stopped: {result.stop_reason}", file=sys.stderr)
        code = 128 + signals.first() if signals.first() else 1
    if args.verify:
        code = max(code, _verify_dir(out))
    return code


def _verify_dir(run_dir) -> int:
    from .verify import verify

    report = verify(run_dir)
    print(report["line"])
    return 0 if report["ok"] else 1


def _verify(args) -> int:
    return _verify_dir(args.run_dir)


def _reproduce(args) -> int:
    from .reproduce import reproduce

    report = reproduce(args.out, only=args.only, progress=not args.quiet)
    bad = [r for r in report["rows"] if r["holds"] is False]
    print(
        f"wrote {len(report['files'])} figures and {Path(args.out) / 'summary.md'} "
        f"({len(report['rows']) - len(bad)}/{len(report['rows'])} claims hold)"
    )
    return 0


def _view(args) -> int:
    from .outputs.view import view

    view(args.run_dir, open_browser=not args.serve, port=args.port)
    return 0


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("redundancy")
    except PackageNotFoundError:  # (run from a source tree)
        return "unknown"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="redundancy",
        formatter_class=lambda prog: argparse.HelpFormatter(prog, max_help_position=16),
        description="Real-time redundancy resolution for robot arms: run a scenario file, "
        "check a finished run, reproduce the book's figures, view a replay, run a sweep.",
        epilog="Exit codes: 0 success; 1 a run that stopped early, penetrated, or that verify "
        "finds wrong; 2 a user mistake or a system failure (one 'error:' line); 130 Ctrl-C. "
        "'redundancy COMMAND --help' gives a command's options; docs/scenarios.md the files.",
    )
    p.add_argument("--version", action="version", version=f"redundancy {_version()}")
    sub = p.add_subparsers(dest="command", required=True, title="commands")
    r = sub.add_parser("run", help="run one scenario file")
    r.add_argument("scenario", help="scenario TOML file (see docs/scenarios.md)")
    r.add_argument("--out", default="out", help="output directory (default: out)")
    r.add_argument("--video", action="store_true", help="also write replay.mp4 (or .gif)")
    r.add_argument("--no-replay", action="store_true", help="do not write replay.html")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--verify", action="store_true", help="then check it (redundancy verify)")
    r.add_argument("--log-every", type=_positive_int, default=1, metavar="N",
                   help="keep every N-th step (and the last) in log.csv (default: 1, all)")
    r.set_defaults(func=_run)
    c = sub.add_parser("verify", help="re-check a finished run with pinocchio and coal")
    c.add_argument("run_dir", help="a directory written by 'redundancy run'")
    c.set_defaults(func=_verify)
    f = sub.add_parser("reproduce", help="reproduce the book's figures")
    f.add_argument("--out", default="figures", help="output directory (default: figures)")
    f.add_argument("--only", action="append", help="a figure id (e.g. 3.13); repeatable")
    f.add_argument("--quiet", action="store_true", help="no progress bar")
    f.set_defaults(func=_reproduce)
    v = sub.add_parser("view", help="open the 3D replay of a finished run")
    v.add_argument("run_dir", help="a directory written by 'redundancy run'")
    v.add_argument("--serve", action="store_true", help="serve on localhost, open no browser")
    v.add_argument("--port", type=int, default=0, help="port for --serve (default: any free)")
    v.set_defaults(func=_view)
    from .sweep.command import add_parser as add_sweep_parser  # issue 11

    add_sweep_parser(sub)
    return p


def _dispatch(args) -> int:
    """Run the command; every failure becomes one ``error:`` line and an exit code."""
    try:
        return args.func(args)
    except KeyboardInterrupt as exc:  # signals.Interrupted, or Ctrl-C before the handler
        name = getattr(exc, "name", "SIGINT")
        _err(f"interrupted: {name}")
        return getattr(exc, "exit_code", 130)
    except RedundancyError as exc:
        _err(str(exc))
    except RecursionError:
        _err("input: nested too deeply (RecursionError); flatten the file's tables")
    except MemoryError:
        _err("memory: out of memory (MemoryError); shorten the run or free memory")
    except OSError as exc:  # an output directory that cannot be made, a port in use...
        where = getattr(exc, "filename", None)
        _err(f"{where or 'system'}: {exc.strerror or exc}")
    except (OverflowError, UnicodeError) as exc:
        _err(f"input: {exc}")
    return 2


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    with signals.handled(), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code = _dispatch(args)
    if code in (0, 1):  # an error line stands alone; otherwise report what numpy noticed
        seen = dict.fromkeys(
            f"{w.message}"
            for w in caught
            if not issubclass(w.category, DeprecationWarning | PendingDeprecationWarning)
            and not issubclass(w.category, LimitWarning)  # the run's summary says it itself
        )
        for msg in list(seen)[:5]:
            print(f"warning: {_cut(msg)}", file=sys.stderr)
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
