"""The packages import each other one way, as the README's Layout section draws them, and no
module imports itself through others. Every import counts: at module level, inside functions, and under
`TYPE_CHECKING`."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("rpl", "reasoning", "projection", "arplace", "rules")
LAYERS = ("rpl.sexp", "reasoning", "projection", "arplace", "rpl", "rules", "rpl.evaluation",
          "rpl.view", "rpl.cli")
"""From the bottom up: a module may import its own layer and the layers below it."""


ENTRY_POINTS = {"rpl.__main__": "rpl.cli"}
"""Modules that belong to a layer other than their package's: `python -m rpl` is the CLI."""


def layer(module: str) -> int:
    """The index in LAYERS of the layer a module belongs to (the longest matching prefix)."""
    module = ENTRY_POINTS.get(module, module)
    best = max((p for p in LAYERS if module == p or module.startswith(p + ".")), key=len)
    return LAYERS.index(best)


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(source: str, module: str) -> set[str]:
    """The project modules a module's source imports (at any depth of its code, for any reason)."""
    found: set[str] = set()
    package = module if source_is_package(module) else module.rpartition(".")[0]
    stack: list[ast.AST] = [ast.parse(source)]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1]
                                + ([base] if base else []))
            for a in node.names:  # `from pkg import submodule` depends on the submodule only
                found.add(f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base)
        stack.extend(ast.iter_child_nodes(node))
    return {m for m in found if m.split(".")[0] in PACKAGES and m in MODULES}


def source_is_package(module: str) -> bool:
    return (ROOT / module.replace(".", "/") / "__init__.py").exists()


MODULES = {module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}


def import_graph(modules: dict[str, Path], extra: dict[str, set[str]] | None = None) -> dict[str, set[str]]:
    graph = {m: imports(p.read_text(), m) - {m} for m, p in modules.items()}
    for m, more in (extra or {}).items():
        graph.setdefault(m, set()).update(more)
    return graph


def layering_violations(graph: dict[str, set[str]]) -> list[str]:
    """`a imports b` for every import that points up the layers."""
    return sorted(f"{a} imports {b}" for a, targets in graph.items() for b in targets
                  if layer(b) > layer(a) and not b.startswith(a + "."))


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, on_stack, stack, out, counter = {}, {}, set(), [], [], [0]
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        m = stack.pop()
                        on_stack.discard(m)
                        component.append(m)
                        if m == node:
                            break
                    if len(component) > 1:
                        out.append(sorted(component))
            elif child not in index:
                index[child] = low[child] = counter[0]
                counter[0] += 1
                stack.append(child)
                on_stack.add(child)
                work.append((child, iter(sorted(graph.get(child, ())))))
            elif child in on_stack:
                low[node] = min(low[node], index[child])
    return out


def test_imports_point_down_the_layers():
    assert layering_violations(import_graph(MODULES)) == []


def test_no_module_imports_itself_through_others():
    assert cycles(import_graph(MODULES)) == []


@pytest.mark.parametrize("module, bad", [
    ("rpl.sexp.terms", "reasoning.engine"),
    ("projection.world", "rpl.interpreter"),
    ("reasoning.trace", "projection.world"),
    ("rpl.interpreter", "rpl.cli.project"),
])
def test_the_check_catches_an_import_up_the_layers(module, bad):
    assert layering_violations(import_graph(MODULES, {module: {bad}})) == [f"{module} imports {bad}"]


def test_the_check_counts_an_import_inside_a_function():
    source = "def f():\n    from rpl.interpreter import Interpreter\n"
    assert imports(source, "projection.world") == {"rpl.interpreter"}


def test_the_check_counts_an_import_for_type_checkers():
    source = ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
              "    from projection.world import World\n")
    assert imports(source, "reasoning.trace") == {"projection.world"}


def test_the_check_catches_a_cycle():
    graph = import_graph(MODULES, {"rpl.sexp.syntax": {"rpl.sexp.terms"}})
    assert ["rpl.sexp.syntax", "rpl.sexp.terms"] in cycles(graph)
