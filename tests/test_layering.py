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
    """Module → the project modules it imports (absolute imports; a ``from m import n`` counts as ``m``)."""
    out: dict[str, set[str]] = {}
    for package_dir in PACKAGES:
        for path in package_dir.rglob("*.py"):
            found: set[str] = set()
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.Import):
                    found.update(a.name for a in node.names)
                elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                    found.add(node.module)
            out[_module(path, package_dir)] = {m for m in found if m.split(".")[0] in LAYER}
    return out


def test_the_walk_sees_every_package() -> None:
    mods = imports()
    assert {m.split(".")[0] for m in mods} == set(LAYER)
    assert "empact_msgs_py.executor" in mods["empact_ws.graph"]  # an import inside a function is seen


def test_no_package_imports_upward_or_sideways() -> None:
    found = sorted((mod, target) for mod, targets in imports().items() for target in targets
                   if target.split(".")[0] != mod.split(".")[0]
                   and LAYER[target.split(".")[0]] >= LAYER[mod.split(".")[0]])
    assert found == [], "imports against the layers (a package imports only lower ones)"
