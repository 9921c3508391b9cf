"""The import structure of src/ehst, read with ``ast`` (nothing is imported): every import one
the layer table of docs/architecture.md allows, no cycle among the modules' module-level
imports, and no import of an underscore module from another package."""

from __future__ import annotations

import ast
import re
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"


def modules(src: Path = SRC) -> dict[str, Path]:
    """Dotted module name -> file, for every module of ``src/ehst`` (packages by their name)."""
    found = {}
    for path in sorted((src / "ehst").rglob("*.py")):
        name = ".".join(path.relative_to(src).with_suffix("").parts)
        found[name.removesuffix(".__init__")] = path
    return found


def module_level_imports(name: str, path: Path, known, everywhere: bool = False) -> set[str]:
    """The ehst modules ``name`` imports at module level (``everywhere``: inside functions
    too; ``from pkg import sub`` counts as ``pkg.sub`` when that is a module; the parents a
    dotted import runs are not counted)."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    targets = set()
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree) if everywhere else tree.body:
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


# ---------------------------------------------------------------- the layer table as data
ARCHITECTURE = Path(__file__).resolve().parents[1] / "docs" / "architecture.md"
_ROW = re.compile(r"^\| ([a-z]+) \| (.+?) \| (.+?) \| .+ \|$")
_ENTRY = re.compile(r"^([a-z]+)(?: \((.+)\))?$")


def layer_table(text: str | None = None) -> dict[str, tuple[set[str], dict[str, set[str]]]]:
    """The layer table of docs/architecture.md: layer -> (the first names under ``ehst`` of
    its packages and modules, {layer it may import: the modules of it allowed (empty: all)};
    ``{"*": set()}`` for "everything")."""
    text = ARCHITECTURE.read_text(encoding="utf-8") if text is None else text
    table = {}
    for line in text.splitlines():
        match = _ROW.match(line)
        if match is None or match.group(1) == "layer":
            continue
        layer, members, allowed = match.groups()
        names = {name.strip("/") for name in re.findall(r"`([^`]+)`", members)}
        may: dict[str, set[str]] = {}
        if allowed == "everything":
            may["*"] = set()
        elif allowed != "nothing":
            for entry in re.split(r", (?![^(]*\))", allowed):
                found = _ENTRY.match(entry)
                assert found, f"docs/architecture.md, layer {layer}: cannot read {entry!r}"
                may[found.group(1)] = set(re.findall(r"`([^`]+)`", found.group(2) or ""))
        table[layer] = (names, may)
    return table


def layer_of(module: str, table) -> str | None:
    """The layer of a dotted module name (the root package ``ehst`` is base)."""
    if module == "ehst":
        return "base"
    first = module.split(".")[1]
    return next((layer for layer, (names, _) in table.items() if first in names), None)


def _allowed_text(may: dict) -> str:
    return ", ".join(f"{k} ({', '.join(sorted(v))})" if v else k for k, v in may.items()) or \
        "nothing"


def layer_violations(src: Path = SRC, text: str | None = None) -> list[str]:
    """One line per import the layer table does not allow, naming both layers."""
    table, known = layer_table(text), modules(src)
    bad = []
    for name, path in known.items():
        layer = layer_of(name, table)
        if layer is None:
            bad.append(f"{name}: in no layer of docs/architecture.md")
            continue
        may = table[layer][1]
        for target in sorted(module_level_imports(name, path, known, everywhere=True)):
            other = layer_of(target, table)
            if other == layer or "*" in may:
                continue
            inner = target.split(".", 2)[2] if target.count(".") >= 2 else ""
            only = may.get(other)
            if only is None or only and not any(inner == m or inner.startswith(m + ".")
                                                for m in only):
                bad.append(f"{name} ({layer}) imports {target} ({other}): {layer} may import "
                           f"{_allowed_text(may)}")
    return bad


def test_every_import_is_one_the_layer_table_allows():
    table = layer_table()
    assert list(table) == ["base", "physics", "control", "fmi", "scenario", "analysis", "cosim",
                           "orchestration", "identify", "report", "cli"]
    assert layer_violations() == []


def test_the_layer_check_finds_an_upward_import(tmp_path):
    # physics importing the master, and the master a module of fmi its row does not name
    package = tmp_path / "ehst"
    for sub in ("physics", "cosim", "fmi"):
        (package / sub).mkdir(parents=True)
        (package / sub / "__init__.py").write_text("")
    (package / "__init__.py").write_text("")
    (package / "fmi" / "slave.py").write_text("")
    (package / "fmi" / "ports.py").write_text("")
    (package / "cosim" / "master.py").write_text("from ..fmi import ports\n"
                                                 "def f():\n    from ..fmi import slave\n")
    (package / "physics" / "plant.py").write_text("from ..cosim import master\n")
    cosim = _allowed_text(layer_table()["cosim"][1])
    assert layer_violations(tmp_path) == [
        f"ehst.cosim.master (cosim) imports ehst.fmi.slave (fmi): cosim may import {cosim}",
        "ehst.physics.plant (physics) imports ehst.cosim.master (cosim): physics may import "
        "base",
    ]
