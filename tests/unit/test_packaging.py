"""Packaging: ranges in pyproject.toml, exact pins in the lock files, runtime and dev apart.

``pyproject.toml`` gives each runtime dependency a range; ``requirements.lock`` pins kutta's
runtime dependencies and theirs exactly (torch exactly 2.13.0, the CPU build a fresh clone
gets), ``requirements-dev.lock`` the test and development tools; ``./dev`` installs both.
"""

from __future__ import annotations

import importlib.metadata
import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[2]
#: Tools only the tests and linters need: never runtime pins.
DEV_TOOLS = ("pytest", "hypothesis", "ruff", "mypy", "ray", "stable-baselines3")


def _pins(name: str) -> dict[str, str]:
    pins = {}
    for line in (ROOT / name).read_text(encoding="utf-8").splitlines():
        if line.strip() and not line.startswith("#"):
            package, _, version = line.partition("==")
            assert version, f"{name}: {line!r} is not an exact pin"
            pins[canonicalize_name(package)] = version.strip()
    return pins


def _project() -> dict[str, object]:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]  # type: ignore[no-any-return]


def test_runtime_dependencies_are_ranges_that_hold_the_locked_versions() -> None:
    runtime = _pins("requirements.lock")
    requirements = [Requirement(text) for text in _project()["dependencies"]]  # type: ignore[attr-defined]
    for requirement in requirements:
        specifiers = list(requirement.specifier)
        assert specifiers, f"{requirement} has no range"
        assert all(s.operator != "==" for s in specifiers), f"{requirement} is an exact pin"
        name = canonicalize_name(requirement.name)
        assert name in runtime, f"{name} is not pinned in requirements.lock"
        assert requirement.specifier.contains(runtime[name]), (requirement, runtime[name])
    torch = next(r for r in requirements if r.name == "torch")
    assert torch.specifier.contains("2.3.0")
    assert runtime["torch"] == "2.13.0"


def test_python_range_is_the_one_the_code_needs() -> None:
    # kutta imports tomllib (Python 3.11+), so 3.10 is not claimed.
    assert _project()["requires-python"] == ">=3.11"


def test_runtime_and_dev_pins_are_apart() -> None:
    runtime, dev = _pins("requirements.lock"), _pins("requirements-dev.lock")
    assert set(runtime) & set(dev) == set()
    for tool in DEV_TOOLS:
        assert canonicalize_name(tool) in dev
        assert canonicalize_name(tool) not in runtime


def test_runtime_lock_is_closed_under_its_dependencies() -> None:
    """Every runtime pin's own requirements (on this platform) are runtime pins too."""
    runtime = _pins("requirements.lock")
    missing = set()
    for name in runtime:
        for text in importlib.metadata.requires(name) or []:
            requirement = Requirement(text)
            if requirement.marker is not None and not requirement.marker.evaluate({"extra": ""}):
                continue
            dependency = canonicalize_name(requirement.name)
            if dependency not in runtime and dependency != "setuptools":
                missing.add(f"{name} needs {dependency}")
    assert sorted(missing) == []


def test_dev_script_installs_and_hashes_both_lock_files() -> None:
    script = (ROOT / "dev").read_text(encoding="utf-8")
    assert "-r requirements.lock -r requirements-dev.lock" in script
    assert "cat requirements.lock requirements-dev.lock pyproject.toml" in script
