"""Who imports whom in pinflex, by layer: the picture of docs/architecture.md, and its checks.

    python scripts/import_graph.py [--modules]

Reads every module's import statements at module level (imports inside functions, which
pinflex keeps for heavy optional packages and the deprecated 0.1 names, are left out), maps each
module to its layer (the first package below ``pinflex``), prints the layers' dependencies, and
exits 1 if the layers form a cycle or a layer imports one above it in :data:`LAYERS`.
``--modules`` prints the module-level edges as well.
"""

from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "pinflex"

#: The layers, lowest first: each may import only the ones before it.
LAYERS = ("errors", "model", "ocp", "io", "methods", "results", "solvers", "viz", "validation",
          "paper", "app")
#: Modules outside the layers: the package's front door and its stand-ins for 0.1's paths.
OUTSIDE = ("__init__", "__main__", "_compat")


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def module_imports(path: Path) -> set[str]:
    """The pinflex modules that ``path`` imports at module level."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names if alias.name.startswith("pinflex"))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("pinflex"):
                found.add(target)
    return found


def layer(module: str) -> str:
    """The layer of a module: ``pinflex.ocp.costs.sum`` -> ``ocp``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def graph() -> dict[str, set[str]]:
    """{module: the pinflex modules it imports at module level}."""
    return {module_name(path): module_imports(path) for path in sorted(PACKAGE.rglob("*.py"))}


def layer_edges(edges: dict[str, set[str]]) -> dict[str, set[str]]:
    """{layer: the other layers it imports}, for the layers of :data:`LAYERS`."""
    result: dict[str, set[str]] = {name: set() for name in LAYERS}
    for module, targets in edges.items():
        source = layer(module)
        if source in OUTSIDE:
            continue
        result[source].update(layer(t) for t in targets if layer(t) != source)
    return result


def violations(edges: dict[str, set[str]]) -> list[str]:
    """Every import of a layer by one at or below it in :data:`LAYERS` (so none means no cycle)."""
    rank = {name: k for k, name in enumerate(LAYERS)}
    found = []
    for module, targets in sorted(edges.items()):
        source = layer(module)
        if source in OUTSIDE:
            continue
        for target in sorted(targets):
            other = layer(target)
            if other != source and (other not in rank or rank[other] > rank[source]):
                found.append(f"{module} imports {target}: layer {source} may not import {other}")
    return found


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--modules", action="store_true", help="print the module edges too")
    args = parser.parse_args()
    edges = graph()
    for source, targets in layer_edges(edges).items():
        below = [name for name in LAYERS if name in targets]
        print(f"{source:8} <- " + (", ".join(below) if below else "(nothing)"))
    if args.modules:
        for module, targets in sorted(edges.items()):
            print(f"  {module}: {', '.join(sorted(targets)) or '-'}")
    problems = violations(edges)
    for line in problems:
        print(f"VIOLATION {line}")
    print(f"{len(edges)} modules, {sum(map(len, edges.values()))} module-level imports, "
          f"{len(problems)} violations of the layer order")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
