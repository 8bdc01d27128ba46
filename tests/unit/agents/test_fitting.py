"""The fused Adam fit against torch autograd + torch.optim.Adam."""

from __future__ import annotations

import numpy as np
import torch

from kutta.agents.fitting import AdamSettings, FittedNetwork, epoch_orders, fit
from kutta.agents.networks import Critic

#: Same init, same mini-batch order: the kernel and torch differ only by float64
#: summation order (fastmath, BLAS) over 5 epochs x 32 steps.
WEIGHT_TOLERANCE = 1e-9


def test_kernel_matches_torch_adam() -> None:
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
    loss = fit(model, inputs, targets, order, batch_size=32)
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
    np.testing.assert_allclose(
        critic.flat_parameters(), reference.flat_parameters(), atol=WEIGHT_TOLERANCE
    )
    assert model.adam.step == 5 * 32
    assert 0.0 < loss < float(np.var(targets))  # it learned something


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
