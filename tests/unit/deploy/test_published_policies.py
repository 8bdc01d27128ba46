"""The paper-budget policies in `policies/full/`: each loads, and the CLI takes it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from kutta.cli import app
from kutta.experiments.publish import DESCRIPTIONS, FILES
from kutta.policy import Policy

FULL = Path(__file__).resolve().parents[3] / "policies" / "full"
INDEX = json.loads((FULL / "index.json").read_text())["policies"]


def test_the_index_lists_every_folder_and_every_family_is_there() -> None:
    folders = sorted(p.name for p in FULL.iterdir() if p.is_dir())
    assert sorted(entry["name"] for entry in INDEX) == folders
    families = {name.rsplit("-s", 1)[0] for name in folders}
    assert families == set(DESCRIPTIONS)  # every published family of the reproduction


@pytest.mark.parametrize("entry", INDEX, ids=lambda entry: entry["name"])
def test_each_published_policy_loads_and_gives_a_bounded_torque(entry: dict[str, str]) -> None:
    folder = FULL / entry["name"]
    assert sorted(p.name for p in folder.iterdir()) == sorted(FILES)
    policy = Policy.load(folder)
    assert policy.environment is not None
    assert policy.environment.backend == entry["backend"]
    torque = policy.torque(np.array([1.0, 0.2, -0.1, 1.5]))
    assert np.all(np.isfinite(torque))
    assert np.all(np.abs(torque) <= policy.torque_limit)


def test_evaluate_and_track_take_a_published_swimmer_policy(tmp_path: Path) -> None:
    folder = str(FULL / "improved-transfer-low-s0")
    runner = CliRunner()
    flags = ["--u-target", "1.0", "--seconds", "4", "--transient", "2", "--executor", "inprocess"]
    evaluated = runner.invoke(app, ["evaluate", folder, *flags, "--out", str(tmp_path / "eval")])
    assert evaluated.exit_code == 0, evaluated.output
    metrics = json.loads((tmp_path / "eval" / "metrics.json").read_text())
    assert "swimmer" in json.dumps(metrics)
    tracked = runner.invoke(
        app,
        ["track", folder, "--path", "circle", "--max-seconds", "4", "--out", str(tmp_path / "t")],
    )
    assert tracked.exit_code == 0, tracked.output
    assert (tmp_path / "t" / "metrics.json").is_file()
