"""Bad command lines: one line naming the flag or key, exit code 2, nothing written.

Each case runs the command in a fresh folder holding one plain file (``file``) and checks
that the folder is unchanged afterwards: the check happens before any work.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from kutta.cli import app

runner = CliRunner()

#: A swimmer training run small enough to start at once (refused before it does).
_SWIM = ["--no-progress", "--set", "iterations=1", "--set", "environment.episode_seconds=1"]

CASES: dict[str, tuple[list[str], str]] = {
    "train --out is a file": (["train", "pretrain", "--out", "file"], "--out 'file' is a file"),
    "train --out under a file": (
        ["train", "pretrain", "--out", "file/run"],
        "lies under the file 'file'",
    ),
    "train --config is a folder": (
        ["train", "pretrain", "--out", "run", "--config", "."],
        "--config '.' is a directory",
    ),
    "train --config missing": (
        ["train", "pretrain", "--out", "run", "--config", "no.toml"],
        "--config 'no.toml' does not exist",
    ),
    "unknown swimmer setting": (
        ["train", "direct-swimmer", "--out", "run", *_SWIM, "--set", "environment.swimmer.bogus=1"],
        "[environment.swimmer] unknown environment setting(s) bogus",
    ),
    "swimmer panels": (
        [
            "train",
            "direct-swimmer",
            "--out",
            "run",
            *_SWIM,
            "--set",
            "environment.swimmer.panels=7",
        ],
        "panels must be an even number >= 8, got 7",
    ),
    "evaluation target out of range": (
        ["train", "surrogate-dpg", "--out", "run", "--set", "evaluation_targets=[11]"],
        "evaluation_targets must lie within [0, 10.0] BL/s, got 11.0",
    ),
    "pre-training target out of range": (
        ["train", "surrogate-dpg", "--out", "run", "--set", "pretrain.u_target=20"],
        "pretrain.u_target must lie within [0, 10.0] BL/s, got 20.0",
    ),
    "missing init checkpoint": (
        ["train", "transfer", "--out", "run", *_SWIM, "--set", 'init.checkpoint="none"'],
        "init.checkpoint: none is not a checkpoint",
    ),
    "sleigh --out is a file": (["sleigh", "--out", "file"], "--out 'file' is a file"),
    "sleigh --params is a folder": (
        ["sleigh", "--out", "run", "--params", "."],
        "--params '.' is a directory",
    ),
    "sleigh window below a period": (
        ["sleigh", "--out", "run", "--duration", "10", "--window", "0.05"],
        "--window must cover at least two forcing periods",
    ),
    "swim window below a period": (
        ["swim", "--out", "run", "--duration", "2", "--window", "0.05"],
        "--window must cover at least two forcing periods",
    ),
    "evaluate --out under a file": (
        ["evaluate", "ckpt", "--out", "file/x"],
        "lies under the file 'file'",
    ),
    "fit --out is a file": (["fit", "data.npz", "--out", "file"], "--out 'file' is a file"),
    "dataset --out is a folder": (
        ["dataset", "--out", "."],
        "--out '.' is a directory, not a file",
    ),
    "reproduce --out is a file": (["reproduce", "--out", "file"], "--out 'file' is a file"),
    "track --out is a file": (["track", "ckpt", "--out", "file"], "--out 'file' is a file"),
    "station --out is a file": (["station", "ckpt", "--out", "file"], "--out 'file' is a file"),
    "plot-runs --out is a folder": (
        ["plot-runs", "run", "--out", "."],
        "--out '.' is a directory, not a file",
    ),
}


def _listing(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_input_is_refused_in_one_line_before_any_work(
    case: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    arguments, message = CASES[case]
    monkeypatch.chdir(tmp_path)
    (tmp_path / "file").write_text("not a folder")
    before = _listing(tmp_path)
    result = runner.invoke(app, arguments)
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1, result.output
    assert lines[0].startswith("kutta: error: "), result.output
    assert message in lines[0], result.output
    assert _listing(tmp_path) == before  # nothing written
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_resume_of_a_run_killed_before_it_wrote_anything_starts_it(tmp_path: Path) -> None:
    run = tmp_path / "run"
    run.mkdir()  # a run killed in its first second: the folder, nothing in it
    result = runner.invoke(
        app,
        [
            "train",
            "surrogate-dpg-random-init",
            "--out",
            str(run),
            "--resume",
            "--no-progress",
            "--executor",
            "inprocess",
            *("--set", "iterations=1", "--set", "trajectories_per_iteration=1"),
            *("--set", "updates_per_iteration=1", "--set", "dpg.sample_size=16"),
            *("--set", "environment.episode_seconds=2", "--set", "evaluate_every=0"),
            *("--set", "tensorboard=false"),
        ],
    )
    assert result.exit_code == 0, result.output
    assert (run / "config.toml").is_file()
    assert (run / "checkpoints" / "final" / "weights.npz").is_file()


def _damaged_checkpoint(folder: Path, name: str) -> Path:
    import numpy as np

    from kutta.agents.checkpoint import Checkpoint, save_checkpoint
    from kutta.agents.networks import Actor, Critic

    actor, critic = Actor(), Critic()
    actor.initialise(np.random.default_rng(0))
    critic.initialise(np.random.default_rng(1))
    networks = {"actor": actor.numpy_state(), "critic": critic.numpy_state()}
    checkpoint = save_checkpoint(folder / "best", Checkpoint(networks, {"iteration": 1}))
    target = checkpoint / name
    target.write_bytes(target.read_bytes()[: target.stat().st_size // 2])  # truncated
    return checkpoint


@pytest.mark.parametrize("command", ["evaluate", "track", "station"])
@pytest.mark.parametrize("name", ["weights.npz", "state.json"])
def test_damaged_checkpoints_are_refused_naming_the_file(
    command: str, name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    checkpoint = _damaged_checkpoint(tmp_path, name)
    result = runner.invoke(app, [command, str(checkpoint), "--out", "out"])
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1, result.output
    assert name in lines[0], result.output
    assert not (tmp_path / "out").exists()
