"""The supervised Adam fits of the paper's DPG, in one compiled kernel per fit.

The paper fits both networks to their targets "using 5 epochs of the adam algorithm"
with Keras ``Model.fit()`` (section "Deterministic policy gradient"; PAPER-NOTES item 7:
mini-batches of 32 unless told otherwise). With torch, each Adam step on these tiny
(5 x 40) networks costs ~400 us of per-operation dispatch, not arithmetic. Here one call
of a numba kernel runs every epoch and mini-batch of a fit -- forward, backward (mean
squared error) and Adam -- on the network's flat parameter vector, and the torch module
is read once and written once per fit.

Adam follows ``torch.optim.Adam`` exactly (bias-corrected moments,
``p -= lr m_hat / (sqrt(v_hat) + eps)``); the paper's settings are Kingma & Ba's
(lr 1e-3, beta1 0.9, beta2 0.999) with ``eps = 1e-7``. The moments persist between fits,
as they do across repeated ``Model.fit()`` calls of one compiled Keras model.
``tests/unit/agents/test_fitting.py`` checks the kernel against torch autograd + Adam.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from kutta import checks
from kutta.agents.networks import MultiLayerPerceptron
from kutta.errors import ParameterError, SimulationError


@dataclass(frozen=True)
class AdamSettings:
    """Adam hyper-parameters (Kingma & Ba p. 2, with the paper's epsilon = 1e-7)."""

    learning_rate: float = 1e-3
    beta1: float = 0.9
    beta2: float = 0.999
    epsilon: float = 1e-7

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "learning_rate", checks.positive("learning_rate", self.learning_rate)
        )
        for name in ("beta1", "beta2"):
            value = checks.non_negative(name, getattr(self, name))
            if value >= 1.0:
                raise ParameterError(f"{name} must lie in [0, 1), got {value!r}")
            object.__setattr__(self, name, value)
        object.__setattr__(self, "epsilon", checks.positive("epsilon", self.epsilon))


@dataclass
class AdamState:
    """First and second moments (P,) float64 and the step count of one network's Adam."""

    first_moment: np.ndarray
    second_moment: np.ndarray
    step: int = 0

    @classmethod
    def zeros(cls, size: int) -> AdamState:
        """Fresh moments for a network of ``size`` parameters."""
        return cls(np.zeros(size), np.zeros(size), 0)


@dataclass
class FittedNetwork:
    """A network and its optimiser state: what one supervised fit updates."""

    network: MultiLayerPerceptron
    settings: AdamSettings = field(default_factory=AdamSettings)
    adam: AdamState = field(init=False)

    def __post_init__(self) -> None:
        self.adam = AdamState.zeros(self.network.flat_parameters().size)


def epoch_orders(rng: np.random.Generator, count: int, epochs: int) -> np.ndarray:
    """(epochs, count) int64: a fresh shuffle of ``range(count)`` per epoch (Keras' default)."""
    return np.stack([rng.permutation(count) for _ in range(epochs)]).astype(np.int64)


def fit(
    model: FittedNetwork,
    inputs: np.ndarray,
    targets: np.ndarray,
    order: np.ndarray,
    batch_size: int,
) -> float:
    """Fit ``model`` to ``targets`` by mini-batch Adam on the mean squared error.

    Args:
        model: the network and its Adam state, both updated in place.
        inputs: (N, input size) float64 network inputs.
        targets: (N, output size) float64 regression targets.
        order: (epochs, N) int64, the sample order of each epoch (see :func:`epoch_orders`);
            each epoch runs ``ceil(N / batch_size)`` steps, the last on the remainder.
        batch_size: samples per mini-batch, >= 1.

    Returns:
        The mean squared error over the last epoch's mini-batches (the loss Keras
        reports), a float.

    Raises:
        SimulationError: if the parameters or the loss become non-finite.
    """
    sizes = np.asarray(model.network.sizes, dtype=np.int64)
    inputs = np.ascontiguousarray(inputs, dtype=np.float64)
    targets = np.ascontiguousarray(np.reshape(targets, (len(targets), -1)), dtype=np.float64)
    if inputs.shape != (len(targets), sizes[0]) or targets.shape[1] != sizes[-1]:
        raise ParameterError(
            f"inputs must be (N, {sizes[0]}) and targets (N, {sizes[-1]}), got "
            f"{inputs.shape} and {targets.shape}"
        )
    order = np.ascontiguousarray(order, dtype=np.int64)
    if order.ndim != 2 or order.shape[1] != len(inputs):
        raise ParameterError(f"order must be (epochs, {len(inputs)}), got {order.shape}")
    settings, adam = model.settings, model.adam
    parameters = model.network.flat_parameters()
    adam.step, loss = _fit_kernel(
        parameters,
        adam.first_moment,
        adam.second_moment,
        adam.step,
        sizes,
        inputs,
        targets,
        order,
        checks.positive_int("batch_size", batch_size),
        settings.learning_rate,
        settings.beta1,
        settings.beta2,
        settings.epsilon,
    )
    if not (math.isfinite(loss) and np.all(np.isfinite(parameters))):
        raise SimulationError(f"the supervised fit diverged (loss {loss!r}, non-finite weights)")
    model.network.set_flat_parameters(parameters)
    return float(loss)


