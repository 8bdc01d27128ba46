"""kutta/Swimmer-v0: the same task over the panel-method swimmer."""

from __future__ import annotations

from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import kutta  # noqa: F401  (registers the environments)
from kutta.envs import SleighEnv
from kutta.envs.swimmer_env import SwimmerEnv
from kutta.errors import ParameterError
from kutta.panel.swimmer import SwimmerParams


def test_registered_and_passes_both_checkers() -> None:
    env = gymnasium.make("kutta/Swimmer-v0", episode_seconds=2.0)
    check_env(env.unwrapped)
    sb3_check_env(SwimmerEnv(episode_seconds=2.0), warn=True)


def test_same_spaces_and_task_as_the_sleigh() -> None:
    swimmer, sleigh = SwimmerEnv(), SleighEnv()
    assert swimmer.observation_space == sleigh.observation_space
    assert swimmer.action_space == sleigh.action_space
    observation, info = swimmer.reset(seed=3, options={"u_target": 0.8, "theta_target": 0.2})
    np.testing.assert_allclose(observation, [0.0, 0.0, 0.2, 0.8], rtol=1e-6)
    observation, reward, terminated, truncated, info = swimmer.step(np.array([0.5], np.float32))
    u, theta_e = info["u"], info["theta_error"]
    expected = -((u - 0.8) ** 2) - 0.2 * abs(u - 0.8) - 0.5 * theta_e**2 - 0.1 * abs(theta_e)
    assert reward == pytest.approx(expected, rel=1e-12)
    assert observation.shape == (4,)  # v is not observed
    for key in ("v", "force_x_body", "force_y_body", "moment", "wake_size", "bound_circulation"):
        assert key in info
    assert info["wake_size"] == 1
    assert not terminated
    assert not truncated


def test_same_seed_same_episode_and_reset_clears_the_wake() -> None:
    def episode() -> np.ndarray:
        env = SwimmerEnv(episode_seconds=3.0)
        env.reset(seed=0)
        rng = np.random.default_rng(5)
        return np.array([env.step(rng.uniform(-1, 1, 1).astype(np.float32))[0] for _ in range(30)])

    np.testing.assert_array_equal(episode(), episode())
    env = SwimmerEnv()
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.array([1.0], np.float32))
    assert env.step(np.array([1.0], np.float32))[4]["wake_size"] == 6
    assert env.reset(seed=0)[1]["wake_size"] == 0


def test_render_draws_foil_and_wake() -> None:
    env = SwimmerEnv(render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(10):
        env.step(np.array([1.0], np.float32))
    frame = env.render()
    assert frame is not None
    assert frame.shape[2] == 3
    assert frame.min() < 50


def test_bad_arguments_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="foil must be one of"):
        SwimmerEnv(foil="naca0012x")
    with pytest.raises(ParameterError, match="panels"):
        SwimmerEnv(panels=0)
    bad = tmp_path / "s.toml"
    bad.write_text("[swimmer]\nmass = -1.0\n")
    with pytest.raises(ParameterError, match="mass must be > 0"):
        SwimmerEnv(params=bad)
    bad.write_text("[swimmer]\nweight = 1.0\n")
    with pytest.raises(ParameterError, match="weight"):
        SwimmerEnv(params=bad)
    with pytest.raises(ParameterError, match="does not exist"):
        SwimmerEnv(params=tmp_path / "none.toml")


def test_params_from_toml(tmp_path: Path) -> None:
    file = tmp_path / "s.toml"
    file.write_text("[swimmer]\nmass = 0.7\ndamping_u = 0.03\n")
    env = SwimmerEnv(params=file)
    assert env.backend.swimmers[0].params == SwimmerParams(mass=0.7, damping_u=0.03)  # type: ignore[attr-defined]


def test_exploration_like_torques_never_give_non_finite_observations() -> None:
    """Epsilon-greedy draws of sd 3 through 4 tanh(a / 4), and Gaussian jitter, 300 steps."""
    env = SwimmerEnv(episode_seconds=30.0)
    env.reset(seed=0)
    rng = np.random.default_rng(11)
    raw = 1.0
    for _ in range(300):
        raw = rng.normal(0.0, 3.0) if rng.uniform() < 0.2 else raw + rng.normal(0.0, 0.2)
        action = np.array([np.tanh(raw / 4.0)], dtype=np.float32)
        observation, reward, *_ = env.step(action)
        assert np.all(np.isfinite(observation))
        assert np.isfinite(reward)
