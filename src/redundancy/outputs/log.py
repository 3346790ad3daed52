"""Write a run's log: ``log.csv`` (one row per step, SI units) and ``summary.json``."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np


def write_log(result, path: str | Path) -> Path:
    """``log.csv``: the columns of :class:`~redundancy.simulation.SimResult` plus ``active``
    (';'-joined active constraints). The last line is a ``# stopped: ...`` comment when
    the run ended early."""
    path = Path(path)
    cols = result.columns
    names = list(cols)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([*names, "active"])
        for k in range(len(result)):
            w.writerow([f"{cols[c][k]:.10g}" for c in names] + [result.active[k]])
        if not result.completed:
            fh.write(f"# stopped: {result.stop_reason}\n")
    return path


def read_log(path: str | Path) -> dict[str, np.ndarray]:
    """Read a ``log.csv`` back: numeric columns as float arrays, ``active`` as strings."""
    with Path(path).open() as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].startswith("#")]
    head, body = rows[0], rows[1:]
    out = {}
    for i, name in enumerate(head):
        vals = [r[i] for r in body]
        out[name] = np.array(vals, dtype=object) if name == "active" else np.array(vals, float)
    return out


def run_summary(result, scenario=None) -> dict:
    """Headline numbers of a run (SI units)."""
    c = result.columns

    def mx(name):
        v = c[name][np.isfinite(c[name])] if name in c else np.array([])
        return float(v.max()) if v.size else None

    def mn(name):
        v = c[name][np.isfinite(c[name])] if name in c else np.array([])
        return float(v.min()) if v.size else None

    n = sum(1 for k in c if k.startswith("q") and k[1:].isdigit())
    s = {
        "name": getattr(scenario, "name", ""),
        "steps": len(result),
        "completed": result.completed,
        "stop_reason": result.stop_reason,
        "max_ep_norm_m": mx("ep_norm"),
        "final_ep_norm_m": float(c["ep_norm"][-1]) if len(result) else None,
        "max_eo_norm_rad": mx("eo_norm"),
        "final_eo_norm_rad": float(c["eo_norm"][-1]) if len(result) else None,
        "max_cond": mx("cond"),
        "max_cond_scaled": mx("cond_scaled"),
        "max_wv": mx("wv"),
        "min_dmin_obstacle_m": mn("dmin_obstacle"),
        "min_dmin_self_m": mn("dmin_self"),
        "max_qd_norm": mx("qd_norm"),
        "q_min_rad": [mn(f"q{i + 1}") for i in range(n)],
        "q_max_rad": [mx(f"q{i + 1}") for i in range(n)],
        "penetration": bool(np.nansum(c["penetration"]) > 0) if len(result) else False,
    }
    return s


def write_summary(summary: dict, path: str | Path) -> Path:
    """Write a summary dict as JSON (inf and NaN become null)."""

    def clean(v):
        if isinstance(v, float) and not np.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [clean(x) for x in v]
        return v

    path = Path(path)
    path.write_text(json.dumps(clean(summary), indent=2))
    return path
