"""The import arrows of STYLE.md: physics knows nothing of learning, environments or plots."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SOURCE = Path(__file__).resolve().parents[2] / "src" / "kutta"

#: Packages each layer must not import at module level.
FORBIDDEN = {
    "sleigh": (
        "gymnasium",
        "torch",
        "matplotlib",
        "kutta.envs",
        "kutta.agents",
        "kutta.cli",
        "kutta.plotting",
    ),
    "panel": (
        "gymnasium",
        "torch",
        "matplotlib",
        "kutta.envs",
        "kutta.agents",
        "kutta.cli",
        "kutta.plotting",
    ),
    "tracking": ("gymnasium", "torch", "matplotlib", "kutta.envs", "kutta.agents", "kutta.cli"),
    "identify": ("gymnasium", "torch", "kutta.agents", "kutta.cli", "kutta.envs"),
    "envs": ("torch", "kutta.agents", "kutta.cli"),
    "plotting": ("torch", "gymnasium", "kutta.cli", "kutta.agents"),
    "agents": ("kutta.cli",),
    "experiments": ("kutta.cli",),
}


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
