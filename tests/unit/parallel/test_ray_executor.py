"""The Ray backend on a local two-CPU cluster (runs when Ray is installed: kutta[ray])."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import workers
from workers import die_once, fail_in_simulation, seeded_draws

from kutta.parallel import InProcessExecutor, WorkerError, make_executor

ray = pytest.importorskip("ray")

pytestmark = pytest.mark.ray

# Ray workers do not see the tests' directory: ship the test functions by value.
ray.cloudpickle.register_pickle_by_value(workers)


@pytest.fixture(scope="module")
def cluster() -> Iterator[object]:
    executor = make_executor("ray", workers=2, retries=1)
    yield executor
    executor.close()


def test_ray_results_match_in_process_bit_for_bit(cluster: object) -> None:
    seeds = [3, 1, 4, 1, 5]
    local = InProcessExecutor().map(seeded_draws, seeds)
    remote = cluster.map(seeded_draws, seeds)  # type: ignore[attr-defined]
    for a, b in zip(local, remote, strict=True):
        np.testing.assert_array_equal(a, b)


def test_ray_retries_a_dead_worker(cluster: object, tmp_path: Path) -> None:
    marker = str(tmp_path / "died-once")
    result = cluster.map(die_once, [(i, marker) for i in range(4)])  # type: ignore[attr-defined]
    assert result == [0, 10, 20, 30]
    assert Path(marker).exists()


def test_ray_reports_an_item_that_keeps_failing(cluster: object) -> None:
    with pytest.raises(WorkerError, match=r"item 1 failed .*residual 1e-3"):
        cluster.map(fail_in_simulation, [0, 1, 2])  # type: ignore[attr-defined]


def test_ray_rollouts_match_in_process_bit_for_bit(cluster: object) -> None:
    from kutta.agents.exploration import ExplorationSettings
    from kutta.agents.networks import Actor
    from kutta.agents.rollout import EpisodeSpec, rollout_episodes
    from kutta.envs.spec import EnvironmentSpec

    actor = Actor()
    actor.initialise(np.random.default_rng(1))
    weights = actor.numpy_state()
    environment = EnvironmentSpec.sleigh(episode_seconds=5.0)
    exploration = ExplorationSettings("epsilon-greedy", 0.2, 3.0)
    episodes = [EpisodeSpec(seed=i, u_target=1.0, exploration=exploration) for i in range(12)]
    local = rollout_episodes(weights, environment, episodes)
    remote = rollout_episodes(weights, environment, episodes, cluster)  # type: ignore[arg-type]
    for a, b in zip(local, remote, strict=True):
        np.testing.assert_array_equal(a.observations, b.observations)
        np.testing.assert_array_equal(a.actions, b.actions)
