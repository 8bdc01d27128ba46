"""`kutta train` and `kutta evaluate` end to end on a tiny configuration."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from kutta.cli import app

runner = CliRunner()
CONFIGS = Path(__file__).resolve().parents[2] / "configs"

#: 10 s episodes, 3 iterations of 2 trajectories and 2 updates: seconds, not minutes.
TINY = [
    "--set",
    "iterations=3",
    "--set",
    "trajectories_per_iteration=2",
    "--set",
    "updates_per_iteration=2",
    "--set",
    "dpg.sample_size=100",
    "--set",
    "environment.episode_seconds=10.0",
    "--set",
    "checkpoint_every=2",
    "--set",
    "evaluate_every=1",
    "--no-progress",
]


def test_pretrain_dpg_resume_evaluate(tmp_path: Path) -> None:
    pretrained = tmp_path / "pretrain"
    quick = str(CONFIGS / "quick-pretrain.toml")
    result = runner.invoke(
        app, ["train", "pretrain", "--config", quick, "--out", str(pretrained), "--no-progress"]
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)["pretrain"]
    assert report["law_limit_cycle"]["period"] > 6.0
    assert (pretrained / "checkpoints" / "final" / "weights.npz").is_file()

    run = tmp_path / "dpg"
    init = [
        "--set",
        "init.actor=checkpoint",
        "--set",
        f"init.checkpoint={pretrained}/checkpoints/final",
    ]
    result = runner.invoke(
        app, ["train", "surrogate-dpg", "--out", str(run), "--seed", "3", *TINY, *init]
    )
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["iterations"] == 3
    config = tomllib.loads((run / "config.toml").read_text())
    assert config["seed"] == 3
    assert config["iterations"] == 3
    header = (run / "metrics.csv").read_text().splitlines()[0].split(",")
    for column in (
        "episode_reward",
        "critic_loss",
        "actor_loss",
        "mean_speed_error",
        "mean_heading_error",
        "iteration_seconds",
        "eval_reward_u0.8",
    ):
        assert column in header
    assert list((run / "tensorboard").iterdir())
    assert (run / "checkpoints" / "best" / "weights.npz").is_file()

    longer = ["--set", "iterations=4"]
    result = runner.invoke(
        app,
        [
            "train",
            "surrogate-dpg",
            "--out",
            str(run),
            "--resume",
            "--seed",
            "3",
            *TINY,
            *init,
            *longer,
        ],
    )
    assert result.exit_code == 0, result.output
    assert len((run / "metrics.csv").read_text().splitlines()) == 1 + 4

    out = tmp_path / "eval"
    result = runner.invoke(
        app,
        [
            "evaluate",
            str(run / "checkpoints" / "best"),
            "--backend",
            "sleigh",
            "--u-target",
            "0.8",
            "--u-target",
            "1.5",
            "--seconds",
            "20",
            "--transient",
            "10",
            "--out",
            str(out),
        ],
    )
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert [t["u_target"] for t in summary["targets"]] == [0.8, 1.5]
    assert all(np.isfinite(t["reward_per_step"]) for t in summary["targets"])
    assert {"evaluation.png", "metrics.json", "metrics.csv", "traces.npz"} <= {
        p.name for p in out.iterdir()
    }
    result = runner.invoke(app, ["plot-runs", str(run), "--out", str(tmp_path / "curve.png")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "curve.png").stat().st_size > 1000


def test_train_refuses_bad_settings(tmp_path: Path) -> None:
    result = runner.invoke(
        app,
        [
            "train",
            "surrogate-dpg",
            "--out",
            str(tmp_path / "x"),
            "--set",
            "dpg.gamma=1.5",
            "--no-progress",
        ],
    )
    assert result.exit_code == 2
    assert "dpg.gamma must lie in [0, 1], got 1.5" in result.output
    result = runner.invoke(app, ["train", "warmup", "--out", str(tmp_path / "x")])
    assert result.exit_code == 2
    assert "stage must be one of pretrain" in result.output
