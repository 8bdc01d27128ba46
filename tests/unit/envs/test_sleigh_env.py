"""kutta/Sleigh-v0: Gymnasium and SB3 checkers, options, determinism, vector env."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import kutta  # noqa: F401  (registers the environments)
from kutta.envs import SleighEnv, SleighVectorEnv
from kutta.errors import ParameterError
from kutta.frames import wrap_angle
from kutta.sleigh import SleighParams, advance


def test_registered_and_passes_both_checkers() -> None:
    env = gymnasium.make("kutta/Sleigh-v0")
    check_env(env.unwrapped)
    sb3_check_env(SleighEnv(), warn=True)
    assert env.observation_space.shape == (4,)
    assert env.action_space.shape == (1,)


def test_reset_defaults_and_options() -> None:
    env = SleighEnv(u_target_range=(0.5, 2.0))
    observation, info = env.reset(seed=0)
    assert observation[:3].tolist() == [0.0, 0.0, 0.0]
    assert 0.5 <= observation[3] <= 2.0
    assert info["theta_target"] == 0.0
    assert info["time"] == 0.0
    observation, info = env.reset(
        options={"u_target": 1.5, "theta_target": 0.4, "initial_state": [0.3, 0.1, 1.0, 2.0, 0.2]}
    )
    np.testing.assert_allclose(observation, [0.3, 0.1, 0.2, 1.5], rtol=1e-6)
    assert (info["x"], info["y"]) == (1.0, 2.0)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"speed": 1.0}, "unknown reset option"),
        ({"u_target": -0.5}, r"u_target must lie within \[0, 10.0\]"),
        ({"u_target": float("nan")}, "u_target must be finite"),
        ({"initial_state": [0.0, 0.0]}, r"initial_state \(u, omega, x, y, theta\) must have shape"),
        ({"initial_state": [0.0, 0.0, 0.0, 0.0, float("inf")]}, "finite"),
    ],
)
def test_bad_reset_options_are_refused(options: dict[str, object], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        SleighEnv().reset(seed=0, options=options)


def test_bad_constructor_arguments_are_refused() -> None:
    with pytest.raises(ParameterError, match=r"preset name"):
        SleighEnv(params="medium")
    with pytest.raises(ParameterError, match="dt must be > 0"):
        SleighEnv(dt=-0.1)
    with pytest.raises(ParameterError, match="render_mode"):
        SleighEnv(render_mode="human")
    with pytest.raises(ParameterError, match="substeps"):
        SleighEnv(substeps=0)


def test_step_follows_the_sleigh_and_reward_of_the_state_after_the_step() -> None:
    params = SleighParams.high_speed()
    env = SleighEnv(params=params, u_target_range=(1.0, 1.0))
    env.reset(seed=0)
    state = np.zeros((1, 5))
    for k in range(30):
        action = np.array([np.sin(0.1 * k)], dtype=np.float32)
        observation, reward, terminated, truncated, info = env.step(action)
        state = advance(params, state, 4.0 * action.astype(np.float64), 0.1)
        u, omega, theta = state[0, 0], state[0, 1], wrap_angle(-state[0, 4])
        expected = -((u - 1) ** 2) - 0.2 * abs(u - 1) - 0.5 * theta**2 - 0.1 * abs(theta)
        assert reward == pytest.approx(expected, rel=1e-9)
        assert observation[1] == pytest.approx(omega, rel=1e-6)
        assert not terminated
        assert not truncated
    assert info["torque"] == pytest.approx(4.0 * np.sin(2.9), rel=1e-6)
    assert info["time"] == pytest.approx(3.0)


def test_truncates_after_episode_seconds_and_never_terminates() -> None:
    env = SleighEnv(episode_seconds=2.0, dt=0.1)
    env.reset(seed=0)
    flags = [env.step(np.zeros(1, dtype=np.float32))[2:4] for _ in range(20)]
    assert [t for t, _ in flags] == [False] * 20
    assert [t for _, t in flags] == [False] * 19 + [True]


def test_bad_actions_are_refused_and_out_of_box_actions_clipped() -> None:
    env = SleighEnv()
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([2.0], dtype=np.float32))
    assert info["torque"] == pytest.approx(env.config.torque_limit)
    with pytest.raises(ParameterError, match="finite"):
        env.step(np.array([np.nan], dtype=np.float32))


def test_same_seed_same_episode() -> None:
    def episode(seed: int) -> np.ndarray:
        env = SleighEnv(u_target_range=(0.2, 3.0))
        env.action_space.seed(seed)
        observations = [env.reset(seed=seed)[0]]
        for _ in range(50):
            observations.append(env.step(env.action_space.sample())[0])
        return np.array(observations)

    np.testing.assert_array_equal(episode(7), episode(7))
    assert not np.array_equal(episode(7), episode(8))


def test_set_targets_changes_the_observation_mid_episode() -> None:
    env = SleighEnv()
    env.reset(seed=0, options={"initial_state": [0, 0, 0, 0, 0.5]})
    observation = env.set_targets(u_target=2.0, theta_target=1.0)
    np.testing.assert_allclose(observation[2:], [0.5, 2.0], rtol=1e-6)


def test_render_rgb_array() -> None:
    env = SleighEnv(render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.array([0.5], dtype=np.float32))
    frame = env.render()
    assert frame is not None
    assert frame.dtype == np.uint8
    assert frame.ndim == 3
    assert frame.shape[2] == 3
    assert frame.min() < 50  # the body is drawn in black on white
    assert SleighEnv().render() is None


def test_vector_env_matches_single_envs() -> None:
    targets = np.array([0.5, 1.0, 1.5])
    vector = SleighVectorEnv(3, params="high-speed", episode_seconds=1.0)
    observations, _ = vector.reset(seed=0, options={"u_target": targets})
    singles = [SleighEnv(params="high-speed", episode_seconds=1.0) for _ in range(3)]
    for env, target in zip(singles, targets, strict=True):
        env.reset(seed=0, options={"u_target": float(target)})
    rng = np.random.default_rng(0)
    for _ in range(10):
        actions = rng.uniform(-1, 1, size=(3, 1)).astype(np.float32)
        observations, rewards, terminated, truncated, _ = vector.step(actions)
        for i, env in enumerate(singles):
            single = env.step(actions[i])
            np.testing.assert_array_equal(observations[i], single[0])
            assert rewards[i] == single[1]
    assert truncated.all()
    assert not terminated.any()
    # Next-step autoreset: the following step starts new episodes with reward 0.
    observations, rewards, *_ = vector.step(np.zeros((3, 1), dtype=np.float32))
    assert np.all(rewards == 0.0)
    assert np.all(observations[:, :3] == 0.0)


def test_curriculum_range_reaches_through_vector_envs() -> None:
    envs = gymnasium.vector.SyncVectorEnv([lambda: SleighEnv() for _ in range(2)])
    envs.call("set_u_target_range", 2.0, 3.0)
    observations, _ = envs.reset(seed=1)
    assert np.all((observations[:, 3] >= 2.0) & (observations[:, 3] <= 3.0))
    # set_attr takes one value per sub-environment when given a list.
    envs.set_attr("u_target_range", [(0.1, 0.2), (0.3, 0.4)])
    observations, _ = envs.reset(seed=1)
    assert 0.1 <= observations[0, 3] <= 0.2
    assert 0.3 <= observations[1, 3] <= 0.4
    with pytest.raises(ParameterError, match="low <= high"):
        envs.call("set_u_target_range", 3.0, 2.0)
    batched = gymnasium.make_vec(
        "kutta/Sleigh-v0", num_envs=4, vectorization_mode="vector_entry_point"
    )
    batched.unwrapped.u_target_range = (0.4, 0.6)
    observations, _ = batched.reset(seed=2)
    assert np.all((observations[:, 3] >= 0.4) & (observations[:, 3] <= 0.6))
