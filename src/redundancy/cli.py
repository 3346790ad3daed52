"""The ``redundancy`` command line: ``run``, ``reproduce``, ``view``.

User mistakes (a bad scenario, a missing file) print one line ``error: ...`` and exit 2; a
run that stops early or penetrates an obstacle exits 1; success exits 0.
"""

from __future__ import annotations

import argparse
import sys

from .exceptions import RedundancyError


def _run(args) -> int:
    from .outputs.artifacts import write_run
    from .scenario import load_scenario

    sc = load_scenario(args.scenario)
    result = sc.run(progress=not args.quiet)
    summary = write_run(result, sc, args.out, replay=not args.no_replay, video=args.video)
    print(
        f"{sc.name}: {len(result)} steps, max |e_P| {summary['max_ep_norm_m'] * 1000:.3f} mm, "
        f"max |e_O| {summary['max_eo_norm_rad']:.4f} rad -> {args.out}"
    )
    code = 0
    if summary["penetration"]:
        print(
            f"warning: the arm penetrated an obstacle or itself (min obstacle distance "
            f"{summary['min_dmin_obstacle_m']}, min self distance {summary['min_dmin_self_m']} m)"
        )
        code = 1
    if not result.completed:
        print(f"stopped: {result.stop_reason}", file=sys.stderr)
        code = 1
    return code


def _reproduce(args) -> int:
    from .reproduce import reproduce

    report = reproduce(args.out, only=args.only, progress=not args.quiet)
    bad = [r for r in report["rows"] if r["holds"] is False]
    print(
        f"wrote {len(report['files'])} figures and {args.out}/summary.md "
        f"({len(report['rows']) - len(bad)}/{len(report['rows'])} claims hold)"
    )
    return 0


def _view(args) -> int:
    from .outputs.view import view

    view(args.run_dir, open_browser=not args.serve, port=args.port)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="redundancy", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run one scenario file")
    r.add_argument("scenario", help="scenario TOML file (see docs/scenarios.md)")
    r.add_argument("--out", default="out", help="output directory (default: out)")
    r.add_argument("--video", action="store_true", help="also write replay.mp4 (or .gif)")
    r.add_argument("--no-replay", action="store_true", help="do not write replay.html")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=_run)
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


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except RedundancyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except OSError as exc:  # an output directory that cannot be made, a port in use...
        where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 2
    except OverflowError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
