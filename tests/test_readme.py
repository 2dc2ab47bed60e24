"""README.md stays a page a newcomer reads in ten minutes (issue 28): under 250 lines,
with a table that leads to every docs page, where the rest lives."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()


def test_the_readme_is_under_250_lines():
    assert len(README.splitlines()) < 250


def test_the_docs_table_has_one_row_per_docs_page():
    linked = re.findall(r"^\| \[([^\]]+)\]\(\1\) \| \S", README, flags=re.M)
    pages = sorted(str(p.relative_to(REPO)) for p in (REPO / "docs").glob("*.md"))
    assert sorted(linked) == sorted([*pages, "benchmarks/README.md"])
    assert all((REPO / page).is_file() for page in linked)
