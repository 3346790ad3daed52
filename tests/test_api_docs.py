"""docs/api.md is what scripts/api_docs.py generates from the current docstrings."""

import runpy
from pathlib import Path

SCRIPT = Path(__file__).resolve().parent.parent / "scripts" / "api_docs.py"


def test_api_reference_is_up_to_date():
    ns = runpy.run_path(str(SCRIPT))
    text = ns["render"]()
    assert "class `Robot(" in text and "`simulate(" in text and "pairs.format_report" in text
    assert ns["OUT"].read_text() == text, "docs/api.md is stale: run python scripts/api_docs.py"
