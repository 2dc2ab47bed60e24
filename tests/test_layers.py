"""What may import what: the command line sits on top of the library, and the examples
are what users copy, so neither the library nor an example imports ``haptic_drake.cli``
(counting imports inside functions)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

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


def _module_graph() -> dict[str, set[str]]:
    """haptic_drake's modules and what each imports of the package, at any depth of its
    code (``if TYPE_CHECKING:`` blocks, type hints only, left out)."""
    package = ROOT / "haptic_drake"
    modules = {}
    for path in package.rglob("*.py"):
        parts = path.relative_to(ROOT).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        modules[name] = path

    def owner(target: str) -> str | None:
        while target and target not in modules:
            target = target.rpartition(".")[0]
        return target or None

    graph = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.If) and getattr(node.test, "id", "") == "TYPE_CHECKING":
                node.body = []
        found = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                found |= {node.module, *(f"{node.module}.{a.name}" for a in node.names)}
            elif isinstance(node, ast.Import):
                found |= {a.name for a in node.names}
        is_package = path.name == "__init__.py"
        graph[name] = {o for o in map(owner, (f for f in found if f.startswith("haptic_drake")))
                       if o and o != name and not (is_package and o.startswith(name + "."))}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """The strongly connected components of more than one node (Tarjan)."""
    index, low, stack, on, found, counter = {}, {}, [], set(), [], [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(frozenset(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_import_cycle_among_modules():
    assert _cycles(_module_graph()) == []


def test_no_import_cycle_among_subpackages():
    """Between subpackages (a top-level module counts as its own): none. The catalogue's
    data and file format sit below the generators (``object_info``, ``object_catalog``),
    the registry above them (``catalog``), and the hand's facts below the configs
    (``hand_geometry``): docs/architecture.md."""
    modules = _module_graph()

    def part(name: str) -> str:
        pieces = name.split(".")
        return pieces[1] if len(pieces) > 2 or (ROOT / "haptic_drake" / pieces[-1]).is_dir() else name

    graph: dict[str, set[str]] = {}
    for name, targets in modules.items():
        graph.setdefault(part(name), set()).update(part(t) for t in targets if part(t) != part(name))
    assert _cycles(graph) == []


MAX_MODULE_LINES = 500
"""A module over this does several jobs (issue 26): split it by job."""


def test_no_module_is_over_500_lines():
    long = {str(p.relative_to(ROOT)): n for p in sorted((ROOT / "haptic_drake").rglob("*.py"))
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES}
    assert not long, f"modules over {MAX_MODULE_LINES} lines: {long}"


def test_the_names_that_moved_up_still_resolve_with_a_warning():
    import haptic_drake.approach_config as approach_config
    import haptic_drake.object_catalog as object_catalog
    from haptic_drake import catalog, config
    from haptic_drake.assets import user_catalog

    for module, name, home in ((object_catalog, "catalog_objects", user_catalog),
                               (object_catalog, "user_model_hashes", catalog),
                               (object_catalog, "user_approaches", catalog),
                               (approach_config, "per_object_approaches", config)):
        with pytest.deprecated_call(match=f"import it from {home.__name__}"):
            assert getattr(module, name) is getattr(home, name)
