"""Eqs. (15)-(17) on hand-checkable networks, and bootstrapping through the time limit."""

from __future__ import annotations

import numpy as np
import torch

from kutta.agents.buffer import ReplayBuffer
from kutta.agents.dpg import (
    DPGSettings,
    Learner,
    action_gradient,
    actor_targets,
    critic_targets,
    update,
)
from kutta.agents.fitting import AdamSettings
from kutta.agents.networks import Actor, Critic

#: Eq. (17)'s central difference of a smooth critic is exact to O(da^2) plus round-off.
FINITE_DIFFERENCE_TOLERANCE = 1e-6
#: The compiled backward pass and torch autograd: the same sums in another order (float64).
BACKWARD_TOLERANCE = 1e-12
#: The same in float32: the gradients are O(0.1-1), float32 round-off ~1e-7 relative.
FLOAT32_BACKWARD_TOLERANCE = 1e-5


def _constant(network: Actor | Critic, value: float) -> None:
    """All weights zero, output bias ``value``: the network is the constant ``value``."""
    with torch.no_grad():
        for parameter in network.parameters():
            parameter.zero_()
        network.layers[-1].bias.fill_(value)


def _linear_in_action(critic: Critic, slope: float, offset: float) -> None:
    """Q(s, a) = slope * relu(a) + offset: unit 0 of each layer carries relu(a)."""
    _constant(critic, offset)
    with torch.no_grad():
        linears = [m for m in critic.layers if isinstance(m, torch.nn.Linear)]
        linears[0].weight[0, 4] = 1.0  # input 4 is the action
        for layer in linears[1:-1]:
            layer.weight[0, 0] = 1.0
        linears[-1].weight[0, 0] = slope


def test_critic_targets_eq_15() -> None:
    actor, critic = Actor(), Critic()
    _constant(actor, 0.5)
    _constant(critic, -3.0)
    batch = {
        "rewards": np.array([-1.0, -2.0]),
        "next_states": np.zeros((2, 4)),
        "terminated": np.array([False, True]),
    }
    targets = critic_targets(actor, critic, batch, gamma=0.9)
    # r + gamma Q(s', mu(s')) = -1 + 0.9 * -3; a terminal state does not bootstrap.
    np.testing.assert_allclose(targets[:, 0], [-1.0 - 2.7, -2.0])


def test_actor_targets_eq_16_both_gradients() -> None:
    actor, critic = Actor(), Critic()
    _constant(actor, 0.5)  # mu(s) = 0.5 > 0, where dQ/da = slope
    _linear_in_action(critic, slope=2.0, offset=1.0)
    states = np.zeros((3, 4))
    for method in ("autograd", "finite-difference"):
        targets = actor_targets(actor, critic, states, alpha=0.01, method=method, step=1e-5)
        np.testing.assert_allclose(targets[:, 0], 0.5 + 0.01 * 2.0, atol=1e-9)


def test_finite_difference_matches_autograd() -> None:
    rng = np.random.default_rng(5)
    critic = Critic()
    critic.initialise(rng)
    states, actions = rng.normal(size=(50, 4)), rng.normal(size=(50, 1))
    auto = action_gradient(critic, states, actions, "autograd")
    central = action_gradient(critic, states, actions, "finite-difference", 1e-5)
    np.testing.assert_allclose(central, auto, atol=FINITE_DIFFERENCE_TOLERANCE)


