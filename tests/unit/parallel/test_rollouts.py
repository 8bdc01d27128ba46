"""The rollout layer gives the same trajectories bit for bit on every executor."""

from __future__ import annotations

import numpy as np
import pytest

from kutta.agents.exploration import ExplorationSettings
from kutta.agents.networks import Actor
from kutta.agents.rollout import EpisodeSpec, Trajectory, rollout_episodes
from kutta.envs.spec import EnvironmentSpec
from kutta.parallel import InProcessExecutor, ProcessPoolExecutor


def _actor() -> dict[str, np.ndarray]:
    actor = Actor()
    actor.initialise(np.random.default_rng(0))
    return actor.numpy_state()


def _episodes(count: int, kind: str, deviation: float) -> list[EpisodeSpec]:
    exploration = ExplorationSettings(kind, epsilon=0.2, deviation=deviation)
    return [
        EpisodeSpec(seed=100 + i, u_target=0.5 + 0.1 * i, exploration=exploration)
        for i in range(count)
    ]


def _assert_identical(a: list[Trajectory], b: list[Trajectory]) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.observations, y.observations)
        np.testing.assert_array_equal(x.actions, y.actions)
        np.testing.assert_array_equal(x.rewards, y.rewards)


@pytest.fixture(scope="module")
def pool() -> ProcessPoolExecutor:
    executor = ProcessPoolExecutor(workers=2)
    yield executor  # type: ignore[misc]
    executor.close()


def test_sleigh_rollouts_identical_in_process_and_on_a_pool(pool: ProcessPoolExecutor) -> None:
    environment = EnvironmentSpec.sleigh(episode_seconds=5.0)
    episodes = _episodes(23, "epsilon-greedy", 3.0)  # three chunks: 10, 10, 3
    serial = rollout_episodes(_actor(), environment, episodes, InProcessExecutor())
    parallel = rollout_episodes(_actor(), environment, episodes, pool)
    _assert_identical(serial, parallel)
    # The chunking does not change an episode: each alone gives the same trajectory.
    alone = rollout_episodes(_actor(), environment, episodes[12:13])
    _assert_identical(alone, serial[12:13])


def test_swimmer_rollouts_identical_in_process_and_on_a_pool(pool: ProcessPoolExecutor) -> None:
    environment = EnvironmentSpec.swimmer(episode_seconds=2.0)
    episodes = _episodes(3, "gaussian", 0.2)
    serial = rollout_episodes(_actor(), environment, episodes)
    parallel = rollout_episodes(_actor(), environment, episodes, pool)
    _assert_identical(serial, parallel)
    assert serial[0].observations.shape == (21, 4)
