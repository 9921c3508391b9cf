"""The import structure of src/ehst, read with ``ast`` (nothing is imported): no cycle among the
modules' module-level imports, and no import of an underscore module from another package."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"


def modules(src: Path = SRC) -> dict[str, Path]:
    """Dotted module name -> file, for every module of ``src/ehst`` (packages by their name)."""
    found = {}
    for path in sorted((src / "ehst").rglob("*.py")):
        name = ".".join(path.relative_to(src).with_suffix("").parts)
        found[name.removesuffix(".__init__")] = path
    return found


def module_level_imports(name: str, path: Path, known) -> set[str]:
    """The ehst modules ``name`` imports at module level (``from pkg import sub`` counts as
    ``pkg.sub`` when that is a module; the parents a dotted import runs are not counted)."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    targets = set()
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                parts = parts[: len(parts) - node.level + 1]
                base = ".".join(parts + ([base] if base else []))
            targets |= {f"{base}.{a.name}" if f"{base}.{a.name}" in known else base
                        for a in node.names}
        elif isinstance(node, ast.Import):
            targets |= {a.name for a in node.names}
    return {t for t in targets if t in known and t != name and not name.startswith(t + ".")}


def import_graph(src: Path = SRC) -> dict[str, set[str]]:
    known = modules(src)
    return {name: module_level_imports(name, path, known) for name, path in known.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import cycles (strongly connected components of more than one module)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def private_imports(graph: dict[str, set[str]], src: Path = SRC) -> list[str]:
    """``a imports b._x`` lines where ``_x`` is an underscore module of another package."""
    known = modules(src)
    bad = []
    for name, targets in graph.items():
        package = name.rsplit(".", 1)[0] if known[name].name != "__init__.py" else name
        for target in targets:
            owner, _, last = target.rpartition(".")
            if last.startswith("_") and not last.startswith("__") and owner != package:
                bad.append(f"{name} imports {target}")
    return sorted(bad)


def test_no_import_cycle_among_ehst_modules():
    graph = import_graph()
    assert len(graph) > 50  # the walk found the package
    assert cycles(graph) == []


def test_no_module_imports_an_underscore_module_of_another_package():
    assert private_imports(import_graph()) == []


def test_the_checks_find_a_cycle_and_a_private_import(tmp_path):
    # a two-module cycle through a relative import, and a cross-package private import
    package = tmp_path / "ehst"
    (package / "sub").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "sub" / "__init__.py").write_text("")
    (package / "sub" / "_hidden.py").write_text("")
    (package / "a.py").write_text("from . import b\nfrom .sub import _hidden\n")
    (package / "b.py").write_text("def f():\n    from . import a\nfrom .a import f as g\n")
    graph = import_graph(tmp_path)
    assert cycles(graph) == [["ehst.a", "ehst.b"]]
    assert private_imports(graph, tmp_path) == ["ehst.a imports ehst.sub._hidden"]
