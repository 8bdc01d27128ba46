"""Choosing the best checkpoint on deterministic selection episodes (selection.kind)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from kutta.agents import trainer
from kutta.agents.checkpoint import load_checkpoint
from kutta.agents.config import SELECTION_SEED, SelectionSettings, check_resolved, load_config
from kutta.agents.rollout import rollout_episodes
from kutta.envs.task import RewardWeights
from kutta.errors import ParameterError

#: A run small enough for a unit test (as test_trainer's), chosen on selection episodes.
TINY = [
    "iterations=5",
    "trajectories_per_iteration=2",
    "updates_per_iteration=2",
    "dpg.sample_size=100",
    "environment.episode_seconds=10.0",
    "checkpoint_every=2",
    "evaluate_every=0",
    "init.actor=random",
    "tensorboard=false",
    "progress_bar=false",
    'selection.kind="evaluation"',
    "selection.every=2",
]


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ('selection.kind="grid"', "selection.kind must be one of exploration, evaluation"),
        ("selection.every=0", r"selection\.every"),
        ("selection.targets=[]", "at least one target speed"),
        ("selection.heading_step=4.0", "within \\[-pi, pi\\]"),
        ("selection.targets=[-1.0]", r"selection\.targets"),
    ],
)
def test_bad_selection_settings_are_refused(override: str, message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        load_config("surrogate-dpg", None, [override])


def test_selection_targets_must_lie_in_the_task_range() -> None:
    config = load_config("surrogate-dpg", None, ["selection.targets=[12.0]"])
    with pytest.raises(ParameterError, match=r"selection\.targets must lie within"):
        check_resolved(config)


def test_selection_episodes_are_the_targets_and_one_heading_step() -> None:
    episodes = trainer.selection_episodes(SelectionSettings(targets=(2.5, 0.5, 1.5)), 100.0)
    assert [e.u_target for e in episodes] == [2.5, 0.5, 1.5, 1.5]
    assert all(e.seed == SELECTION_SEED and e.exploration.kind == "none" for e in episodes)
    assert all(e.heading is None for e in episodes[:3])
    step = episodes[3].heading
    assert step is not None
    np.testing.assert_allclose(
        step.values(np.array([49.9, 50.0, 99.0])), [0.0, math.pi / 4, math.pi / 4]
    )
    none = trainer.selection_episodes(SelectionSettings(heading_step=0.0), 100.0)
    assert len(none) == 3


def test_the_best_checkpoint_is_the_highest_selection_score(tmp_path: Path) -> None:
    config = load_config("surrogate-dpg", None, TINY)
    result = trainer.train(config, tmp_path / "run")
    with (tmp_path / "run" / "metrics.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    scores = {
        int(r["iteration"]): float(r["selection_reward"]) for r in rows if r["selection_reward"]
    }
    assert sorted(scores) == [0, 2, 4]  # every 2 iterations and the last
    best_iteration = max(scores, key=lambda it: scores[it])
    assert result.best_iteration == best_iteration
    assert result.best_reward == scores[best_iteration]
    # the kept actor scores what was recorded when its episodes are run again
    best = load_checkpoint(tmp_path / "run" / "checkpoints" / "best")
    episodes = trainer.selection_episodes(config.selection, config.environment.episode_seconds)
    done = rollout_episodes(best.networks["actor"], config.environment.spec(), episodes)
    assert float(np.mean([t.rewards.mean() for t in done])) == scores[best_iteration]


def test_selection_scores_the_paper_reward_whatever_the_training_reward(tmp_path: Path) -> None:
    config = load_config(
        "surrogate-dpg", None, [*TINY, "iterations=2", "environment.reward.speed_undershoot=2.0"]
    )
    result = trainer.train(config, tmp_path / "run")
    best = load_checkpoint(tmp_path / "run" / "checkpoints" / "best")
    episodes = trainer.selection_episodes(config.selection, config.environment.episode_seconds)
    spec = config.environment.spec()
    paper = trainer.paper_reward(spec)
    assert paper.task.reward == RewardWeights()
    assert spec.task.reward.speed_undershoot == 2.0
    scored = rollout_episodes(best.networks["actor"], paper, episodes)
    assert float(np.mean([t.rewards.mean() for t in scored])) == result.best_reward
    trained = rollout_episodes(best.networks["actor"], spec, episodes)
    assert float(np.mean([t.rewards.mean() for t in trained])) < result.best_reward
