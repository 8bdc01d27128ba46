"""The fused Adam fit against torch autograd + torch.optim.Adam."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from kutta.agents.fitting import AdamSettings, FittedNetwork, epoch_orders, fit
from kutta.agents.networks import Critic
from kutta.errors import ParameterError, SimulationError

#: Same init, same mini-batch order: the kernel and torch differ only by float64
#: summation order (fastmath, the kernel's loops) over 5 epochs x 32 steps.
WEIGHT_TOLERANCE = 1e-9
#: The float32 kernel against float64 torch after the same 160 steps: float32 round-off
#: (~6e-8 relative) of the activations and gradients, carried through Adam's normalised
#: steps of ~lr = 1e-3 each; the weights themselves are O(0.1-0.3).
FLOAT32_WEIGHT_TOLERANCE = 2e-4


def _torch_reference(precision: str) -> tuple[np.ndarray, np.ndarray, float, FittedNetwork]:
    """The kernel's and torch's weights after one fit of 5 epochs, the loss, the model."""
    rng = np.random.default_rng(0)
    critic = Critic()
    critic.initialise(rng)
    reference = Critic()
    reference.load_numpy_state(critic.numpy_state())
    inputs = rng.normal(size=(1000, 5))
    targets = np.sin(inputs.sum(axis=1, keepdims=True))
    order = epoch_orders(rng, 1000, 5)
    settings = AdamSettings()
    model = FittedNetwork(critic, settings)
    loss = fit(model, inputs, targets, order, batch_size=32, precision=precision)
    betas = (settings.beta1, settings.beta2)
    optimiser = torch.optim.Adam(
        reference.parameters(), lr=settings.learning_rate, betas=betas, eps=settings.epsilon
    )
    x, y = torch.from_numpy(inputs), torch.from_numpy(targets)
    for epoch in range(5):
        for start in range(0, 1000, 32):  # 31 full batches and one of 8, as Keras does
            index = torch.from_numpy(order[epoch, start : start + 32])
            optimiser.zero_grad()
            torch.nn.functional.mse_loss(reference(x[index]), y[index]).backward()
            optimiser.step()
    assert 0.0 < loss < float(np.var(targets))  # it learned something
    return critic.flat_parameters(), reference.flat_parameters(), loss, model


def test_kernel_matches_torch_adam() -> None:
    kernel, reference, _, model = _torch_reference("float64")
    np.testing.assert_allclose(kernel, reference, atol=WEIGHT_TOLERANCE)
    assert model.adam.step == 5 * 32


def test_float32_kernel_follows_torch_adam() -> None:
    kernel, reference, _, model = _torch_reference("float32")
    np.testing.assert_allclose(kernel, reference, atol=FLOAT32_WEIGHT_TOLERANCE)
    assert np.array_equal(kernel.astype(np.float32).astype(np.float64), kernel)  # float32 values
    assert np.array_equal(model.adam.first_moment.astype(np.float32), model.adam.first_moment)
    assert model.adam.step == 5 * 32


def test_unknown_precision_is_refused() -> None:
    model = FittedNetwork(Critic())
    with pytest.raises(ParameterError, match="precision must be one of float64, float32"):
        fit(model, np.zeros((4, 5)), np.zeros((4, 1)), np.zeros((1, 4), np.int64), 2, "half")


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_divergence_raises(precision: str) -> None:
    rng = np.random.default_rng(3)
    critic = Critic()
    critic.initialise(rng)
    model = FittedNetwork(critic)
    inputs, targets = rng.normal(size=(64, 5)), np.full((64, 1), np.inf)
    with pytest.raises(SimulationError, match="diverged"):
        fit(model, inputs, targets, epoch_orders(rng, 64, 1), 32, precision)


def test_moments_persist_between_fits() -> None:
    rng = np.random.default_rng(1)
    critic = Critic()
    critic.initialise(rng)
    model = FittedNetwork(critic)
    inputs, targets = rng.normal(size=(64, 5)), rng.normal(size=(64, 1))
    fit(model, inputs, targets, epoch_orders(rng, 64, 1), batch_size=32)
    assert model.adam.step == 2
    assert np.any(model.adam.second_moment > 0.0)
    fit(model, inputs, targets, epoch_orders(rng, 64, 2), batch_size=32)
    assert model.adam.step == 6
