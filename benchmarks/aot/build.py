"""Clean builds of every candidate into ``benchmarks/aot/_build/``, timed (wall and CPU).

    PYTHONPATH=src python benchmarks/aot/build.py [--only NAME ...] [--skip-full-pycc] [--pythran]

Each build runs from an empty folder in a child process; CPU time is the children's user +
system time (less noisy than the wall time on a shared machine). Results go to
``_build/builds.json``; a failed build is recorded with its return code and the tail of its
log, and the others go on.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
BUILD = HERE / "_build"
ROOT = HERE.parents[1]
PY = sys.executable
MEM_CAP = 8 * 1024**3  # a compiler that wants more is stopped (Pythran's first try took 22 GB)


def _cap() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEM_CAP, MEM_CAP))


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), str(HERE), env.get("PYTHONPATH", "")])
    env["REDUNDANCY_FIRST_RUN"] = "compile"
    env["REDUNDANCY_BACKGROUND_COMPILE"] = "0"
    return env


def _commands(name: str, out: Path) -> list[list[str]]:
    """The clean build of one candidate, as commands run in ``out``."""
    if name == "cython":
        shutil.copy(HERE / "cython" / "pose_cy.pyx", out)
        return [[PY, "-m", "Cython.Build.Cythonize", "-i", "-3", "pose_cy.pyx"]]
    if name == "pythran":
        shutil.copy(HERE / "pose_kernel.py", out)
        return [["pythran", "-O3", "pose_kernel.py", "-o", "pose_pythran.so"]]
    if name == "nanobind":
        src = str(HERE / "nanobind")
        return [
            ["cmake", "-S", src, "-B", ".", "-G", "Ninja", f"-DPython_EXECUTABLE={PY}"],
            ["cmake", "--build", "."],
        ]
    if name == "numba-pycc":
        return [[PY, str(HERE / "numba_variants.py"), str(out)]]
    if name == "numba-pycc-full":
        return [[PY, str(HERE / "full_step_pycc.py"), str(out)]]
    if name == "numba-jit":  # the trial kernel's first calls with an empty cache
        code = (  # numba compiles for the argument types; these values return at once
            "import time, numpy as np, numba_variants as nv; t0 = time.perf_counter(); "
            "m = nv.jitted(cache=True); a = (np.zeros(1), np.zeros(32, np.int64), np.zeros(7), "
            "0.0); m.pose_step(*a); m.empty(*a); m.pose_loop(*a, 1); "
            "print('compile', time.perf_counter() - t0)"
        )
        return [[PY, "-c", code]]
    if name == "numba-jit-full":  # the library's whole layer, first run with an empty cache
        code = (
            "import time; t0 = time.perf_counter(); import scene; scene.controller(); "
            "print('import + compile', time.perf_counter() - t0)"
        )
        return [[PY, "-c", code]]
    raise ValueError(name)


NAMES = [
    "cython",
    "nanobind",
    "numba-pycc",
    "numba-jit",
    "pythran",
    "numba-pycc-full",
    "numba-jit-full",
]


def build(name: str, timeout: float) -> dict:
    out = BUILD / name
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    env = _env()
    env["NUMBA_CACHE_DIR"] = str(out / "numba-cache")  # empty: numba compiles
    cmds = _commands(name, out)
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    rc = 0
    log = out / "build.log"
    with open(log, "w") as fh:
        for cmd in cmds:
            try:
                rc = subprocess.run(
                    cmd, cwd=out, env=env, stdout=fh, stderr=subprocess.STDOUT,
                    preexec_fn=_cap, timeout=timeout,
                ).returncode  # fmt: skip
            except subprocess.TimeoutExpired:
                rc = -999
            if rc:
                break
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    sos = sorted(str(p.relative_to(out)) for p in out.glob("*.so"))
    res = {"name": name, "rc": rc, "wall_s": round(wall, 2), "cpu_s": round(cpu, 2), "so": sos}
    if sos:
        res["so_kb"] = round(sum((out / s).stat().st_size for s in sos) / 1024)
    if rc:
        res["log_tail"] = log.read_text(errors="replace")[-1500:]
    print(json.dumps({k: v for k, v in res.items() if k != "log_tail"}), flush=True)
    return res


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", choices=NAMES)
    ap.add_argument("--skip-full-pycc", action="store_true", help="skip the 2-minute build")
    ap.add_argument(
        "--pythran", action="store_true",
        help="try Pythran too (on this kernel g++ runs out of memory after minutes)",
    )  # fmt: skip
    ap.add_argument("--timeout", type=float, default=900.0, help="per build command (s)")
    args = ap.parse_args(argv)
    skip = {"numba-pycc-full"} if args.skip_full_pycc else set()
    if not args.pythran:
        skip.add("pythran")
    names = args.only or [n for n in NAMES if n not in skip]
    BUILD.mkdir(exist_ok=True)
    path = BUILD / "builds.json"
    old = json.loads(path.read_text()) if path.exists() else {}
    for name in names:
        old[name] = build(name, args.timeout)
    path.write_text(json.dumps(old, indent=1))
    return [old[n] for n in names]


if __name__ == "__main__":
    main()
