"""Build every candidate, check it against the library's step, and time them all interleaved.

    PYTHONPATH=src python benchmarks/aot/run.py [--no-build] [--skip-full-pycc]
        [--rounds 40] [--calls 2000] [--imports 9]

The case is the Panda's pose-only WDLS step (``scene.py``). Per candidate: the clean build
(``build.py``), agreement with ``redundancy.compiled.step.step`` on every float of the buffer
after a step (50 configurations x 4 times; NaN and inf in the same places, the rest within
1e-12 relative to max(1, |x|)), then, in one process and interleaved (each round visits the
candidates in a fresh random order):

* step: ``f(buf, idx, q, t)`` from a Python loop, ``calls`` calls per round, timed in chunks
  of 10 (the round's figure is the median chunk: robust to the preemptions of a loaded
  machine);
* empty: a function of the same signature that does nothing, in the same technology;
* loop: steps inside one compiled call, 10 per call (the arithmetic without the call from
  Python, with warm caches);

and, in fresh processes, interleaved too, the import of the built module and its first call.
Medians over rounds, and each candidate's median per-round ratio to the library's step.
Writes ``_build/results.json`` and prints the markdown table.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import os
import random
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
BUILD = HERE / "_build"
sys.path.insert(0, str(HERE))

import build as B  # noqa: E402
import scene  # noqa: E402

# candidate -> (build folder, module, step, empty, loop)
MODULES = {
    "numba-jit (library step)": (None, "redundancy.compiled.step", "step", None, None),
    "numba-jit": (None, None, "pose_step", "empty", "pose_loop"),
    "numba-pycc": ("numba-pycc", "pose_pycc", "pose_step", "empty", "pose_loop"),
    "numba-pycc (library step)": ("numba-pycc-full", "full_pycc", "step", None, "step_loop"),
    "cython": ("cython", "pose_cy", "pose_step", "empty", "pose_loop"),
    "pythran": ("pythran", "pose_pythran", "pose_step", "empty", "pose_loop"),
    "nanobind (C++)": ("nanobind", "pose_nb", "pose_step", "empty", "pose_loop"),
    "interpreted (pose_kernel.py)": (None, "pose_kernel", "pose_step", "empty", None),
}
BASE = "numba-jit (library step)"


def load(name: str):
    """The candidate's (step, empty, loop) functions, or None when it was not built."""
    folder, mod, fs, fe, fl = MODULES[name]
    if name == "numba-jit":
        import numba_variants as nv

        m = nv.jitted()
    elif folder is None:
        m = importlib.import_module(mod)
    else:
        d = BUILD / folder
        sos = list(d.glob(f"{mod}*.so"))
        if not sos:
            return None
        spec = importlib.util.spec_from_file_location(mod, sos[0])
        m = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(m)
        sys.modules[mod] = m
    return tuple(getattr(m, f) if f else None for f in (fs, fe, fl))


def library_extras():
    """Empty and loop kernels in numba for the library's step (same signature)."""
    import numba as nb

    from redundancy.compiled.step import step

    @nb.njit
    def empty(buf, idx, q, t):
        return 0

    @nb.njit
    def loop(buf, idx, q, t, reps):
        s = 0
        for _ in range(reps):
            s = step(buf, idx, q, t)
        return s

    return empty, loop


def agree(fn, buf, idx, ref) -> float:
    """Worst relative difference of the whole buffer after a step, over the check set."""
    worst = 0.0
    for q in scene.configurations():
        for t in (0.0, 0.5, 1.3, 2.5):
            b1, b2 = buf.copy(), buf.copy()
            s1, s2 = ref(b1, idx, q, t), fn(b2, idx, q, t)
            if s1 != s2:
                return np.inf
            fin = np.isfinite(b1)
            if not np.array_equal(b1[~fin], b2[~fin], equal_nan=True):
                return np.inf
            d = np.abs(b1[fin] - b2[fin]) / np.maximum(1.0, np.abs(b1[fin]))
            worst = max(worst, float(d.max()))
    return worst


CHUNK = 10  # calls per clock reading: short enough that most chunks are not preempted


