"""Every claim row of ``redundancy reproduce``, recomputed from the logs it writes.

For each row, the quantities its checks name (run, log columns, reduction) are recomputed
here from ``runs/<name>.csv`` with this file's own reductions, each check is re-judged (an
order, or ours/book within the stated factor), and the verdict is derived again: the test
fails if the table says "holds" while a named quantity goes the other way, or if a shown
value is not the logged one.
"""

import csv
import math

import numpy as np
import pytest

from redundancy import reproduce as R

# one pytest-xdist worker runs the whole module: its tests share one reproduce run
pytestmark = pytest.mark.xdist_group("test_claims")

# rows per figure; a new row must be added here (and so gets its test)
ROWS = {
    "3.12": 4, "3.13": 4, "3.14": 3, "3.15": 3, "3.17": 4, "avoidance": 2, "panda": 4,
    "hard-limits": 3, "3.17-map": 0,
}  # fmt: skip
FACTOR = 3.0  # the factor docs/rediestro.md states


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("claims")
    return out, R.reproduce(out)


_LOGS: dict = {}


def _log(out, run):
    key, cache = (str(out), run), _LOGS
    if key not in cache:
        with (out / "runs" / f"{run}.csv").open() as fh:
            rows = [r for r in csv.reader(fh) if r and not r[0].startswith("#")]
        head = rows[0]
        cache[key] = {h: np.array([float(r[i]) for r in rows[1:]])
                      for i, h in enumerate(head) if h != "active"}
    return cache[key]


def _value(q, out):
    c = _log(out, q["run"])
    xs = [c[k] for k in q["cols"]]
    if q["red"] == "final":
        v = xs[0][-1]
    elif q["red"] == "maxstep":
        v = max(abs(b - a) for a, b in zip(xs[0][:-1], xs[0][1:], strict=True))
    elif q["red"] == "at_min_of":
        key = c[q["key"]]
        k = min((i for i in range(len(key)) if math.isfinite(key[i])), key=lambda i: key[i])
        v = xs[0][k]
    else:
        vals = [float(x) for a in xs for x in a if math.isfinite(x)]
        v = {"max": max(vals), "min": min(vals), "absmax": max(abs(x) for x in vals)}[q["red"]]
    return float(v) * q["scale"] + q["offset"]


def _judge(check, out):
    a = _value(check["a"], out)
    assert a == pytest.approx(check["a_val"], rel=1e-6, abs=1e-9), check["text"]
    if check["kind"] == "order":
        b = _value(check["b"], out) if isinstance(check["b"], dict) else float(check["b"])
        assert b == pytest.approx(check["b_val"], rel=1e-6, abs=1e-9), check["text"]
        return {"<": a < b, "<=": a <= b, ">": a > b, ">=": a >= b}[check["rel"]]
    book = check["book"]
    if isinstance(book, list | tuple):
        r = 1.0 if book[0] <= a <= book[1] else a / (book[0] if a < book[0] else book[1])
    else:
        r = a / book
    return 1.0 / FACTOR <= r <= FACTOR


def test_factor_is_the_documented_one():
    assert R.FACTOR == FACTOR


def test_every_row_has_its_test(report):
    _, rep = report
    assert len(rep["rows"]) == sum(ROWS.values())


@pytest.mark.parametrize("fig,k", [(f, k) for f, n in ROWS.items() for k in range(n)])
def test_claim_row_verdict_follows_from_the_logs(report, fig, k):
    out, rep = report
    start = 0
    for f in R.FIGURES:
        if f == fig:
            break
        start += ROWS[f]
    row = rep["rows"][start + k]
    assert row["checks"], row["claim"]
    ok = []
    for check in row["checks"]:
        passed = _judge(check, out)
        assert passed == check["ok"], check["shown"]
        assert check["shown"].endswith("✓" if passed else "✗"), check["shown"]
        ok.append(passed)
    verdict = "holds" if all(ok) else ("does not hold" if not any(ok) else "partly")
    assert row["verdict"] == verdict, row["claim"]
    assert row["holds"] == (verdict == "holds")
    if verdict != "holds":
        assert row["why"], f"{row['figure']}: a failing check needs its reason"
    line = next(ln for ln in (out / "summary.md").read_text().splitlines()
                if ln.startswith(f"| {row['figure']} | {row['claim']} |"))
    assert f"| {verdict} |" in line or f"| **{verdict}** |" in line


def test_headline_counts_each_verdict(report):
    out, rep = report
    h = rep["headline"]
    assert sum(h.values()) == len(rep["rows"])
    for v in R.VERDICTS:
        assert h[v] == sum(r["verdict"] == v for r in rep["rows"])
    text = (out / "summary.md").read_text()
    assert f"{h['holds']} hold, {h['partly']} partly, {h['does not hold']} do not hold" in text


def _entry_jump(c):
    """|change of ‖q_dot‖| (rad/s) in the step the obstacle first enters the SOI."""
    k = int(np.argmax(c["n_active"] > 0))
    assert k > 0 and c["n_active"][k - 1] == 0
    return abs(c["qd_norm"][k] - c["qd_norm"][k - 1]), k


ENTRY_JUMP_BOUND = 0.2  # rad/s per 10 ms step on moca_smooth: docs/design.md


def test_smooth_schedule_shrinks_the_entry_pulse_but_does_not_remove_it(runs):
    smooth, fixed = runs("moca_smooth"), runs("fig3_17_w1e-2")  # same W_c = 1e-2 per mm^2
    js, ks = _entry_jump(smooth)
    jf, kf = _entry_jump(fixed)
    assert ks == kf  # the same object reaches the SOI at the same step
    # the entry is where the obstacle distance crosses the SOI margin (30 mm)
    d = smooth["dmin_obstacle"]
    assert d[ks] < 0.030 and not d[ks - 1] < 0.030
    assert js < 0.5 * jf  # smaller than the book's constant weight ...
    assert js < ENTRY_JUMP_BOUND  # ... below the documented bound ...
    assert js > 0.05  # ... but a pulse still: the docs must not say "no pulse"
    # and no later step of the smooth run jumps more than its entry step
    assert np.abs(np.diff(smooth["qd_norm"])).max() <= js + 1e-12
