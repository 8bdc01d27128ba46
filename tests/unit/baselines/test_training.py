"""Tiny SB3 baseline runs: their files, reproducible seeds, fine-tuning's carry-over."""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from kutta.agents.config import EnvironmentConfig
from kutta.baselines import dependency
from kutta.baselines.callback import COLUMNS
from kutta.baselines.config import BaselineBudget, BaselineConfig, load_baseline_config
from kutta.baselines.training import BaselineRun, fine_tune_sb3, train_and_fine_tune, train_sb3
from kutta.errors import ParameterError
from kutta.fileio import load_npz
from kutta.policy import Policy

#: 50 steps per episode; 4 bodies; 400 steps: two rows of four episodes.
SECONDS = 5.0
STEPS = 400
BODIES = 4
SMALL = {"buffer_size": 2000, "learning_starts": 100, "batch_size": 32}
#: Small networks where the test does not load the checkpoint through Policy.load.
TINY = (8, 8)


def _train(algorithm: str, out: Path, seed: int = 0, **changes: Any) -> BaselineRun:
    return train_sb3(
        algorithm,
        EnvironmentConfig(episode_seconds=SECONDS),
        env_steps=STEPS,
        seed=seed,
        out=out,
        n_envs=BODIES,
        progress_bar=False,
        sb3=SMALL,
        **changes,
    )


def _actor(checkpoint: Path) -> dict[str, np.ndarray]:
    return load_npz(checkpoint / "weights.npz")


def _sb3(checkpoint: Path) -> dict[str, np.ndarray]:
    return load_npz(checkpoint / "sb3.npz")


def _progress(run_dir: Path) -> np.ndarray:
    return np.loadtxt(run_dir / "progress.csv", delimiter=",", skiprows=1, ndmin=2)


def test_a_tiny_run_writes_its_configuration_log_and_checkpoint(tmp_path: Path) -> None:
    run = _train("td3", tmp_path / "run")
    assert run.env_steps == STEPS
    assert run.episodes == STEPS // round(SECONDS / 0.1)
    expected_updates = STEPS // BODIES - SMALL["learning_starts"] // BODIES
    assert abs(run.gradient_steps - expected_updates) <= 1
    assert run.wall_seconds > 0.0
    header = (run.run_dir / "progress.csv").read_text().splitlines()[0]
    assert tuple(header.split(",")) == COLUMNS
    rows = _progress(run.run_dir)
    np.testing.assert_array_equal(rows[:, 0], [200, 400])  # env_steps at each episode end
    np.testing.assert_array_equal(rows[:, 1], [4, 8])
    assert run.final_reward_per_step == pytest.approx(rows[-1, 3])
    assert load_baseline_config(run.run_dir / "config.toml") == run.config
    loaded = Policy.load(run.checkpoint)
    observation = np.array([[1.0, 0.2, -0.3, 1.5], [0.0, 0.0, 0.0, 0.2]])
    np.testing.assert_array_equal(loaded.torque(observation), run.policy.torque(observation))
    assert loaded.environment is not None
    assert loaded.environment.task.u_target_range == run.config.u_target_range
    with pytest.raises(ParameterError, match="already holds a run"):
        _train("td3", tmp_path / "run")


@pytest.mark.parametrize("algorithm", ["td3", pytest.param("sac", marks=pytest.mark.slow)])
def test_the_same_seed_gives_the_same_result(tmp_path: Path, algorithm: str) -> None:
    first = _train(algorithm, tmp_path / "a", seed=5, net_arch=TINY)
    again = _train(algorithm, tmp_path / "b", seed=5, net_arch=TINY)
    other = _train(algorithm, tmp_path / "c", seed=6, net_arch=TINY)
    arrays = _sb3(first.checkpoint)
    assert arrays  # actor, critics, targets
    for key, value in arrays.items():
        np.testing.assert_array_equal(_sb3(again.checkpoint)[key], value, err_msg=key)
    np.testing.assert_array_equal(_progress(first.run_dir)[:, 2], _progress(again.run_dir)[:, 2])
    key = "policy.actor.latent_pi.0.weight" if algorithm == "sac" else "policy.actor.mu.0.weight"
    assert not np.array_equal(arrays[key], _sb3(other.checkpoint)[key])


