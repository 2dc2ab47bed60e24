"""What may import what: the command line sits on top of the library, and the examples
are what users copy, so neither the library nor an example imports ``haptic_drake.cli``
(counting imports inside functions)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def imported_modules(path: Path) -> set[str]:
    """Every module a file imports, at any depth of its code."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found |= {f"{node.module}.{alias.name}" for alias in node.names}
    return found


def _imports_cli(path: Path) -> bool:
    return any(m == "haptic_drake.cli" or m.startswith("haptic_drake.cli.")
               for m in imported_modules(path))


def test_the_examples_use_the_library_not_the_command_line():
    offenders = [p.name for p in sorted((ROOT / "examples").glob("*.py")) if _imports_cli(p)]
    assert not offenders, f"examples importing haptic_drake.cli: {offenders}"


def test_no_library_module_imports_the_command_line():
    library = [p for p in sorted((ROOT / "haptic_drake").rglob("*.py"))
               if "cli" not in p.relative_to(ROOT / "haptic_drake").parts]
    allowed = {"__main__.py"}  # ``python -m haptic_drake`` is the command line
    offenders = [str(p.relative_to(ROOT / "haptic_drake")) for p in library
                 if p.name not in allowed and _imports_cli(p)]
    assert not offenders, offenders


def test_no_benchmark_edits_the_import_path():
    """A benchmark that needs the tests' helpers runs as a module from the repository
    root (``python -m benchmarks.bench_grasp``), not by editing ``sys.path``."""
    offenders = [p.name for p in sorted((ROOT / "benchmarks").glob("*.py"))
                 if "sys.path" in p.read_text(encoding="utf-8")]
    assert not offenders, offenders
