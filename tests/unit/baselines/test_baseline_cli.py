"""``kutta baseline``: complete help, bad input refused (exit 2, nothing written), a tiny run."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from typer.testing import CliRunner

pytest.importorskip("stable_baselines3")

from kutta.cli import app

runner = CliRunner()

#: A run small enough to finish in seconds.
TINY = [
    "--steps",
    "200",
    "--n-envs",
    "4",
    "--no-progress",
    "--set",
    "environment.episode_seconds=5",
    "--set",
    "sb3.buffer_size=1000",
    "--set",
    "sb3.batch_size=32",
]


def test_help_lists_every_command_and_flag() -> None:
    result = runner.invoke(app, ["baseline", "--help"])
    assert result.exit_code == 0
    assert "train" in result.output
    assert "fine-tune" in result.output
    train = runner.invoke(app, ["baseline", "train", "--help"]).output
    for flag in ("--algorithm", "--steps", "--seed", "--out", "--params", "--budget", "--set"):
        assert flag in train
    tune = runner.invoke(app, ["baseline", "fine-tune", "--help"]).output
    for flag in ("checkpoint", "--steps", "--out", "--warmup-steps", "--set"):
        assert flag in tune
    assert "baseline" in runner.invoke(app, ["--help"]).output


BAD = {
    "unknown algorithm": (["--algorithm", "ppo", "--out", "run"], "algorithm must be one of"),
    "zero steps": (
        ["--algorithm", "td3", "--out", "run", "--steps", "0"],
        "env_steps must be a whole number >= 1",
    ),
    "out is a file": (["--algorithm", "td3", "--out", "file"], "--out 'file' is a file"),
    "params missing": (
        ["--algorithm", "td3", "--out", "run", "--params", "fit.toml"],
        "--params 'fit.toml' does not exist",
    ),
    "unknown preset": (
        ["--algorithm", "sac", "--out", "run", "--params", "medium-speed"],
        "medium-speed",
    ),
    "unknown budget": (
        ["--algorithm", "td3", "--out", "run", "--budget", "huge"],
        "budget must be one of quick, full",
    ),
    "unknown sb3 key": (
        ["--algorithm", "td3", "--out", "run", "--set", "sb3.ent_coef=0.1"],
        "unknown sb3 setting(s) of td3 ent_coef",
    ),
    "unknown key": (
        ["--algorithm", "td3", "--out", "run", "--set", "bogus=1"],
        "unknown setting(s) bogus",
    ),
    "negative noise": (
        ["--algorithm", "td3", "--out", "run", "--set", "action_noise=-0.1"],
        "action_noise must be >= 0",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_train_input_is_refused_and_nothing_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, case: str
) -> None:
    arguments, message = BAD[case]
    monkeypatch.chdir(tmp_path)
    (tmp_path / "file").write_text("x")
    result = runner.invoke(app, ["baseline", "train", *arguments])
    assert result.exit_code == 2, result.output
    assert message in result.output
    assert os.listdir(tmp_path) == ["file"]


def test_bad_fine_tune_input_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "plain").mkdir()
    cases = {
        ("missing", "10"): "is not a directory",
        ("plain", "10"): "no state.json",
    }
    for (checkpoint, steps), message in cases.items():
        result = runner.invoke(
            app, ["baseline", "fine-tune", checkpoint, "--steps", steps, "--out", "tuned"]
        )
        assert result.exit_code == 2, result.output
        assert message in result.output
    assert sorted(os.listdir(tmp_path)) == ["plain"]


def test_a_tiny_run_through_the_command_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(
        app, ["baseline", "train", "--algorithm", "td3", "--out", "run", "--seed", "3", *TINY]
    )
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout[result.stdout.index("{") :])
    assert summary["env_steps"] == 200
    assert (tmp_path / "run" / "config.toml").is_file()
    text = (tmp_path / "run" / "config.toml").read_text()
    assert 'algorithm = "td3"' in text
    assert "seed = 3" in text
    again = runner.invoke(app, ["baseline", "train", "--algorithm", "td3", "--out", "run", *TINY])
    assert again.exit_code == 2
    assert "already holds a run" in again.output
    zero = runner.invoke(
        app,
        ["baseline", "fine-tune", "run/checkpoints/final", "--steps", "0", "--out", "tuned"],
    )
    assert zero.exit_code == 2
    assert "--steps must be a whole number >= 1" in zero.output


def test_a_config_file_is_not_overridden_by_flags_left_out(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The file's surrogate and seed stand unless --params / --seed are given."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "run.toml").write_text('seed = -4\n[environment]\nsleigh_params = "nope"\n')
    command = ["baseline", "train", "--algorithm", "td3", "--out", "run", "--config", "run.toml"]
    result = runner.invoke(app, command)
    assert result.exit_code == 2
    assert "seed must be a whole number >= 0, got -4" in result.output
    result = runner.invoke(app, [*command, "--seed", "1"])
    assert result.exit_code == 2
    assert "'nope'" in result.output
    assert sorted(os.listdir(tmp_path)) == ["run.toml"]
