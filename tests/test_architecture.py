"""The package's shape: no import cycles, lazy imports included.

The import graph is read from the sources (``ast``), counting imports inside functions
too: a cycle held apart by a lazy import is still a cycle.  Imports under ``if
TYPE_CHECKING:`` are annotations only and do not count, nor does the implicit import of
a parent package that every submodule import makes (``from adaptive_audit import
plotting`` is an edge to ``adaptive_audit.plotting``, not to ``adaptive_audit``).
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "src" / "adaptive_audit"


def _modules() -> dict[str, Path]:
    found = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = path
    return found


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    edges: set[str] = set()
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                continue
            if isinstance(child, ast.Import):
                edges.update(a.name for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                base = child.module or ""
                if child.level:
                    stem = package[:len(package) - (child.level - 1)]
                    base = ".".join(stem + ([child.module] if child.module else []))
                submodules = {f"{base}.{a.name}" for a in child.names} & set(modules)
                edges.update(submodules)
                if len(submodules) < len(child.names):
                    edges.add(base)  # a name defined in the module itself
            visit(child)

    visit(ast.parse(path.read_text(encoding="utf-8")))
    return {e for e in edges if e in modules and e != name}


def import_cycles() -> list[list[str]]:
    """The strongly connected components of the import graph with more than one module."""
    modules = _modules()
    graph = {name: _imports(name, path, modules) for name, path in modules.items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def strong(v: str) -> None:  # Tarjan's algorithm
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    return cycles


def test_the_graph_reader_sees_a_lazy_cycle(tmp_path, monkeypatch):
    """The check itself: a cycle closed only by an import inside a function is found."""
    fake = tmp_path / "adaptive_audit"
    fake.mkdir()
    (fake / "__init__.py").write_text("")
    (fake / "a.py").write_text("from adaptive_audit.b import thing\n")
    (fake / "b.py").write_text("def thing():\n    from adaptive_audit import a\n")
    (fake / "c.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                               "    from adaptive_audit.a import x\n")
    monkeypatch.setattr(sys.modules[__name__], "PACKAGE", fake)
    assert import_cycles() == [["adaptive_audit.a", "adaptive_audit.b"]]


def test_no_import_cycles():
    assert import_cycles() == []