@numba.njit(cache=True, fastmath=True)
def _dense_layer(
    params: np.ndarray, offset: int, n_in: int, n_out: int, inputs: np.ndarray
) -> np.ndarray:
    """``inputs W^T + b``: (rows, n_in) -> (rows, n_out), W and b at ``params[offset:]``."""
    bias = offset + n_out * n_in
    z: np.ndarray = np.dot(inputs, params[offset:bias].reshape(n_out, n_in).T)
    for i in range(z.shape[0]):
        for o in range(n_out):
            z[i, o] += params[bias + o]
    return z


@numba.njit(cache=True, fastmath=True)
def _relu(values: np.ndarray) -> None:
    """ReLU of a (rows, n) array in place."""
    for i in range(values.shape[0]):
        for o in range(values.shape[1]):
            if values[i, o] <= 0.0:
                values[i, o] = 0.0


@numba.njit(cache=True, fastmath=True)
def batch_forward(params: np.ndarray, sizes: np.ndarray, inputs: np.ndarray) -> np.ndarray:
    """The forward pass of the fits: (N, sizes[0]) -> (N, sizes[-1]), BLAS matrix products.

    The torch module (``MultiLayerPerceptron.forward``), ``networks.numpy_forward`` (row
    by row, for rollouts) and this (for the fits) are three evaluations of one network,
    each kept for its speed; ``tests/unit/agents/test_networks.py`` pins them together.
    """
    offset = 0
    current = np.ascontiguousarray(inputs)
    for layer in range(sizes.size - 1):
        current = _dense_layer(params, offset, sizes[layer], sizes[layer + 1], current)
        if layer < sizes.size - 2:
            _relu(current)
        offset += sizes[layer + 1] * (sizes[layer] + 1)
    return current


@numba.njit(cache=True, fastmath=True)
def _fit_kernel(
    params: np.ndarray,
    first: np.ndarray,
    second: np.ndarray,
    step: int,
    sizes: np.ndarray,
    inputs: np.ndarray,
    targets: np.ndarray,
    order: np.ndarray,
    batch_size: int,
    lr: float,
    beta1: float,
    beta2: float,
    eps: float,
) -> tuple[int, float]:
    """All epochs of mini-batch Adam on a ReLU MLP; updates params/first/second in place.

    Layer l has weight W_l (sizes[l+1], sizes[l]) then bias b_l (sizes[l+1],) in
    ``params``; ``acts[l]`` is the (rows, sizes[l]) post-ReLU input of layer l and
    ``delta`` the gradient of the batch loss with respect to a layer's pre-activations.
    The matrix products go to BLAS (numba's ``np.dot``): hand-written loops measured
    4x slower on these 32 x 40 x 40 products.
    """
    layers = sizes.size - 1
    offsets = np.zeros(layers + 1, dtype=np.int64)
    for layer in range(layers):
        offsets[layer + 1] = offsets[layer] + sizes[layer + 1] * (sizes[layer] + 1)
    grad = np.zeros(params.size)
    epochs, count = order.shape
    acts = [np.zeros((1, 1))] * (layers + 1)
    loss = 0.0
    for epoch in range(epochs):
        loss_sum = 0.0
        batches = 0
        for start in range(0, count, batch_size):
            rows = min(batch_size, count - start)
            index = order[epoch, start : start + rows]
            batch = np.empty((rows, sizes[0]))
            wanted = np.empty((rows, sizes[layers]))
            for i in range(rows):
                batch[i] = inputs[index[i]]
                wanted[i] = targets[index[i]]
            acts[0] = batch
            for layer in range(layers):  # forward
                acts[layer + 1] = _dense_layer(
                    params, offsets[layer], sizes[layer], sizes[layer + 1], acts[layer]
                )
                if layer < layers - 1:
                    _relu(acts[layer + 1])
            diff = acts[layers] - wanted  # mean squared error and its gradient
            loss_sum += (diff * diff).sum() / diff.size
            batches += 1
            delta = diff * (2.0 / diff.size)
            for layer in range(layers - 1, -1, -1):  # backward
                n_in, n_out = sizes[layer], sizes[layer + 1]
                w0 = offsets[layer]
                b0 = w0 + n_out * n_in
                grad[w0:b0] = np.dot(delta.T, acts[layer]).ravel()
                grad[b0 : b0 + n_out] = delta.sum(axis=0)
                if layer > 0:
                    below = np.dot(delta, params[w0:b0].reshape(n_out, n_in))
                    entering = acts[layer]
                    for i in range(rows):
                        for k in range(n_in):
                            if entering[i, k] <= 0.0:
                                below[i, k] = 0.0
                    delta = below
            step += 1  # Adam, as torch.optim.Adam
            correction1 = 1.0 - beta1**step
            root_correction2 = math.sqrt(1.0 - beta2**step)
            step_size = lr / correction1
            for p in range(params.size):
                g = grad[p]
                first[p] = beta1 * first[p] + (1.0 - beta1) * g
                second[p] = beta2 * second[p] + (1.0 - beta2) * g * g
                params[p] -= step_size * first[p] / (math.sqrt(second[p]) / root_correction2 + eps)
        loss = loss_sum / batches
    return step, loss
