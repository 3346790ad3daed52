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


def test_pytest_shows_why_a_test_was_skipped(tmp_path):
    """The project's pytest options print each skip's reason (-rs), e.g. "chromium not
    found", so a skipped test is seen."""
    import sys

    (tmp_path / "test_one_skip.py").write_text(
        "import pytest\n\n\ndef test_x():\n    pytest.skip('chromium not found')\n"
    )
    res = subprocess.run(
        [sys.executable, "-m", "pytest", "-c", str(ROOT / "pyproject.toml"), "--rootdir",
         str(tmp_path), "-p", "no:cacheprovider", str(tmp_path / "test_one_skip.py")],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert res.returncode == 0, res.stdout[-2000:]
    assert "SKIPPED [1]" in res.stdout and "chromium not found" in res.stdout, res.stdout
