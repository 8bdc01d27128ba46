"""KuttaVecEnv: n separate kutta/Sleigh-v0 envs in one call, with SB3's conventions."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import TD3
from stable_baselines3.common.utils import check_for_correct_spaces
from stable_baselines3.common.vec_env import VecCheckNan

import kutta  # noqa: F401  (registers kutta/Sleigh-v0)
from kutta.baselines.vec_env import KuttaVecEnv
from kutta.envs.spec import EnvironmentSpec
from kutta.errors import ParameterError

#: Short episodes so that a few dozen steps cross two resets.
SECONDS = 2.0
STEPS = round(SECONDS / 0.1)
RANGE = (0.2, 3.0)


def _venv(n: int, **task: object) -> KuttaVecEnv:
    spec = EnvironmentSpec.sleigh("low-speed", episode_seconds=SECONDS, u_target_range=RANGE)
    return KuttaVecEnv(spec, n, **task)  # type: ignore[arg-type]


def test_equals_separate_sleigh_envs_with_the_same_actions_and_seeds() -> None:
    n, seed = 4, 11
    venv = _venv(n)
    envs = [
        gym.make("kutta/Sleigh-v0", episode_seconds=SECONDS, u_target_range=RANGE) for _ in range(n)
    ]
    venv.seed(seed)
    observation = venv.reset()
    expected = np.stack([env.reset(seed=seed + i)[0] for i, env in enumerate(envs)])
    np.testing.assert_array_equal(observation, expected)
    rng = np.random.default_rng(0)
    for step in range(2 * STEPS + 5):
        actions = rng.uniform(-1.0, 1.0, size=(n, 1)).astype(np.float32)
        observation, rewards, dones, infos = venv.step(actions)
        for i, env in enumerate(envs):
            single, reward, terminated, truncated, _ = env.step(actions[i])
            assert not terminated
            assert dones[i] == truncated, step
            assert infos[i]["TimeLimit.truncated"] == truncated
            assert rewards[i] == np.float32(reward), (step, i)
            if truncated:
                np.testing.assert_array_equal(infos[i]["terminal_observation"], single)
                single, _ = env.reset()
            else:
                assert "terminal_observation" not in infos[i]
            np.testing.assert_array_equal(observation[i], single, err_msg=f"step {step}")


def test_sb3_style_checks() -> None:
    n = 3
    venv = VecCheckNan(_venv(n), raise_exception=True)
    single = gym.make("kutta/Sleigh-v0")
    check_for_correct_spaces(venv, single.observation_space, single.action_space)
    venv.seed(0)
    observation = venv.reset()
    assert observation.shape == (n, 4)
    assert observation.dtype == np.float32
    ends = 0
    for _ in range(STEPS):
        actions = np.stack([venv.action_space.sample() for _ in range(n)])
        observation, rewards, dones, infos = venv.step(actions)
        assert observation.shape == (n, 4)
        assert rewards.shape == (n,)
        assert rewards.dtype == np.float32
        assert dones.dtype == np.bool_
        assert isinstance(infos, list)
        assert len(infos) == n
        assert all(venv.observation_space.contains(row) for row in observation)
        if dones.any():
            ends += 1
            assert dones.all()  # the shared time limit
            assert all(info["TimeLimit.truncated"] for info in infos)
            assert all(venv.observation_space.contains(i["terminal_observation"]) for i in infos)
            assert np.all(observation[:, 0] == 0.0)  # the next episode starts from rest
    assert ends == 1


def test_seeds_reproduce_and_differ() -> None:
    def targets(seed: int) -> np.ndarray:
        venv = _venv(5)
        venv.seed(seed)
        first = venv.reset()[:, 3]
        for _ in range(STEPS):
            observation, *_ = venv.step(np.zeros((5, 1), dtype=np.float32))
        return np.concatenate([first, observation[:, 3]])

    np.testing.assert_array_equal(targets(3), targets(3))
    assert not np.array_equal(targets(3), targets(4))
    drawn = targets(3)
    assert np.all((drawn >= RANGE[0]) & (drawn <= RANGE[1]))


def test_attributes_and_methods_map_to_kuttas() -> None:
    venv = _venv(3)
    assert venv.get_attr("u_target_range") == [RANGE] * 3
    assert venv.get_attr("u_target_range", indices=[1]) == [RANGE]
    venv.env_method("set_u_target_range", 1.4, 1.4)
    assert venv.u_target_range == (1.4, 1.4)
    np.testing.assert_array_equal(venv.reset()[:, 3], np.full(3, 1.4, dtype=np.float32))
    venv.set_attr("u_target_range", (0.5, 0.6))
    assert venv.u_target_range == (0.5, 0.6)
    venv.set_u_target_range(2.0, 2.5)
    assert venv.get_attr("u_target_range")[0] == (2.0, 2.5)
    assert venv.has_attr("u_target_range")
    assert not venv.has_attr("no_such_attribute")
    with pytest.raises(ParameterError, match="share one task"):
        venv.set_attr("u_target_range", (0.5, 0.6), indices=[0])
    with pytest.raises(ParameterError, match="share one task"):
        venv.env_method("set_u_target_range", 1.0, 1.0, indices=2)
    with pytest.raises(ParameterError, match="u_target_range must lie within"):
        venv.set_u_target_range(0.0, 11.0)
    assert venv.env_is_wrapped(gym.Wrapper) == [False] * 3


def test_reset_options_per_body() -> None:
    venv = _venv(3)
    venv.set_options({"u_target": 1.3, "theta_target": 0.5})
    observation = venv.reset()
    np.testing.assert_allclose(observation[:, 3], 1.3)
    np.testing.assert_allclose(observation[:, 2], 0.5)
    venv.set_options([{"u_target": 2.0}, {}, {}])
    venv.seed(0)
    observation = venv.reset()
    assert observation[0, 3] == np.float32(2.0)
    assert np.all((observation[1:, 3] >= RANGE[0]) & (observation[1:, 3] <= RANGE[1]))
    venv.set_options([{"bogus": 1.0}, {}, {}])
    with pytest.raises(ParameterError, match="bogus"):
        venv.reset()


def test_time_limits_bootstrap_in_sb3s_replay_buffer() -> None:
    """A time limit is stored as a timeout (no terminal state) with the terminal observation
    as the next observation, so that TD targets bootstrap from it."""
    n = 2
    venv = _venv(n)
    model = TD3(
        "MlpPolicy",
        venv,
        seed=0,
        learning_starts=10_000,
        buffer_size=1000,
        policy_kwargs={"net_arch": [8]},
        verbose=0,
        device="cpu",
    )
    model.learn(total_timesteps=(STEPS + 3) * n)
    buffer = model.replay_buffer
    last = STEPS - 1
    assert buffer.dones[last].all()
    assert buffer.timeouts[last].all()
    assert not buffer.timeouts[:last].any()
    assert not buffer.dones[:last].any()
    # The stored next observation is the end of the episode, not the next one's start.
    assert np.all(buffer.next_observations[last, :, 0] != 0.0)
    np.testing.assert_array_equal(buffer.observations[STEPS, :, 0], np.zeros(n))
    samples = buffer.sample(256)
    assert not samples.dones.any()  # every done is a timeout: nothing is terminal
