"""What the task stack costs: our QP step on the 16-ball peer scene with more tasks and levels.

    python benchmarks/bench_stack.py [--repeats 3]

The 16-balls scene of benchmarks/_peer_scene.py (the Panda, 16 drifting balls, its 27 self
pairs) with ``ours_qp_hard_controller`` (the pose, the dampers), then the same plus two frame
tasks (links 3 and 5 held at their home poses) and a posture task: on level 0 (the task
table only), on a second level, and on three levels (the issue's row). Each controller is
timed on the same 300 configurations (those of the plain controller's run), median of
``--repeats`` passes, in one process so that the ratios hold on a noisy machine. Numbers:
docs/performance.md, "The task stack".
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _peer_scene as S  # noqa: E402

import redundancy as rd  # noqa: E402


def main() -> None:
    rd.wait_compiled()  # time the compiled kernels, never a first run's interpreted ones
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    sc = S.SCENES["16-balls"][1]()
    hard = S.ours_qp_hard_controller(sc)
    r = sc.robot
    F = r.frames(r.home)

    def frames(p):
        return [rd.FrameTask(target=F[3], link=3, position_weight=1e4, priority=p),
                rd.FrameTask(target=F[5], link=5, position_weight=1e4, priority=p)]  # fmt: skip

    variants = {
        "pose + dampers (one level)": [],
        "+ 2 frame tasks + posture, level 0": frames(0) + [rd.PostureTask()],
        "+ posture on level 1": [rd.PostureTask(priority=1)],
        "+ 2 frame tasks on level 1": frames(1),
        "+ 2 frames (1) + posture (2): 3 levels": frames(1) + [rd.PostureTask(priority=2)],
    }
    plain = rd.Controller(r, hard.tasks, hard.damping, solver="qp", limits=hard.limits)
    qs, q = [], r.home.copy()
    for k in range(300):
        plain.update_obstacles(0.01 * k)
        qd = plain.step(q, 0.01 * k)
        qs.append(q.copy())
        q += 0.01 * qd
    base = None
    print(f"{'controller':42s} {'median us':>9} {'ratio':>6} levels")
    for name, extra in variants.items():
        ctrl = rd.Controller(r, hard.tasks + extra, hard.damping, solver="qp",
                             limits=hard.limits)  # fmt: skip
        ts = []
        for _ in range(args.repeats):
            for k in range(300):
                ctrl.update_obstacles(0.01 * k)
                qq = qs[k].copy()
                t0 = time.perf_counter()
                ctrl.step(qq, 0.01 * k)
                ts.append(time.perf_counter() - t0)
        us = 1e6 * float(np.median(ts))
        base = base or us
        print(f"{name:42s} {us:9.1f} {us / base:6.2f} {ctrl.n_levels}")


if __name__ == "__main__":
    main()
