"""The policy examples of README.md and docs/robot.md run as written."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import kutta
from kutta.tracking import Path as TrackPath

ROOT = Path(__file__).resolve().parents[3]
SHIPPED = ROOT / "policies" / "quick-low-speed"


def _python_blocks(markdown: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", markdown.read_text(encoding="utf-8"), re.S)


def test_the_shipped_policy_loads_with_its_environment() -> None:
    policy = kutta.Policy.load(SHIPPED)
    assert policy.environment is not None
    assert policy.environment.backend == "sleigh"
    assert (policy.torque_limit, policy.dt) == (4.0, 0.1)


def test_the_readme_loop_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    (block,) = [b for b in _python_blocks(ROOT / "README.md") if "kutta.Policy.load" in b]
    assert len(block.strip().splitlines()) <= 5
    monkeypatch.chdir(ROOT)
    scope = {"gym": gym, "np": np, "kutta": kutta}
    exec(block, scope)
    assert scope["observation"].shape == (4,)
    assert np.all(np.isfinite(scope["observation"]))


def test_the_robot_loop_of_the_docs_tracks_a_line() -> None:
    spec = importlib.util.spec_from_file_location(
        "robot_loop", ROOT / "docs/examples/robot_loop.py"
    )
    assert spec is not None
    assert spec.loader is not None
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    documented = [b for b in _python_blocks(ROOT / "docs/robot.md") if "def control_loop" in b]
    source = (ROOT / "docs/examples/robot_loop.py").read_text(encoding="utf-8")
    assert documented
    assert documented[0].strip() in source  # the page shows the code the test runs
    policy = kutta.Policy.load(SHIPPED)
    robot = example.SimulatedRobot(policy)
    done = example.control_loop(robot, policy, TrackPath.line(length=30.0), 1.0, 400)
    x, y = robot.read_sensors()[2:4]
    assert done > 0.3
    assert x > 10.0
    assert abs(y) < 10.0
