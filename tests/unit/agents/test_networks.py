"""Actor and critic: shapes, attenuation, and the numpy forward used by the rollouts."""

from __future__ import annotations

import pickle
from copy import deepcopy

import numpy as np
import pytest
import torch

from kutta.agents.fitting import batch_forward
from kutta.agents.networks import (
    TORQUE_LIMIT,
    Actor,
    Critic,
    attenuate,
    flatten,
    numpy_forward,
    raw_to_env_action,
    torque_to_raw,
)
from kutta.errors import ParameterError

#: float64 forward passes agree to round-off.
FORWARD_TOLERANCE = 1e-12


def test_shapes_and_parameter_count() -> None:
    actor, critic = Actor(), Critic()
    assert actor(torch.zeros(7, 4, dtype=torch.float64)).shape == (7, 1)
    assert critic.value(
        torch.zeros(7, 4, dtype=torch.float64), torch.zeros(7, 1, dtype=torch.float64)
    ).shape == (7, 1)
    # 5 hidden layers of 40: (4+1)*40 + 4*(41*40) + 41 parameters for the actor.
    assert actor.flat_parameters().size == 5 * 40 + 4 * 41 * 40 + 41
    assert critic.flat_parameters().size == 6 * 40 + 4 * 41 * 40 + 41


def test_attenuation_bounds_and_inverse() -> None:
    raw = np.array([-100.0, -4.0, -0.1, 0.0, 0.1, 4.0, 100.0])
    torque = attenuate(raw)
    assert np.all(np.abs(torque) <= TORQUE_LIMIT)  # tanh rounds to 1 far out
    np.testing.assert_allclose(torque[[2, 4]], [-0.1, 0.1], atol=1e-4)  # tanh x ~ x near 0
    np.testing.assert_allclose(raw_to_env_action(raw) * TORQUE_LIMIT, torque)
    np.testing.assert_allclose(torque_to_raw(torque[1:-1]), raw[1:-1], rtol=1e-12)
    with pytest.raises(ParameterError, match="strictly inside"):
        torque_to_raw(np.array([4.0]))


def test_numpy_forward_matches_torch() -> None:
    rng = np.random.default_rng(3)
    critic = Critic()
    critic.initialise(rng)
    inputs = rng.normal(size=(9, 5))
    with torch.no_grad():
        expected = critic(torch.from_numpy(inputs)).numpy()
    np.testing.assert_allclose(
        numpy_forward(critic.numpy_state(), inputs), expected, atol=FORWARD_TOLERANCE
    )


@pytest.mark.parametrize("network", [Actor, Critic])
def test_the_three_forward_passes_agree(network: type[Actor] | type[Critic]) -> None:
    """torch (training), numpy_forward (rollouts, row by row) and the fits' blocked forward
    pass are three copies of one network kept for speed: pinned together here."""
    rng = np.random.default_rng(7)
    model = network()
    model.initialise(rng)
    with torch.no_grad():  # non-zero biases, so that the bias terms are pinned too
        for parameter in model.parameters():
            parameter.add_(torch.from_numpy(rng.normal(scale=0.1, size=parameter.shape)))
    inputs = rng.normal(scale=2.0, size=(257, model.sizes[0]))
    with torch.no_grad():
        expected = model(torch.from_numpy(inputs)).numpy()
    flat = flatten(model.numpy_state())
    np.testing.assert_allclose(numpy_forward(flat, inputs), expected, atol=FORWARD_TOLERANCE)
    fitted = batch_forward(flat.parameters, flat.sizes, inputs)
    np.testing.assert_allclose(fitted, expected, atol=FORWARD_TOLERANCE)
    assert np.ptp(expected) > 0.1  # the inputs reach past the ReLUs


def test_initialise_is_seeded_and_glorot() -> None:
    first, second = Actor(), Actor()
    first.initialise(np.random.default_rng(1))
    second.initialise(np.random.default_rng(1))
    np.testing.assert_array_equal(first.flat_parameters(), second.flat_parameters())
    weight = first.numpy_state()["layers.2.weight"]
    assert np.max(np.abs(weight)) <= np.sqrt(6.0 / 80.0)
    assert np.all(first.numpy_state()["layers.0.bias"] == 0.0)


def test_load_numpy_state_refuses_wrong_shapes() -> None:
    state = Actor().numpy_state()
    state["layers.0.weight"] = np.zeros((40, 5))
    with pytest.raises(ParameterError, match=r"layers\.0\.weight"):
        Actor().load_numpy_state(state)


def _gathered(network: Critic) -> np.ndarray:
    """The parameters read through torch, as the slow path of ``flat_parameters`` does."""
    return torch.nn.utils.parameters_to_vector(network.parameters()).detach().numpy().copy()


def test_flat_parameters_follow_every_way_of_writing_the_weights() -> None:
    critic = Critic()
    critic.initialise(np.random.default_rng(0))
    assert np.array_equal(critic.flat_parameters(), _gathered(critic))
    optimiser = torch.optim.SGD(critic.parameters(), lr=0.1)
    critic(torch.ones(3, 5, dtype=torch.float64)).sum().backward()
    optimiser.step()  # in place, through torch
    assert np.array_equal(critic.flat_parameters(), _gathered(critic))
    values = np.random.default_rng(1).normal(size=critic.flat_parameters().size)
    critic.set_flat_parameters(values)  # through the shared vector
    assert np.array_equal(_gathered(critic), values)
    assert np.array_equal(critic.numpy_state()["layers.10.bias"], values[-1:])


def test_a_deep_copy_keeps_its_own_weights() -> None:
    critic = Critic()
    critic.initialise(np.random.default_rng(0))
    copy = deepcopy(critic)  # its parameters no longer view one vector: the slow paths
    values = np.arange(critic.flat_parameters().size, dtype=np.float64)
    copy.set_flat_parameters(values)
    assert np.array_equal(copy.flat_parameters(), values)
    assert np.array_equal(_gathered(copy), values)
    assert np.array_equal(critic.flat_parameters(), _gathered(critic))
    assert not np.array_equal(critic.flat_parameters(), values)


def test_set_flat_parameters_refuses_a_wrong_size() -> None:
    with pytest.raises(ParameterError, match="flat parameters must be"):
        Actor().set_flat_parameters(np.zeros(3))


def test_an_unpickled_copy_keeps_its_own_weights() -> None:
    critic = Critic()
    critic.initialise(np.random.default_rng(0))
    copy = pickle.loads(pickle.dumps(critic))
    values = np.arange(critic.flat_parameters().size, dtype=np.float64)
    copy.set_flat_parameters(values)
    assert np.array_equal(_gathered(copy), values)
    assert np.array_equal(critic.flat_parameters(), _gathered(critic))