def _torch_action_gradient(critic: Critic, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
    s = torch.from_numpy(states)
    a = torch.from_numpy(actions).requires_grad_(True)
    (gradient,) = torch.autograd.grad(critic.value(s, a).sum(), a)
    return gradient.numpy()


def test_compiled_action_gradient_matches_torch_autograd() -> None:
    rng = np.random.default_rng(11)
    critic = Critic()
    critic.initialise(rng)
    with torch.no_grad():  # non-zero biases, so that some units are off and some on
        for parameter in critic.parameters():
            parameter.add_(torch.from_numpy(rng.normal(scale=0.1, size=parameter.shape)))
    states, actions = rng.normal(size=(150, 4)), rng.normal(scale=2.0, size=(150, 1))
    expected = _torch_action_gradient(critic, states, actions)
    assert np.ptp(expected) > 0.01
    compiled = action_gradient(critic, states, actions, "autograd")
    assert compiled.shape == (150, 1)
    assert compiled.dtype == np.float64
    np.testing.assert_allclose(compiled, expected, atol=BACKWARD_TOLERANCE)
    single = action_gradient(critic, states, actions, "autograd", precision="float32")
    np.testing.assert_allclose(single, expected, atol=FLOAT32_BACKWARD_TOLERANCE)


def test_targets_in_float32_follow_float64() -> None:
    rng = np.random.default_rng(12)
    actor, critic = Actor(), Critic()
    actor.initialise(rng)
    critic.initialise(rng)
    batch = {
        "rewards": rng.normal(size=70),
        "next_states": rng.normal(size=(70, 4)),
        "terminated": np.zeros(70, dtype=bool),
    }
    double = critic_targets(actor, critic, batch, 0.99)
    single = critic_targets(actor, critic, batch, 0.99, precision="float32")
    np.testing.assert_allclose(single, double, atol=FLOAT32_BACKWARD_TOLERANCE)
    states = rng.normal(size=(70, 4))
    double = actor_targets(actor, critic, states, 0.01, "autograd", 1e-5)
    single = actor_targets(actor, critic, states, 0.01, "autograd", 1e-5, "float32")
    np.testing.assert_allclose(single, double, atol=FLOAT32_BACKWARD_TOLERANCE)


def test_time_limit_is_bootstrapped_by_an_update() -> None:
    """The last transition of an episode (truncated) keeps gamma Q(s', mu(s'))."""
    actor, critic = Actor(), Critic()
    _constant(actor, 0.0)
    _constant(critic, -10.0)
    buffer = ReplayBuffer(10)
    zeros = np.zeros((1, 4), dtype=np.float32)
    buffer.add(zeros, np.zeros((1, 1)), np.array([-1.0]), zeros, np.array([False]))
    truncated_target = critic_targets(actor, critic, buffer.batch(np.array([0])), gamma=0.99)
    assert truncated_target[0, 0] == -1.0 + 0.99 * -10.0
    learner = Learner.create(actor, critic, AdamSettings(learning_rate=0.1))
    settings = DPGSettings(sample_size=1, epochs=50, batch_size=1)
    update(learner, buffer, np.random.default_rng(0), settings, alpha=0.0)
    with torch.no_grad():
        zero_state, zero_action = (
            torch.zeros(1, 4, dtype=torch.float64),
            torch.zeros(1, 1, dtype=torch.float64),
        )
        value = critic.value(zero_state, zero_action).item()
    assert value < -5.0  # pulled towards -10.9, not towards the un-bootstrapped -1


def test_frozen_actor_is_not_fitted() -> None:
    rng = np.random.default_rng(2)
    actor, critic = Actor(), Critic()
    actor.initialise(rng)
    critic.initialise(rng)
    before = actor.flat_parameters()
    buffer = ReplayBuffer(100)
    buffer.add(
        rng.normal(size=(40, 4)).astype(np.float32),
        rng.normal(size=(40, 1)),
        rng.normal(size=40),
        rng.normal(size=(40, 4)).astype(np.float32),
        np.zeros(40, dtype=bool),
    )
    learner = Learner.create(actor, critic, AdamSettings())
    result = update(learner, buffer, rng, DPGSettings(sample_size=40), alpha=0.0)
    np.testing.assert_array_equal(actor.flat_parameters(), before)
    assert result.actor_loss == 0.0
    assert result.critic_loss > 0.0
    update(learner, buffer, rng, DPGSettings(sample_size=40), alpha=0.01)
    assert not np.array_equal(actor.flat_parameters(), before)


def test_float32_update_runs_and_is_deterministic() -> None:
    rng = np.random.default_rng(4)
    buffer = ReplayBuffer(200)
    buffer.add(
        rng.normal(size=(150, 4)).astype(np.float32),
        rng.normal(size=(150, 1)),
        rng.normal(size=150),
        rng.normal(size=(150, 4)).astype(np.float32),
        np.zeros(150, dtype=bool),
    )
    results = []
    for _ in range(2):
        init = np.random.default_rng(5)
        actor, critic = Actor(), Critic()
        actor.initialise(init)
        critic.initialise(init)
        learner = Learner.create(actor, critic, AdamSettings())
        settings = DPGSettings(sample_size=100, precision="float32")
        result = update(learner, buffer, np.random.default_rng(6), settings, alpha=0.01)
        results.append((result, actor.flat_parameters(), critic.flat_parameters()))
    (first, *first_weights), (second, *second_weights) = results
    assert first == second
    assert first.critic_loss > 0.0
    assert first.actor_loss > 0.0
    for a, b in zip(first_weights, second_weights, strict=True):
        np.testing.assert_array_equal(a, b)
        assert np.array_equal(a.astype(np.float32).astype(np.float64), a)


def test_the_action_bound_clips_the_actor_targets_and_the_bootstrap_action() -> None:
    actor, critic = Actor(), Critic()
    _constant(actor, 30.0)  # far out on the saturated torque, 4 tanh(30 / 4) = 3.99999
    _linear_in_action(critic, slope=2.0, offset=1.0)  # Q grows with a without limit
    states = np.zeros((3, 4))
    free = actor_targets(actor, critic, states, alpha=0.5, method="autograd", step=1e-5)
    np.testing.assert_allclose(free[:, 0], 31.0)  # the paper's rule: further out
    bounded = actor_targets(actor, critic, states, 0.5, "autograd", 1e-5, action_bound=12.0)
    np.testing.assert_allclose(bounded[:, 0], 12.0)
    batch = {
        "rewards": np.zeros(2),
        "next_states": np.zeros((2, 4)),
        "terminated": np.zeros(2, dtype=bool),
    }
    # Q(s', mu(s')) = 2 * 30 + 1 without the bound, 2 * 12 + 1 with it
    np.testing.assert_allclose(critic_targets(actor, critic, batch, 1.0)[:, 0], 61.0)
    np.testing.assert_allclose(critic_targets(actor, critic, batch, 1.0, "float64", 12.0), 25.0)
    _constant(actor, -30.0)
    low = actor_targets(actor, critic, states, 0.5, "autograd", 1e-5, action_bound=12.0)
    np.testing.assert_allclose(low[:, 0], -12.0)


def test_the_action_bound_is_checked_and_off_by_default() -> None:
    import pytest

    from kutta.agents.config import load_config
    from kutta.errors import ParameterError

    assert DPGSettings().action_bound == 0.0  # the paper
    assert load_config("surrogate-dpg").dpg.action_bound == 0.0
    for stage in ("transfer", "direct-swimmer"):  # deviations 46: 3 tau_m
        assert load_config(stage).dpg.action_bound == 12.0
    with pytest.raises(ParameterError, match="action_bound"):
        DPGSettings(action_bound=-1.0)
