"""Mutation run: apply realistic one-line bugs one at a time and check that a test notices.

    python scripts/mutate.py                 # every mutant
    python scripts/mutate.py --only euler_step jla_upper_sign
    python scripts/mutate.py --list
    python scripts/mutate.py --only gerschgorin_radius --tests tests/test_solver.py

Each mutant is one edit (file, the line as it is, the bug), with the test files that should
kill it (a short list per mutant, to stay fast). For each: write the bug, clear numba's
cache (it does not notice edits in kernels inlined from other modules), run those tests,
restore the file, clear the cache again. Killed = the tests fail. The original file is
restored in a ``finally`` (also on Ctrl-C or SIGTERM), and the run refuses to start on a
tree whose mutated files have uncommitted changes. On demand only, not in CI: each mutant
recompiles the kernels (tens of seconds). Last result: docs/testing.md.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / "src" / "redundancy"


@dataclass(frozen=True)
class Mutant:
    name: str
    file: str  # relative to src/redundancy
    old: str  # the whole line, as it is in the file (stripped of its newline)
    new: str
    tests: tuple[str, ...]
    why: str = ""


M = "tests/test_mutants.py"
S = "tests/test_strict_inputs.py"
E = "tests/test_exactness.py"
X = "tests/test_exactness_more.py"
MUTANTS = [
    # --- the eight gaps of issue 14, and the 'sin' form of the twin test
    Mutant("jla_upper_sign", "compiled/stages/joint_limits.py",
           "            depth = hi - beta - qi  # negative: push down",
           "            depth = qi - (hi - beta)  # negative: push down", (M,),
           "JLA pushes a joint into its upper limit (compiled step)"),
    Mutant("jla_normalisation", "compiled/stages/joint_limits.py",
           "        w = wj * smoothstep(abs(depth) / beta)",
           "        w = wj * smoothstep(abs(depth))", (M,),
           "JLA weight schedule without the division by the buffer width"),
    Mutant("damping_reversed", "damping.py",
           "        self.value = v",
           "        self.value = v[::-1] if v.ndim else v", (M,),
           "per-joint fixed damping in reverse order (both twins see it)"),
    Mutant("damping_no_floor", "compiled/stages/damping.py",
           "            wv_scalar = prm[L.P_DMIN]",
           "            wv_scalar = wv_scalar", (M,),
           "variable damping without its floor `minimum` (compiled)"),
    Mutant("path_boundary", "compiled/pose.py",
           "    while k < K - 1 and t >= path[k, SEG_T1]:",
           "    while k < K - 1 and t > path[k, SEG_T1]:", (M,),
           "compiled path lookup at a segment boundary"),
    Mutant("euler_step", "compiled/run.py",  # the compiled run: simulate's default path
           "            q[i] += dt * buf[o_out + i]",
           "            q[i] += 1.005 * dt * buf[o_out + i]", (M,),
           "Euler with a step 0.5 % off dt (as T/steps instead of dt)"),
    Mutant("capsule_negative_radius", "geometry/primitives.py",
           '        object.__setattr__(self, "radius", as_scalar(self.radius, "Capsule.radius", '
           "minimum=0.0))",
           '        object.__setattr__(self, "radius", as_scalar(self.radius, "Capsule.radius"))',
           (S,), "a negative Capsule radius accepted"),
    Mutant("sigma_min_column", "simulation.py",
           "    (L.D_SMIN, 1),",
           "    (L.D_SMIN + 1, 1),", (M,),
           "the sigma_min log column filled from the neighbouring diagnostic"),
    Mutant("orientation_sin_form", "compiled/pose.py",
           "        e[1] = vy",
           "        e[1] = -vy", (M,),
           "a sign error in the default e_O = k sin(phi) form only (compiled)"),
    # --- ours
    Mutant("jla_upper_sign_numpy", "tasks/joint_limits.py",
           "                depth = self.upper[i] - self.buffer[i] - qi",
           "                depth = qi - (self.upper[i] - self.buffer[i])", (M,),
           "the same sign flip in the numpy twin"),
    Mutant("damping_no_floor_numpy", "damping.py",
           "        return max(w, self.minimum)",
           "        return w", (M,),
           "the floor dropped in the numpy twin"),
    Mutant("bools_in_arrays", "_table.py",
           '        if raw.dtype.kind not in "iuf" or holds_bool(v):',
           '        if raw.dtype.kind not in "iuf":', (S, "tests/test_fuzz.py"),
           "booleans inside TOML arrays taken as 1.0 / 0.0"),
    Mutant("gain_dt_boundary", "scenario.py",
           "    if gain * dt >= 2.0:",
           "    if gain * dt > 2.0:", (M, S),
           "K dt = 2 (no decay at all) accepted"),
    Mutant("mm_weight_conversion", "scenario.py",
           "    w_len = 1.0 / (s * s)  # per-length^2 weights to SI",
           "    w_len = 1.0 / s  # per-length^2 weights to SI", (M,),
           "per-mm^2 weights converted with 1e3 instead of 1e6"),
    Mutant("soi_equal_accepted", "geometry/primitives.py",
           "        if prim_distance(np.r_[SPHERE, p, p, 0.0], soi_row, out) >= -tol:",
           "        if prim_distance(np.r_[SPHERE, p, p, 0.0], soi_row, out) > tol:", (S,),
           "an explicit SOI equal to its obstacle accepted"),
    # --- the four gaps of issue 24 (tests/test_exactness.py)
    Mutant("damper_normalisation", "compiled/stages/limits.py",
           "    return -xi * (d - ds) / (di - ds)",
           "    return -xi * (d - ds) / di", (E,),
           "the damper's bound normalised by d_i instead of d_i - d_s (compiled)"),
    Mutant("damper_normalisation_numpy", "limits/damper.py",
           "        return -self.speed * (np.asarray(d) - self.safety) / (self.influence - "
           "self.safety)",
           "        return -self.speed * (np.asarray(d) - self.safety) / self.influence", (E,),
           "the same in the Python twin"),
    Mutant("braking_bound", "compiled/stages/limits.py",
           "    return np.sqrt(h * h + 2.0 * a * r) - h",
           "    return np.sqrt(h * h + a * r) - h", (E,),
           "discrete braking curve with a room instead of 2 a room"),
    Mutant("relaxed_slack_only", "compiled/stages/solve.py",
           "        relax = max(relax, smax)",
           "        relax = smax",
           (E,), "a step's relaxed value from the slack QP alone, the joints' dropped"),
    Mutant("verify_no_euler", "verify.py",
           "    ok = kin_ok and dobs.ok and dself.ok and euler <= TOL_EULER",
           "    ok = kin_ok and dobs.ok and dself.ok", (E,),
           "verify's verdict without the Euler residual"),
    Mutant("verify_no_frames", "verify.py",
           "    kin_ok = max_p <= TOL_KINEMATICS and max_f <= TOL_KINEMATICS and max_obs_row <= "
           "1e-12",
           "    kin_ok = max_p <= TOL_KINEMATICS and max_obs_row <= 1e-12", (E,),
           "verify's verdict without the comparison of the logged frames"),
    # --- issue 24, second pass: quantities only checked to be safe (tests/test_exactness_more.py)
    Mutant("position_damper_form", "compiled/stages/limits.py",
           "                    phi = gain * up / zone",
           "                    phi = gain * up / dt", (X,),
           "the position limit's damper form normalised by dt, as the step form (compiled)"),
    Mutant("position_damper_zone_numpy", "limits/joint_interval.py",
           "                phi = gain * up / zone if up < zone else np.inf",
           "                phi = gain * up / zone", (X,),
           "the damper form's bound applied outside its zone too (numpy twin)"),
    Mutant("gerschgorin_radius", "compiled/linalg.py",
           "            if j != i:",
           "            if j >= 0:", (X,),
           "the Gerschgorin radius summing the diagonal too (a bound still, but <= 0)"),
    Mutant("gerschgorin_radius_numpy", "damping.py",
           "            lam = np.min(np.diag(S) - (np.abs(S).sum(axis=1) - np.abs(np.diag(S))))",
           "            lam = np.min(np.diag(S) - np.abs(S).sum(axis=1))", (X,),
           "the same in VariableDamping.sigma_min"),
    Mutant("cond_scaled_squared", "compiled/stages/damping.py",
           "        diag[L.D_CONDS] = np.sqrt(ev[5] / ev[0]) if ev[0] > 0.0 else np.inf",
           "        diag[L.D_CONDS] = ev[5] / ev[0] if ev[0] > 0.0 else np.inf", (X,),
           "cond_scaled as the Gram matrix's condition number, the square of J's"),
    Mutant("n_limits_joints_only", "compiled/stages/solve.py",
           "    for i in range(n + nr):",
           "    for i in range(n):", (X,),
           "n_limits counting the active joint bounds only, not the damper rows"),
    Mutant("relaxed_row_multiplier", "compiled/stages/solve.py",
           "        lim[n + r, 7] = lam2[nv + r]",
           "        lim[n + r, 7] = lam2[n + r]", (X,),
           "a relaxed row's multiplier read from its slack's bound, not the row"),
    Mutant("obstacle_row_indices", "compiled/stages/limits.py",
           "                _lim_row(lim[r0 + nr], L.C_OBST, j, k, rec[1], rlo[nr])",
           "                _lim_row(lim[r0 + nr], L.C_OBST, k, j, rec[1], rlo[nr])", (X,),
           "an obstacle row reported as (obstacle, body) instead of (body, obstacle)"),
    Mutant("prediction_no_feed_forward", "compiled/stages/limits.py",
           "        dd = rff[r]",
           "        dd = 0.0", (X,),
           "the damper prediction without the obstacle's motion u^T v"),
    Mutant("self_prediction_slot", "compiled/stages/limits.py",
           "            rslot[nr] = m * no + p",
           "            rslot[nr] = p", (X,),
           "a self pair's prediction stored in an obstacle pair's slot"),
    Mutant("verify_no_self", "verify.py",
           "    ok = kin_ok and dobs.ok and dself.ok and euler <= TOL_EULER",
           "    ok = kin_ok and dobs.ok and euler <= TOL_EULER", (X,),
           "verify's verdict without the self distances"),
    Mutant("verify_distance_field", "verify.py",
           "            self.max_diff <= TOL_DISTANCE_CYLINDER",
           "            self.max_depth_diff <= TOL_DISTANCE_CYLINDER", (X,),
           "verify's distance check reading the overlap depth for the separated distance"),
    Mutant("verify_no_bound_check", "verify.py",
           "            and self.bound_violations == 0",
           "            and self.sign_disagreements == 0", (X,),
           "verify's distance check without the lower-bound steps"),
    Mutant("summary_self_column", "outputs/log.py",
           '        "min_dmin_self_m": mn("dmin_self"),',
           '        "min_dmin_self_m": mn("dmin_obstacle"),', (X,),
           "the summary's smallest self distance taken from the obstacle column"),
    Mutant("warning_self_depth", "simulation.py",
           '    dob, dse = lo.get("dmin_obstacle", np.inf), lo.get("dmin_self", np.inf)',
           '    dob, dse = lo.get("dmin_obstacle", np.inf), lo.get("dmin_obstacle", np.inf)',
           (X,), "the LimitWarning's self depth read from the obstacle column"),
]  # fmt: skip


def clear_numba_cache() -> None:
    for p in SRC.rglob("__pycache__/*"):
        if p.suffix in (".nbi", ".nbc"):
            p.unlink(missing_ok=True)


def _dirty(files: list[Path]) -> list[str]:
    out = subprocess.run(["git", "status", "--porcelain", "--", *map(str, files)], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout  # fmt: skip
    return out.splitlines()


def _apply(m: Mutant) -> tuple[Path, str]:
    path = SRC / m.file
    text = path.read_text()
    lines = text.split("\n")
    hits = [i for i, ln in enumerate(lines) if ln == m.old]
    if len(hits) != 1:
        raise SystemExit(f"{m.name}: the line is in {m.file} {len(hits)} times, not once "
                         f"(re-point the mutant): {m.old.strip()!r}")  # fmt: skip
    lines[hits[0]] = m.new
    path.write_text("\n".join(lines))
    return path, text


def run_one(m: Mutant, timeout: float) -> tuple[str, float, str]:
    path, original = _apply(m)
    t0 = time.perf_counter()
    try:
        clear_numba_cache()
        env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
        # -n 0: one process, so -x stops at the first failure (addopts asks for xdist workers)
        cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-rfE", "-p", "no:cacheprovider",
               "-n", "0", *m.tests]  # fmt: skip
        by = ""
        try:
            r = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True,
                               timeout=timeout)  # fmt: skip
            status = "survived" if r.returncode == 0 else "killed"
            failed = [ln.split()[1] for ln in r.stdout.splitlines()
                      if ln.startswith(("FAILED ", "ERROR "))]  # fmt: skip
            by = failed[0].split("::", 1)[-1] if failed else ""
            if r.returncode not in (0, 1):
                status += f" (pytest exit {r.returncode})"
        except subprocess.TimeoutExpired:
            status = "killed (timeout)"
    finally:
        path.write_text(original)
        clear_numba_cache()
    return status, time.perf_counter() - t0, by


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", help="mutant names")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--timeout", type=float, default=900.0, help="per mutant (s)")
    ap.add_argument("--tests", nargs="+", metavar="FILE",
                    help="run these test files instead of each mutant's own (e.g. the tests "
                         "that existed before its own, to see that it survived them)")  # fmt: skip
    args = ap.parse_args(argv)
    chosen = [m for m in MUTANTS if not args.only or m.name in args.only]
    if args.only and len(chosen) < len(set(args.only)):
        unknown = sorted(set(args.only) - {m.name for m in MUTANTS})
        raise SystemExit(f"unknown mutant(s): {' '.join(unknown)}")
    if args.tests:
        chosen = [replace(m, tests=tuple(args.tests)) for m in chosen]
    if args.list:
        for m in chosen:
            print(f"{m.name:26s} {m.file:24s} {' '.join(m.tests)}")
        return 0
    files = sorted({SRC / m.file for m in chosen})
    if _dirty(files):
        print("refusing to run: uncommitted changes in " + ", ".join(_dirty(files)))
        return 2

    def _term(signum, frame):  # SIGTERM/SIGHUP: unwind through the finally blocks
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _term)
    signal.signal(signal.SIGHUP, _term)
    results = []
    try:
        for m in chosen:
            status, secs, by = run_one(m, args.timeout)
            results.append((m, status, secs))
            print(f"{m.name:26s} {status:10s} {secs:5.0f} s  by {by or '-'}  ({m.why})",
                  flush=True)  # fmt: skip
    except KeyboardInterrupt:
        print("interrupted: files restored", file=sys.stderr)
        return 130
    finally:
        left = _dirty(files)
        if left:
            print("WARNING: tree left dirty: " + ", ".join(left), file=sys.stderr)
    killed = sum(s.startswith("killed") for _, s, _ in results)
    print(f"{killed}/{len(results)} killed")
    return 0 if killed == len(results) else 1


if __name__ == "__main__":
    raise SystemExit(main())