def time_calls(fn, args, calls: int) -> float:
    """Median per-call time (us) over chunks of CHUNK calls from a Python loop."""
    ts = []
    for _ in range(max(1, calls // CHUNK)):
        t0 = time.perf_counter_ns()
        for _ in range(CHUNK):
            fn(*args)
        ts.append(time.perf_counter_ns() - t0)
    return float(np.median(ts)) / CHUNK / 1e3


def time_loop(fn, args, calls: int) -> float:
    """Median per-step time (us) over calls of CHUNK steps each inside compiled code."""
    ts = []
    for _ in range(max(1, calls // CHUNK)):
        t0 = time.perf_counter_ns()
        fn(*args, CHUNK)
        ts.append(time.perf_counter_ns() - t0)
    return float(np.median(ts)) / CHUNK / 1e3


IMPORT_CODE = r"""
import sys, time
import numpy as np
d = np.load(sys.argv[1])
buf, idx, q, t = d["buf"], d["idx"], d["q"], float(d["t"])
name = sys.argv[2]
t0 = time.perf_counter()
if name == "numba-jit":
    import numba_variants as nv
    f = nv.jitted(cache=True).pose_step
elif name == "numba-jit (library step)":
    from redundancy.compiled.step import step as f
elif name == "interpreted (pose_kernel.py)":
    from pose_kernel import pose_step as f
else:
    import importlib.util
    spec = importlib.util.spec_from_file_location(sys.argv[4], sys.argv[3])
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    f = getattr(m, sys.argv[5])
t1 = time.perf_counter()
f(buf, idx, q, t)
t2 = time.perf_counter()
print(t1 - t0, t2 - t1, "numba" in sys.modules)
"""


def import_times(names, case: Path, reps: int) -> dict:
    """Import of the module and its first call, fresh processes, interleaved."""
    env = B._env()
    caches = {  # warmed by build.py
        "numba-jit": BUILD / "numba-jit" / "numba-cache",
        "numba-jit (library step)": BUILD / "numba-jit-full" / "numba-cache",
    }
    out: dict = {n: [] for n in names}
    for _ in range(reps):
        for name in random.sample(names, len(names)):
            folder, mod, fs, _, _ = MODULES[name]
            extra = []
            if folder is not None:
                so = next((BUILD / folder).glob(f"{mod}*.so"))
                extra = [str(so), mod, fs]
            e = dict(env, NUMBA_CACHE_DIR=str(caches.get(name, BUILD / "numba-cache-unused")))
            r = subprocess.run(
                [sys.executable, "-c", IMPORT_CODE, str(case), name, *extra],
                env=e, capture_output=True, text=True, cwd=HERE,
            )  # fmt: skip
            if r.returncode:
                raise RuntimeError(f"{name}: {r.stderr[-800:]}")
            a, b, nb_loaded = r.stdout.split()
            out[name].append((float(a), float(b), nb_loaded == "True"))
    return {
        n: {
            "import_ms": 1e3 * float(np.median([x[0] for x in v])),
            "first_call_ms": 1e3 * float(np.median([x[1] for x in v])),
            "numba_loaded": v[0][2],
        }
        for n, v in out.items()
    }


def measure(args) -> dict:
    ctrl, buf0, idx, q, t, ref = scene.controller()
    BUILD.mkdir(exist_ok=True)
    case = BUILD / "case.npz"
    np.savez(case, buf=buf0, idx=idx, q=q, t=t)
    cands = {}
    for name in MODULES:
        fns = load(name)
        if fns is None:
            print(f"{name}: not built, skipped", flush=True)
            continue
        if name == BASE:
            e, lp = library_extras()
            fns = (fns[0], e, lp)
        err = agree(fns[0], buf0, idx, ref)
        print(f"{name}: worst relative difference to the library's step {err:.1e}", flush=True)
        if not err <= 1e-12:
            raise SystemExit(f"{name} disagrees with the library's step")
        cands[name] = {"fns": fns, "buf": buf0.copy(), "agree": err}
    cands["Controller.step (library, from Python)"] = {
        "fns": (lambda b, i, qq, tt: ctrl.step(qq, tt), None, None), "buf": buf0, "agree": 0.0
    }  # fmt: skip
    names = list(cands)
    rec = {n: {"step": [], "empty": [], "loop": []} for n in names}
    slow = {"interpreted (pose_kernel.py)": 20}
    for name in names:  # warm-up (compiles the numba ones)
        f, e, lp = cands[name]["fns"]
        a = (cands[name]["buf"], idx, q, t)
        for g in (f, e):
            if g is not None:
                g(*a)
        if lp is not None:
            lp(*a, 10)
    for _ in range(args.rounds):
        for name in random.sample(names, len(names)):
            f, e, lp = cands[name]["fns"]
            a = (cands[name]["buf"], idx, q, t)
            calls = slow.get(name, args.calls)
            rec[name]["step"].append(time_calls(f, a, calls))
            if e is not None:
                rec[name]["empty"].append(time_calls(e, a, calls))
            if lp is not None:
                rec[name]["loop"].append(time_loop(lp, a, calls))
    base = np.array(rec[BASE]["step"])
    res = {}
    for name in names:
        r = rec[name]
        res[name] = {
            k: (float(np.median(v)) if v else None) for k, v in r.items()
        } | {
            "ratio": float(np.median(np.array(r["step"]) / base)),
            "agree": cands[name]["agree"],
        }  # fmt: skip
    if "cython" in cands:  # Cython's call floor: the same call with untyped arguments
        mod = sys.modules["pose_cy"]
        a = (buf0, idx, q, t)
        pairs = {"typed": mod.empty, "untyped": mod.empty_object}
        ov: dict = {k: [] for k in pairs}
        for _ in range(args.rounds):
            for k in random.sample(list(pairs), 2):
                ov[k].append(time_calls(pairs[k], a, args.calls))
        res["cython"]["empty_untyped"] = float(np.median(ov["untyped"]))
    imp = [n for n in names if n in MODULES]
    for name, v in import_times(imp, case, args.imports).items():
        res[name].update(v)
    return res


def peer_scene(rounds: int, calls: int) -> dict | None:
    """The 16-ball peer scene's QP step (benchmarks/peers.py, ``redundancy-qp/hard``): the
    library's step compiled by numba.pycc against the JIT one, on 300 steps of the scene
    (the whole buffer after each step), then both timed interleaved at the mid-path state."""
    full = load("numba-pycc (library step)")
    if full is None:
        return None
    sys.path.insert(0, str(HERE.parent))
    import _peer_scene as S

    from redundancy.compiled.step import step

    ctrl = S.ours_qp_hard_controller(S.make_scene(S.near_obstacles()))
    q = ctrl.robot.home.copy()
    worst = wqd = 0.0
    mid = None
    for k in range(300):
        t = k * S.DT
        ctrl.update_obstacles(t)
        b2 = ctrl._buf.copy()
        s2 = full[0](b2, ctrl._idx, q, t)
        if k == 150:
            mid = (ctrl._buf.copy(), q.copy(), t)
        qd = ctrl.step(q, t).copy()
        b1 = ctrl._buf
        fin = np.isfinite(b1)
        if s2 != 0 or not np.array_equal(b1[~fin], b2[~fin], equal_nan=True):
            worst = np.inf
            break
        d = np.abs(b1[fin] - b2[fin]) / np.maximum(1.0, np.abs(b1[fin]))
        worst = max(worst, float(d.max()))
        n = qd.shape[0]
        out = int(ctrl._idx[12])
        wqd = max(wqd, float(np.abs(b2[out : out + n] - qd).max() / max(1.0, np.abs(qd).max())))
        q = q + S.DT * qd
    buf, q, t = mid
    fns = {"numba-jit (library step)": step, "numba-pycc (library step)": full[0]}
    bufs = {n: buf.copy() for n in fns}
    rec: dict = {n: [] for n in fns}
    for n, f in fns.items():
        f(bufs[n], ctrl._idx, q, t)
    for _ in range(rounds):
        for n in random.sample(list(fns), 2):
            b = bufs[n]
            b[:] = buf  # the same state each round (the dampers' predictions persist)
            rec[n].append(time_calls(fns[n], (b, ctrl._idx, q, t), calls))
    base = np.array(rec["numba-jit (library step)"])
    return {
        "agree": worst,
        "agree_qd": wqd,
        "rows": int(ctrl.diag[39]),
        **{n: {"step": float(np.median(v)), "ratio": float(np.median(np.array(v) / base))}
           for n, v in rec.items()},
    }  # fmt: skip


LOC_FILES = {
    "numba-jit": ["pose_kernel.py"],
    "numba-pycc": ["pose_kernel.py", "numba_variants.py"],
    "cython": ["cython/pose_cy.pyx"],
    "pythran": ["pose_kernel.py"],
    "nanobind (C++)": ["nanobind/pose_nb.cpp", "nanobind/CMakeLists.txt"],
}


def loc(files) -> int:
    """Non-blank lines that are not only a comment."""
    n = 0
    for f in files:
        for line in (HERE / f).read_text().splitlines():
            s = line.strip()
            if s and not s.startswith(("#", "//")):
                n += 1
    return n


BUILD_OF = {
    "numba-jit (library step)": "numba-jit-full",
    "numba-jit": "numba-jit",
    "numba-pycc": "numba-pycc",
    "numba-pycc (library step)": "numba-pycc-full",
    "cython": "cython",
    "pythran": "pythran",
    "nanobind (C++)": "nanobind",
}


def table(res: dict, builds: dict) -> str:
    f = lambda x, d=2: "–" if x is None else f"{x:.{d}f}"  # noqa: E731
    rows = [
        "| candidate | step µs | × library | empty µs | step − empty µs | loop µs | "
        "import ms | first call ms | numba at run time | build wall s (CPU s) | .so kB | LOC |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, r in res.items():
        b = builds.get(BUILD_OF.get(name, ""), {})
        if b.get("rc", 0):
            bt = f"failed ({b['rc']})"
        elif b:
            bt = f"{b['wall_s']:.0f} ({b['cpu_s']:.0f})"
        else:
            bt = "–"
        diff = None if r["empty"] is None else r["step"] - r["empty"]
        rows.append(
            f"| {name} | {f(r['step'])} | {f(r['ratio'])} | {f(r['empty'])} | {f(diff)} | "
            f"{f(r['loop'])} | {f(r.get('import_ms'), 0)} | {f(r.get('first_call_ms'), 1)} | "
            f"{'yes' if r.get('numba_loaded') else ('no' if 'numba_loaded' in r else '–')} | "
            f"{bt} | {b.get('so_kb', '–')} | "
            f"{loc(LOC_FILES[name]) if name in LOC_FILES else '–'} |"
        )
    return "\n".join(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-build", action="store_true", help="time what _build/ holds")
    ap.add_argument("--skip-full-pycc", action="store_true")
    ap.add_argument("--pythran", action="store_true", help="build Pythran too (see README)")
    ap.add_argument("--rounds", type=int, default=60)
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--imports", type=int, default=9)
    args = ap.parse_args()
    os.environ.setdefault("REDUNDANCY_FIRST_RUN", "compile")
    if not args.no_build:
        B.main(["--skip-full-pycc"] * args.skip_full_pycc + ["--pythran"] * args.pythran)
    builds = json.loads((BUILD / "builds.json").read_text())
    res = measure(args)
    peer = peer_scene(args.rounds, max(200, args.calls // 4))
    load_avg = os.getloadavg()
    out = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "load": load_avg}
    out |= {"results": res, "builds": builds, "peer_qp": peer}
    (BUILD / "results.json").write_text(json.dumps(out, indent=1))
    print(f"\n{out['date']}, load average {load_avg[0]:.1f}, {args.rounds} rounds x "
          f"{args.calls} calls\n")  # fmt: skip
    print(table(res, builds))
    if "empty_untyped" in res.get("cython", {}):
        print(f"\nCython empty: typed memoryviews {res['cython']['empty']:.2f} us, untyped "
              f"arguments {res['cython']['empty_untyped']:.2f} us")
    if peer:
        print(f"\n16-ball peer scene, QP step ({peer['rows']} damper rows at mid-path), "
              f"pycc vs JIT over 300 steps, worst relative difference: q_dot "
              f"{peer['agree_qd']:.1e}, whole buffer {peer['agree']:.1e}:")
        for n in ("numba-jit (library step)", "numba-pycc (library step)"):
            print(f"  {n}: {peer[n]['step']:.2f} us, x {peer[n]['ratio']:.2f}")


if __name__ == "__main__":
    main()