@pytest.mark.slow
def test_fine_tuning_continues_the_checkpoint(tmp_path: Path) -> None:
    """With the whole run as warm-up no gradient step is taken: the actor carries over
    exactly; with updates it moves. (The sleigh stands in for the swimmer: same code.)"""
    source = _train("td3", tmp_path / "source")
    environment = EnvironmentConfig(episode_seconds=SECONDS)
    frozen = fine_tune_sb3(
        source.checkpoint,
        100,
        out=tmp_path / "frozen",
        environment=environment,
        warmup_steps=1000,
        progress_bar=False,
    )
    assert frozen.gradient_steps == 0
    assert frozen.config.init_checkpoint == str(source.checkpoint)
    assert frozen.config.sb3["learning_starts"] == 0
    for key, value in _actor(source.checkpoint).items():
        np.testing.assert_array_equal(_actor(frozen.checkpoint)[key], value)
    moved = fine_tune_sb3(
        source.checkpoint,
        100,
        out=tmp_path / "moved",
        environment=environment,
        warmup_steps=50,
        progress_bar=False,
    )
    assert moved.gradient_steps == 51  # after steps 50, 51, ..., 100
    weights = _actor(moved.checkpoint)["actor.layers.0.weight"]
    assert not np.array_equal(weights, _actor(source.checkpoint)["actor.layers.0.weight"])
    small = _train("td3", tmp_path / "small", net_arch=TINY)
    again = fine_tune_sb3(
        small.checkpoint,
        50,
        out=tmp_path / "small-tuned",
        environment=environment,
        progress_bar=False,
    )
    assert again.config.net_arch == TINY
    with pytest.raises(ParameterError, match="must agree"):
        fine_tune_sb3(source.checkpoint, 100, out=tmp_path / "x", algorithm="sac")
    with pytest.raises(ParameterError, match="actions would mean other torques"):
        fine_tune_sb3(
            source.checkpoint,
            100,
            out=tmp_path / "y",
            environment=EnvironmentConfig(torque_limit=2.0),
        )


@pytest.mark.slow
def test_a_stage_trains_and_fine_tunes_on_the_swimmer(tmp_path: Path) -> None:
    tiny = BaselineBudget("tiny", 200, BODIES, 1, 1, 1050, 1, 1)
    surrogate, tuned = train_and_fine_tune(
        "sac",
        tiny,
        out=tmp_path,
        environment=EnvironmentConfig(episode_seconds=SECONDS),
        swimmer=EnvironmentConfig(backend="swimmer", episode_seconds=2.0),
    )
    assert surrogate.run_dir == tmp_path / "surrogate"
    assert surrogate.env_steps == 200
    assert tuned is not None
    assert tuned.env_steps == 1050
    assert tuned.gradient_steps == 51  # after the warm-up of 1000 steps (the default)
    assert tuned.policy.environment is not None
    assert tuned.policy.environment.backend == "swimmer"
    assert _progress(tuned.run_dir).shape[0] == 1050 // 20  # 20-step episodes


def test_resume_reads_a_finished_run_back_and_restarts_a_killed_one(tmp_path: Path) -> None:
    tiny = BaselineBudget("tiny", 200, BODIES, 1, 1, 0, 1, 1)
    environment = EnvironmentConfig(episode_seconds=SECONDS)
    first, _ = train_and_fine_tune("td3", tiny, out=tmp_path / "a", environment=environment)
    weights = (first.checkpoint / "weights.npz").read_bytes()
    again, none = train_and_fine_tune(
        "td3", tiny, out=tmp_path / "a", environment=environment, resume=True
    )
    assert none is None
    assert (again.checkpoint / "weights.npz").read_bytes() == weights
    assert (again.env_steps, again.gradient_steps, again.episodes, again.wall_seconds) == (
        first.env_steps,
        first.gradient_steps,
        first.episodes,
        first.wall_seconds,
    )
    assert again.config == first.config
    killed = tmp_path / "b" / "surrogate"
    killed.mkdir(parents=True)
    (killed / "config.toml").write_text("partial")  # a run killed before its checkpoint
    with pytest.raises(ParameterError, match="already holds a run"):
        train_and_fine_tune("td3", tiny, out=tmp_path / "b", environment=environment)
    restarted, _ = train_and_fine_tune(
        "td3", tiny, out=tmp_path / "b", environment=environment, resume=True
    )
    assert (restarted.checkpoint / "weights.npz").read_bytes() == weights  # same seed


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"algorithm": "ppo"}, "algorithm must be one of td3, sac"),
        ({"env_steps": 0}, "env_steps must be a whole number >= 1"),
        ({"gradient_steps": 0}, "gradient_steps must be a whole number >= 1, or -1"),
        ({"algorithm": "sac", "action_noise": 0.1}, "action_noise is TD3's"),
        ({"sb3": {"policy_delay": 3}, "algorithm": "sac"}, "unknown sb3 setting"),
        ({"u_target_range": (0.5, 0.2)}, "u_target_range"),
        ({"net_arch": ()}, "net_arch must list"),
        ({"seed": -1}, "seed must be a whole number >= 0"),
    ],
)
def test_bad_settings_are_refused(changes: dict[str, Any], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        BaselineConfig(**changes)


def test_a_missing_stable_baselines3_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    real = importlib.import_module

    def without_sb3(name: str, package: str | None = None) -> Any:
        if name.startswith("stable_baselines3"):
            raise ImportError(name)
        return real(name, package)

    monkeypatch.setattr(dependency.importlib, "import_module", without_sb3)
    with pytest.raises(ParameterError, match=r"kutta\[baselines\]"):
        dependency.require()
