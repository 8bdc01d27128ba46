"""The task: reward eq. (13), observation, action validation, configuration checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kutta.envs.task import (
    RewardWeights,
    TaskConfig,
    action_to_torque,
    observe,
    tracking_reward,
)
from kutta.errors import ParameterError, SimulationError


def test_reward_is_equation_13() -> None:
    weights = RewardWeights()
    # u - u_t = -0.5, theta_e = 0.2: -(0.25 + 0.1 + 0.5 * 0.04 + 0.02) = -0.39
    assert float(tracking_reward(0.5, 1.0, 0.2, weights)) == pytest.approx(-0.39)
    assert float(tracking_reward(1.0, 1.0, 0.0, weights)) == 0.0
    # Even in both errors.
    assert float(tracking_reward(1.5, 1.0, -0.2, weights)) == pytest.approx(-0.39)


def test_observation_wraps_heading_error_into_minus_pi_pi() -> None:
    kinematics = np.array([[1.0, 0.5, 0.0, 0.0, 3.0], [0.2, -0.1, 5.0, 5.0, -3.0]])
    observation, error = observe(kinematics, np.array([-3.0, 3.0]), np.array([0.8, 1.2]))
    assert observation.dtype == np.float32
    assert observation.shape == (2, 4)
    assert error[0] == pytest.approx(2 * math.pi - 6.0)
    assert error[1] == pytest.approx(6.0 - 2 * math.pi)
    np.testing.assert_allclose(observation[:, 3], [0.8, 1.2])


def test_observation_refuses_non_finite_or_runaway_states() -> None:
    with pytest.raises(SimulationError, match="physical envelope"):
        observe(np.array([[np.nan, 0, 0, 0, 0]]), np.zeros(1), np.ones(1))
    with pytest.raises(SimulationError, match=r"u = 1000\.0"):
        observe(np.array([[1000.0, 0, 0, 0, 0]]), np.zeros(1), np.ones(1))


def test_action_validation() -> None:
    np.testing.assert_allclose(action_to_torque([0.5], 4.0, 1), [2.0])
    np.testing.assert_allclose(action_to_torque(np.float32(1.0), 4.0, 1), [4.0])
    # Outside the box: clipped, as Gymnasium's continuous-control environments do.
    np.testing.assert_allclose(action_to_torque([1.5, -7.0], 4.0, 2), [4.0, -4.0])
    for bad in (None, "0.5", True, np.array(["a"]), [object()]):
        with pytest.raises(ParameterError, match="action must be a number or an array"):
            action_to_torque(bad, 4.0, 1)
    with pytest.raises(ParameterError, match="must be finite"):
        action_to_torque([np.nan], 4.0, 1)
    with pytest.raises(ParameterError, match="must hold 2 value"):
        action_to_torque([0.1], 4.0, 2)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dt": 0.0}, "dt must be > 0"),
        ({"episode_seconds": -1.0}, "episode_seconds must be > 0"),
        ({"dt": 1.0, "episode_seconds": 0.4}, "at least one dt"),
        ({"torque_limit": math.nan}, "torque_limit must be finite"),
        ({"u_target_range": (1.2, 0.8)}, "low <= high"),
        ({"u_target_range": (-1.0, 1.0)}, r"within \[0, 10.0\]"),
        ({"u_target_range": 1.0}, "must be a pair"),
    ],
)
def test_config_refuses_bad_values(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        TaskConfig(**kwargs)  # type: ignore[arg-type]


def test_episode_steps() -> None:
    assert TaskConfig().episode_steps == 1000
    assert TaskConfig(dt=0.05, episode_seconds=10.0).episode_steps == 200


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"u_target": "fast"}, "u_target must be a number or an array of numbers, got 'fast'"),
        ({"u_target": True}, "u_target must be a number"),
        ({"theta_target": [None]}, "theta_target must be a number"),
        ({"initial_state": "rest"}, "initial_state (u, omega, x, y, theta) must be a number"),
        ({"initial_state": [1e6, 0, 0, 0, 0]}, "must start inside the physical envelope"),
        ({"initial_state": [0, -300.0, 0, 0, 0]}, "must start inside the physical envelope"),
    ],
)
def test_reset_options_are_refused_by_name(options: dict[str, object], message: str) -> None:
    import gymnasium as gym

    import kutta  # noqa: F401 - registers the environments

    env = gym.make("kutta/Sleigh-v0")
    with pytest.raises(ParameterError) as refused:
        env.reset(seed=0, options=options)
    assert message in str(refused.value)
