"""The code base stays ruff-clean (ruff is a test extra)."""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_clean():
    ruff = shutil.which("ruff")
    if ruff is None:
        pytest.skip("ruff not installed (pip install -e '.[test]')")
    dirs = [d for d in ("src", "tests", "benchmarks", "examples", "scripts") if (ROOT / d).exists()]
    res = subprocess.run([ruff, "check", *dirs], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout[-3000:]
