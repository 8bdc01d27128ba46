"""The import arrows of STYLE.md: physics knows nothing of learning, environments or plots.

Three rules: no layer imports a layer above it at module level; no module of ``kutta``
imports, however lazily (inside a function, or for type checking only), a module that
imports it back; no command function in ``kutta.cli`` is longer than 60 lines.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

SOURCE = Path(__file__).resolve().parents[2] / "src" / "kutta"

_PHYSICS = ("gymnasium", "torch", "matplotlib", "kutta.envs", "kutta.agents", "kutta.cli")
#: Packages each layer must not import at module level.
FORBIDDEN = {
    "analysis": (*_PHYSICS, "kutta.plotting", "kutta.experiments"),
    "sleigh": (*_PHYSICS, "kutta.plotting", "kutta.experiments"),
    "panel": (*_PHYSICS, "kutta.plotting", "kutta.experiments"),
    "tracking": (*_PHYSICS, "kutta.experiments"),
    "identify": ("gymnasium", "torch", "kutta.agents", "kutta.cli", "kutta.envs"),
    "envs": ("torch", "kutta.agents", "kutta.cli", "kutta.experiments"),
    "plotting": ("torch", "gymnasium", "kutta.cli", "kutta.agents", "kutta.experiments"),
    "agents": ("matplotlib", "kutta.plotting", "kutta.cli", "kutta.experiments"),
    "experiments": ("kutta.cli",),
}
#: Longest command function in ``kutta.cli`` [lines, decorators and docstring included].
CLI_FUNCTION_LINES = 60


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: set[str] = set()
    for node in tree.body:  # module level only: lazy imports inside functions are allowed
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
    return names


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_layer_does_not_import_upwards(layer: str) -> None:
    files = sorted((SOURCE / layer).glob("**/*.py"))
    if not files:
        pytest.skip(f"layer {layer} has no modules yet")
    offences = [
        f"{path.relative_to(SOURCE)} imports {name}"
        for path in files
        for name in _imports(path)
        if any(name == bad or name.startswith(bad + ".") for bad in FORBIDDEN[layer])
    ]
    assert offences == []


def _module_name(path: Path) -> str:
    parts = path.relative_to(SOURCE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _all_imports(path: Path, modules: set[str]) -> Iterator[str]:
    """Every kutta module ``path`` imports anywhere (functions, ``TYPE_CHECKING`` included).

    ``from package import name`` counts as an import of the submodule ``package.name``
    when there is one, else of the package itself.
    """
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names if alias.name in modules)
        elif isinstance(node, ast.ImportFrom) and node.module in modules:
            for alias in node.names:
                submodule = f"{node.module}.{alias.name}"
                yield submodule if submodule in modules else node.module


def _import_graph() -> dict[str, set[str]]:
    paths = {_module_name(p): p for p in SOURCE.glob("**/*.py")}
    modules = set(paths)
    return {name: set(_all_imports(path, modules)) - {name} for name, path in paths.items()}


def _cycle_through(graph: dict[str, set[str]], start: str) -> list[str] | None:
    """A shortest import path from ``start`` back to ``start``, or None."""
    paths = {start: [start]}
    frontier = [start]
    while frontier:
        following = []
        for name in frontier:
            for target in sorted(graph[name]):
                if target == start:
                    return [*paths[name], start]
                if target not in paths:
                    paths[target] = [*paths[name], target]
                    following.append(target)
        frontier = following
    return None


def test_no_module_imports_one_that_imports_it_back() -> None:
    graph = _import_graph()
    # A package's __init__ re-exporting its own modules is no cycle of the design.
    for name in graph:
        graph[name] = {t for t in graph[name] if not name.startswith(t + ".")}
    cycles = [" -> ".join(c) for name in sorted(graph) if (c := _cycle_through(graph, name))]
    assert cycles == []


def test_cli_commands_stay_short() -> None:
    long = []
    for path in sorted((SOURCE / "cli").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef):
                start = min([node.lineno, *(d.lineno for d in node.decorator_list)])
                lines = (node.end_lineno or node.lineno) - start + 1
                if lines > CLI_FUNCTION_LINES:
                    long.append(f"{path.name}:{node.name} ({lines} lines)")
    assert long == []
