"""The task-stack issue's targets, checked on a run of benchmarks/random_scenes.py.

    python benchmarks/random_scenes_targets.py [NAME] [--runners ours-qp ...]

reads ``benchmarks/out/NAME.json`` (default ``random_scenes_new``; it must hold a "mink"
run) and prints, per runner and arm: on how many scenes our peak orientation error is within
mink's + 0.01 rad and our peak position error within 1.5x mink's (also over the scenes where
mink itself never touches an obstacle or itself), the p90 of the final orientation error,
"reached" where the scene leaves the final pose free, and "reached and never in contact"
against mink's. Numbers: docs/peers.md, "Random scenes".
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parent / "out"


def targets(scenes: dict, runner: str) -> dict:
    """{arm: {...}} of the counts above for ``runner``."""
    res = {}
    for arm, rows in scenes.items():
        ok = ok_clear = clear = free = reached_free = clean = clean_mink = 0
        final_ori = []
        for sc in rows:
            o, m = sc["results"][runner], sc["results"]["mink"]
            good = (o["peak_ori_err"] <= m["peak_ori_err"] + 0.01) and (
                o["peak_pos_err"] <= 1.5 * m["peak_pos_err"]
            )
            ok += good
            if m["min_obst_clear"] >= 0.0 and m["min_self_clear"] >= 0.0:
                clear += 1
                ok_clear += good
            final_ori.append(o["final_ori_err"])
            clean += o["reached_clean"]
            clean_mink += m["reached_clean"]
            if sc["free"]:
                free += 1
                reached_free += o["reached"]
        res[arm] = dict(
            scenes=len(rows), peaks_ok=ok, peaks_ok_where_mink_clear=ok_clear,
            mink_clear=clear, p90_final_ori=float(np.percentile(final_ori, 90)),
            free=free, reached_where_free=reached_free, reached_clean=clean,
            mink_reached_clean=clean_mink,
        )  # fmt: skip
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("name", nargs="?", default="random_scenes_new")
    ap.add_argument("--runners", nargs="+", default=["ours-qp"])
    args = ap.parse_args()
    scenes = json.loads((OUT / f"{args.name}.json").read_text())["scenes"]
    for runner in args.runners:
        for arm, r in targets(scenes, runner).items():
            print(
                f"{runner:16s} {arm:10s} peaks within mink's {r['peaks_ok']}/{r['scenes']} "
                f"(where mink stays clear {r['peaks_ok_where_mink_clear']}/{r['mink_clear']})"
                f"  p90 final ori {r['p90_final_ori']:.3g} rad  reached where free "
                f"{r['reached_where_free']}/{r['free']}  reached clean {r['reached_clean']} "
                f"(mink {r['mink_reached_clean']})"
            )


if __name__ == "__main__":
    main()
