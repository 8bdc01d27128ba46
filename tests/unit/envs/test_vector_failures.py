"""A body leaving the physical envelope ends its own episode in the vector environment."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import kutta  # noqa: F401 - registers the environments
from kutta.envs.sleigh_env import SleighEnv
from kutta.errors import SimulationError


def _push_out(env: object, index: int) -> None:
    """Put body ``index`` of a sleigh backend beyond the yaw-rate bound (a failed state)."""
    backend = env.unwrapped.backend  # type: ignore[attr-defined]
    state = backend.kinematics().copy()
    state[index, 1] = 1e6
    backend.reset(state)


def test_one_sleigh_leaving_the_envelope_ends_only_its_episode() -> None:
    envs = gym.make_vec("kutta/Sleigh-v0", num_envs=4, vectorization_mode="vector_entry_point")
    envs.reset(seed=0, options={"initial_state": [[0.5, 0.0, 1.0 * i, 2.0, 0.1] for i in range(4)]})
    for _ in range(3):
        envs.step(np.full((4, 1), 0.3))
    before = envs.unwrapped.backend.kinematics().copy()  # type: ignore[attr-defined]
    _push_out(envs, 2)
    observation, reward, terminated, truncated, info = envs.step(np.full((4, 1), 0.3))
    assert terminated.tolist() == [False, False, True, False]
    assert not truncated.any()
    assert "left the physical envelope" in info["failure"][2]
    assert [info["failure"][i] for i in (0, 1, 3)] == ["", "", ""]
    assert reward[2] == 0.0
    assert np.all(np.isfinite(observation))
    after = envs.unwrapped.backend.kinematics()  # type: ignore[attr-defined]
    # The failed body restarted at rest where it was; the others ran on.
    np.testing.assert_allclose(after[2, :2], 0.0)
    np.testing.assert_allclose(after[2, 2:], before[2, 2:])
    assert np.all(after[[0, 1, 3], 0] > 0.1)
    observation, reward, terminated, _, info = envs.step(np.full((4, 1), 0.3))
    assert not terminated.any()
    assert np.all(np.isfinite(reward))
    envs.close()


def test_the_single_environment_still_raises() -> None:
    env = SleighEnv()
    env.reset(seed=0)
    _push_out(env, 0)
    with pytest.raises(SimulationError, match="physical envelope"):
        env.step(np.array([0.3], dtype=np.float32))
