"""The ``slow`` mark is given by name (``tests/conftest.py``): a renamed or moved test
would silently fall into the fast subset, so every listed id must name a test that exists."""

from __future__ import annotations

import ast
from pathlib import Path

from tests.conftest import SLOW_MODULES, SLOW_TESTS

ROOT = Path(__file__).resolve().parents[1]


def _test_names(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return {node.name for node in tree.body
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
            and node.name.startswith("test")}


def test_every_slow_module_and_test_id_names_a_test_that_exists():
    missing = [m for m in SLOW_MODULES if not (ROOT / m).is_file() or not _test_names(ROOT / m)]
    for node_id in SLOW_TESTS:
        module, name = node_id.split("::")
        path = ROOT / module
        if not path.is_file() or name not in _test_names(path):
            missing.append(node_id)
    assert not missing, f"tests/conftest.py lists tests that do not exist: {missing}"
    assert len(set(SLOW_MODULES)) == len(SLOW_MODULES) and len(set(SLOW_TESTS)) == len(SLOW_TESTS)
