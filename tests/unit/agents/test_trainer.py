"""The training loop: same seed same result, resume, a learning test, the pre-trained gait."""

from __future__ import annotations

import csv
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from kutta.agents import trainer
from kutta.agents.checkpoint import load_checkpoint
from kutta.agents.config import load_config
from kutta.agents.fitting import FittedNetwork
from kutta.agents.networks import Actor
from kutta.agents.pretrain import PretrainSettings, pretrain
from kutta.envs.spec import EnvironmentSpec
from kutta.errors import ParameterError
from kutta.parallel import ProcessPoolExecutor

#: A run small enough for a unit test: 10 s episodes, 2 trajectories, 2 updates of 100.
TINY = [
    "iterations=5",
    "trajectories_per_iteration=2",
    "updates_per_iteration=2",
    "dpg.sample_size=100",
    "environment.episode_seconds=10.0",
    "checkpoint_every=2",
    "evaluate_every=2",
    "init.actor=random",
    "tensorboard=false",
    "progress_bar=false",
    "curriculum.starts=[0, 2]",
    "curriculum.lows=[1.0, 0.8]",
    "curriculum.highs=[1.0, 1.2]",
    "curriculum.actor_freeze_iterations=1",
]
#: Columns that hold wall-clock times: they differ between runs by nature.
TIMES = set(trainer.TIME_COLUMNS)


def _rows(run: Path) -> list[dict[str, str]]:
    with (run / "metrics.csv").open() as handle:
        return [{k: v for k, v in row.items() if k not in TIMES} for row in csv.DictReader(handle)]


def _final_weights(run: Path) -> dict[str, np.ndarray]:
    networks = load_checkpoint(run / "checkpoints" / "final").networks
    return {f"{role}.{k}": v for role, net in networks.items() for k, v in net.items()}


def _assert_same_run(first: Path, second: Path) -> None:
    assert _rows(first) == _rows(second)
    a, b = _final_weights(first), _final_weights(second)
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_same_seed_same_result(tmp_path: Path) -> None:
    config = load_config("surrogate-dpg", None, TINY)
    trainer.train(config, tmp_path / "a")
    trainer.train(config, tmp_path / "b")
    _assert_same_run(tmp_path / "a", tmp_path / "b")
    other = load_config("surrogate-dpg", None, [*TINY, "seed=1"])
    trainer.train(other, tmp_path / "c")
    assert _rows(tmp_path / "a") != _rows(tmp_path / "c")
    assert len(_rows(tmp_path / "a")) == 5
    assert (tmp_path / "a" / "config.toml").is_file()
    with pytest.raises(ParameterError, match="already holds a run"):
        trainer.train(config, tmp_path / "a")


def test_resume_after_a_kill_equals_the_uninterrupted_run(
    tmp_path: Path, killed_and_resumed: Callable[..., None]
) -> None:
    config = load_config("surrogate-dpg", None, TINY)
    trainer.train(config, tmp_path / "whole")

    def three_rows_logged() -> None:  # iterations 0-2: the kill lost none of them
        assert len(_rows(tmp_path / "killed")) == 3

    killed_and_resumed(config, tmp_path / "killed", three_rows_logged)
    _assert_same_run(tmp_path / "whole", tmp_path / "killed")
    changed = load_config("surrogate-dpg", None, [*TINY, "dpg.alpha=0.5"])
    with pytest.raises(ParameterError, match=r"differs from its config\.toml in dpg"):
        trainer.train(changed, tmp_path / "killed", resume=True)


#: The learning test: the pre-trained actor's exploratory epoch reward starts below -1700
#: at u_t = 1 (measured -1720 to -1920 over seeds 0-2); 25 short iterations of the paper's
#: DPG must lift the mean of the last five epochs above this (measured -1130 to -1170).
LEARNED_EPOCH_REWARD = -1300.0


def test_learning_on_the_surrogate(tmp_path: Path) -> None:
    config = load_config(
        "surrogate-dpg",
        None,
        [
            "iterations=25",
            "trajectories_per_iteration=4",
            "updates_per_iteration=4",
            "curriculum.actor_freeze_iterations=5",
            "evaluate_every=0",
            "tensorboard=false",
            "progress_bar=false",
            "checkpoint_every=25",
            "seed=1",
        ],
    )
    result = trainer.train(config, tmp_path / "learn")
    rewards = [float(row["episode_reward"]) for row in _rows(tmp_path / "learn")]
    assert np.mean(rewards[:5]) < -1500.0  # the start is far from the threshold
    assert np.mean(rewards[-5:]) > LEARNED_EPOCH_REWARD
    assert result.best_reward == max(rewards)


def test_pretrained_actor_swims_a_periodic_gait() -> None:
    actor = FittedNetwork(Actor())
    actor.network.initialise(np.random.default_rng(7))
    settings = PretrainSettings(evaluation_seconds=200.0, evaluation_window=100.0)
    environment = EnvironmentSpec.sleigh("low-speed")
    result = pretrain(actor, environment, settings, np.random.default_rng(7))
    law, learned = result.law_cycle, result.actor_cycle
    assert law.period == pytest.approx(2.0 * np.pi, rel=0.02)  # the law's forcing period
    assert np.isfinite(learned.period)
    assert learned.period < 50.0
    assert learned.mean_u > 0.01  # it swims forward, not merely wobbles
    assert learned.omega_amplitude > 0.1  # the oscillation has not died out


def test_swimmer_training_on_a_process_pool_equals_in_process(tmp_path: Path) -> None:
    """m = 2 swimmer trajectories per iteration fill the pool; the run is unchanged."""
    swimmer = [
        *TINY,
        "iterations=2",
        "environment.backend=swimmer",
        "environment.episode_seconds=3.0",
        "exploration.kind=gaussian",
        "exploration.deviation=0.2",
        "evaluate_every=0",
    ]
    config = load_config("direct-swimmer", None, swimmer)
    trainer.train(config, tmp_path / "serial")
    with ProcessPoolExecutor(workers=2) as pool:
        trainer.train(config, tmp_path / "pool", executor=pool)
    _assert_same_run(tmp_path / "serial", tmp_path / "pool")
