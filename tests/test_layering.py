"""The packages' layering, proved from the imports (issue 22): every ``import`` of every module, the ones
inside functions too, goes down the layers or stays in its package.

Layers, lowest first: ``empact_msgs_py`` (the contract, the ROS glue, the executors) → ``empact_plant`` →
``empact_control`` and ``empact_strategy`` (siblings: neither imports the other) → ``empact_ws``.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LAYER = {"empact_msgs_py": 0, "empact_plant": 1, "empact_control": 2, "empact_strategy": 2, "empact_ws": 3}
PACKAGES = [ROOT / "src" / name / name for name in ("empact_msgs_py", "empact_plant", "empact_control",
                                                      "empact_strategy")] + [ROOT / "empact_ws" / "empact_ws"]


def _module(path: Path, package_dir: Path) -> str:
    parts = list(path.relative_to(package_dir.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports() -> dict[str, set[str]]:
    """Module → the project modules it imports (absolute imports; ``from m import n`` gives ``m.n``, which
    :func:`resolve` maps to the submodule ``m.n`` or else to ``m``)."""
    out: dict[str, set[str]] = {}
    for package_dir in PACKAGES:
        for path in package_dir.rglob("*.py"):
            found: set[str] = set()
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.Import):
                    found.update(a.name for a in node.names)
                elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                    found.update(f"{node.module}.{a.name}" for a in node.names)  # a submodule, or a name in it
            out[_module(path, package_dir)] = {m for m in found if m.split(".")[0] in LAYER}
    return out


KNOWN_CYCLES: dict[tuple[str, ...], str] = {}
"""Import cycles between modules still to be broken, each with why it is there. A new one fails."""


def resolve(target: str, modules: set[str]) -> str | None:
    """The project module ``target`` names: itself, else its longest prefix that is a module."""
    parts = target.split(".")
    for k in range(len(parts), 0, -1):
        if ".".join(parts[:k]) in modules:
            return ".".join(parts[:k])
    return None


def cycles() -> set[tuple[str, ...]]:
    """The strongly connected components of more than one module of the import graph (Tarjan)."""
    graph = imports()
    modules = set(graph)
    edges = {m: {r for t in ts if (r := resolve(t, modules)) not in (None, m)} for m, ts in graph.items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: set[tuple[str, ...]] = set()

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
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
                found.add(tuple(sorted(component)))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def test_no_import_cycle_between_modules() -> None:
    found = cycles()
    assert found - set(KNOWN_CYCLES) == set(), "new import cycles"
    assert set(KNOWN_CYCLES) - found == set(), "gone: take them off KNOWN_CYCLES"


def test_the_walk_sees_every_package() -> None:
    mods = imports()
    assert {m.split(".")[0] for m in mods} == set(LAYER)
    assert "empact_ws.run.graph.run_graph" in mods["empact_ws.cli.run"]  # one inside a function ('empact run') is seen


def test_no_package_imports_upward_or_sideways() -> None:
    found = sorted((mod, target) for mod, targets in imports().items() for target in targets
                   if target.split(".")[0] != mod.split(".")[0]
                   and LAYER[target.split(".")[0]] >= LAYER[mod.split(".")[0]])
    assert found == [], "imports against the layers (a package imports only lower ones)"
