"""kutta.baselines sits beside agents: it imports no experiments, cli or plotting, and
stable-baselines3 only when a baseline runs."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[3] / "src" / "kutta" / "baselines"
FORBIDDEN = ("kutta.experiments", "kutta.cli", "kutta.plotting", "matplotlib")
#: The modules that subclass SB3's classes and so import it at module level (guarded).
SB3_MODULES = {"vec_env.py", "callback.py"}


def _module_level(node: ast.AST) -> list[ast.AST]:
    """``node``'s statements outside any function (inside try/if blocks too)."""
    found: list[ast.AST] = []
    for child in ast.iter_child_nodes(node):
        if not isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
            found.append(child)
            found.extend(_module_level(child))
    return found


def _imports(path: Path, everywhere: bool) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    nodes = ast.walk(tree) if everywhere else iter(_module_level(tree))
    names: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
    return names


def test_no_upward_imports_even_lazy_ones() -> None:
    offences = [
        f"{path.name} imports {name}"
        for path in sorted(PACKAGE.glob("*.py"))
        for name in _imports(path, everywhere=True)
        if any(name == bad or name.startswith(bad + ".") for bad in FORBIDDEN)
    ]
    assert offences == []


def test_stable_baselines3_is_imported_lazily() -> None:
    eager = sorted(
        path.name
        for path in PACKAGE.glob("*.py")
        if any(n.startswith("stable_baselines3") for n in _imports(path, everywhere=False))
    )
    assert set(eager) == SB3_MODULES
    code = (
        "import sys, kutta.baselines, kutta.baselines.config, kutta.baselines.training, "
        "kutta.baselines.weights, kutta.cli; "
        "print('stable_baselines3' in sys.modules)"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"
