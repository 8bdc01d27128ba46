"""The supervised Adam fits of the paper's DPG, in one compiled kernel per fit.

The paper fits both networks to their targets "using 5 epochs of the adam algorithm"
with Keras ``Model.fit()`` (section "Deterministic policy gradient"; deviations 25:
mini-batches of 32 unless told otherwise). With torch, each Adam step on these tiny
(5 x 40) networks costs ~400 us of per-operation dispatch, not arithmetic. Here one call
of a numba kernel (:func:`_fit_kernel`) runs every epoch and mini-batch of a fit --
gather, forward, backward (mean squared error) and Adam -- on the network's flat
parameter vector, and the torch module is read once and written once per fit (a copy of
the one vector its parameters view, :meth:`MultiLayerPerceptron.flat_parameters`). The
kernel allocates its buffers once per call. Activations and deltas are feature-major
(a layer as (width, rows)); each of a layer's three products runs on the register tiles of
:mod:`kutta.agents.microkernel`, single-threaded (no BLAS, so no thread count can change a
bit), with the bias and the ReLU (forward), the ReLU' mask and the batch-major copy of the
deltas (backward) and the transposed store of the weight gradient done on the tile in
registers; ``error_model="numpy"`` lets the Adam loop vectorise (numba's default Python
error model checks every division for zero, which kept it scalar). Every sum is the one
the plain products of :func:`~kutta.agents.microkernel.accumulate_product` make, bit for
bit (``tests/unit/agents/test_microkernel.py``).

The same compiled passes give the DPG targets: :func:`batch_forward` (eq. 15's bootstrap
and eq. 16's ``mu(s)``) and :func:`input_gradient` (eq. 16's dQ/da, the critic's backward
pass to its inputs). All of them run in float64 or, with ``precision="float32"`` (the
paper's Keras type), in float32: weights, Adam moments, activations and gradients, stored
back exactly in the float64 torch modules and moments.

Adam follows ``torch.optim.Adam`` exactly (bias-corrected moments,
``p -= lr m_hat / (sqrt(v_hat) + eps)``); the paper's settings are Kingma & Ba's
(lr 1e-3, beta1 0.9, beta2 0.999) with ``eps = 1e-7``. The moments persist between fits,
as they do across repeated ``Model.fit()`` calls of one compiled Keras model.
``tests/unit/agents/test_fitting.py`` checks the kernel against torch autograd + Adam
(float64 to 1e-9, float32 to a looser named tolerance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np

from kutta import checks
from kutta.agents.microkernel import (
    accumulate_product,
    dense_relu_product,
    masked_back_product,
    transposed_weight_gradient,
)
from kutta.agents.networks import MultiLayerPerceptron
from kutta.errors import ParameterError, SimulationError

#: The arithmetic of the fits and the targets, by name (``DPGSettings.precision``).
PRECISIONS: dict[str, type[np.floating[Any]]] = {"float64": np.float64, "float32": np.float32}


def dtype_of(precision: str) -> type[np.floating[Any]]:
    """The numpy type of a precision name, ``"float64"`` or ``"float32"``."""
    if precision not in PRECISIONS:
        raise ParameterError(f"precision must be one of {', '.join(PRECISIONS)}, got {precision!r}")
    return PRECISIONS[precision]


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
    precision: str = "float64",
) -> float:
    """Fit ``model`` to ``targets`` by mini-batch Adam on the mean squared error.

    Args:
        model: the network and its Adam state, both updated in place.
        inputs: (N, input size) float64 network inputs.
        targets: (N, output size) float64 regression targets.
        order: (epochs, N) int64, the sample order of each epoch (see :func:`epoch_orders`);
            each epoch runs ``ceil(N / batch_size)`` steps, the last on the remainder.
        batch_size: samples per mini-batch, >= 1.
        precision: the arithmetic, ``"float64"`` or ``"float32"`` (weights, Adam moments,
            activations and gradients all in that type; float32 values are stored back
            exactly in the float64 module and moments).

    Returns:
        The mean squared error over the last epoch's mini-batches (the loss Keras
        reports), a float.

    Raises:
        SimulationError: if the parameters or the loss become non-finite.
    """
    dtype = dtype_of(precision)
    sizes = np.asarray(model.network.sizes, dtype=np.int64)
    inputs = np.ascontiguousarray(inputs, dtype=dtype)
    targets = np.ascontiguousarray(np.reshape(targets, (len(targets), -1)), dtype=dtype)
    if inputs.shape != (len(targets), sizes[0]) or targets.shape[1] != sizes[-1]:
        raise ParameterError(
            f"inputs must be (N, {sizes[0]}) and targets (N, {sizes[-1]}), got "
            f"{inputs.shape} and {targets.shape}"
        )
    order = np.ascontiguousarray(order, dtype=np.int64)
    if order.ndim != 2 or order.shape[1] != len(inputs):
        raise ParameterError(f"order must be (epochs, {len(inputs)}), got {order.shape}")
    settings, adam = model.settings, model.adam
    parameters = model.network.flat_parameters().astype(dtype, copy=False)
    first = adam.first_moment.astype(dtype, copy=False)  # the arrays themselves in float64
    second = adam.second_moment.astype(dtype, copy=False)
    adam.step, loss = _fit_kernel(
        parameters,
        first,
        second,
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
    adam.first_moment[:] = first
    adam.second_moment[:] = second
    if not (math.isfinite(loss) and np.all(np.isfinite(parameters))):
        raise SimulationError(f"the supervised fit diverged (loss {loss!r}, non-finite weights)")
    model.network.set_flat_parameters(parameters)
    return float(loss)


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def _layer_offsets(sizes: np.ndarray) -> np.ndarray:
    """(layers + 1,) int64: where layer l's weight starts in the flat vector (then the end)."""
    layers = sizes.size - 1
    offsets = np.zeros(layers + 1, dtype=np.int64)
    for layer in range(layers):
        offsets[layer + 1] = offsets[layer] + sizes[layer + 1] * (sizes[layer] + 1)
    return offsets


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def _dense(
    params: np.ndarray, offset: int, below: np.ndarray, above: np.ndarray, relu: bool
) -> None:
    """One layer on feature-major activations: ``above = W below + b``, ReLU'd if ``relu``.

    ``below`` is (n_in, rows), ``above`` (n_out, rows), W (n_out, n_in) and b (n_out,) at
    ``params[offset:]``.
    """
    n_out, n_in = above.shape[0], below.shape[0]
    rows = below.shape[1]
    bias = offset + n_out * n_in
    weights = params[offset:bias].reshape(n_out, n_in)
    if relu:  # bias, product and ReLU on the register tiles
        dense_relu_product(weights, below, above, params[bias : bias + n_out])
        return
    for o in range(n_out):
        value = params[bias + o]
        for i in range(rows):
            above[o, i] = value
    accumulate_product(weights, below, above)


#: Rows of one block of :func:`batch_forward` and :func:`input_gradient`.
_BLOCK_ROWS = 64


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def _forward_block(
    params: np.ndarray, sizes: np.ndarray, offsets: np.ndarray, acts_t: np.ndarray, rows: int
) -> None:
    """Forward pass of ``rows`` samples held feature-major in the flat buffer ``acts_t``.

    Layer l's (sizes[l], rows) activations start at ``rows * sum(sizes[:l])``; the caller
    fills the inputs (layer 0).
    """
    layers = sizes.size - 1
    start = 0
    for layer in range(layers):
        n_in, n_out = sizes[layer], sizes[layer + 1]
        below = acts_t[start : start + n_in * rows].reshape(n_in, rows)
        start += n_in * rows
        above = acts_t[start : start + n_out * rows].reshape(n_out, rows)
        _dense(params, offsets[layer], below, above, layer < layers - 1)


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def _forward_rows(
    params: np.ndarray,
    sizes: np.ndarray,
    offsets: np.ndarray,
    inputs: np.ndarray,
    first: int,
    rows: int,
    acts_t: np.ndarray,
) -> None:
    """Forward pass of ``inputs[first : first + rows]``, feature-major in ``acts_t``."""
    for k in range(sizes[0]):
        for i in range(rows):
            acts_t[k * rows + i] = inputs[first + i, k]
    _forward_block(params, sizes, offsets, acts_t, rows)


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def batch_forward(params: np.ndarray, sizes: np.ndarray, inputs: np.ndarray) -> np.ndarray:
    """The forward pass of the fits and the targets: (N, sizes[0]) -> (N, sizes[-1]).

    ``params`` (P,) and ``inputs`` share one float dtype (float64 or float32), which the
    result has too. Rows go through in blocks of 64, feature-major, single-threaded.
    The torch module (``MultiLayerPerceptron.forward``), ``networks.numpy_forward`` (row
    by row, for rollouts) and this are three evaluations of one network, each kept for its
    speed; ``tests/unit/agents/test_networks.py`` pins them together.
    """
    offsets = _layer_offsets(sizes)
    count, layers = inputs.shape[0], sizes.size - 1
    out = np.empty((count, sizes[layers]), dtype=params.dtype)
    acts_t = np.empty(sizes.sum() * _BLOCK_ROWS, dtype=params.dtype)
    last = sizes.sum() - sizes[layers]
    for first in range(0, count, _BLOCK_ROWS):
        rows = min(_BLOCK_ROWS, count - first)
        _forward_rows(params, sizes, offsets, inputs, first, rows, acts_t)
        for o in range(sizes[layers]):
            for i in range(rows):
                out[first + i, o] = acts_t[(last + o) * rows + i]
    return out


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def input_gradient(params: np.ndarray, sizes: np.ndarray, inputs: np.ndarray) -> np.ndarray:
    """(N, sizes[0]): the gradient of each row's summed outputs with respect to its inputs.

    The backward pass of :func:`batch_forward` (same dtype rules), down to the inputs only:
    for the critic, the last column (its action input) is eq. (16)'s dQ/da. ReLU'(0) is
    taken as 0, as torch does.
    """
    offsets = _layer_offsets(sizes)
    count, layers = inputs.shape[0], sizes.size - 1
    width = sizes.max()
    out = np.empty((count, sizes[0]), dtype=params.dtype)
    acts_t = np.empty(sizes.sum() * _BLOCK_ROWS, dtype=params.dtype)
    deltas = np.empty((2, width * _BLOCK_ROWS), dtype=params.dtype)
    deltas_t = np.empty((2, width * _BLOCK_ROWS), dtype=params.dtype)
    back = np.empty(width * _BLOCK_ROWS, dtype=params.dtype)
    ones = np.ones(sizes[0] * _BLOCK_ROWS, dtype=params.dtype)  # no ReLU' below the inputs
    for first in range(0, count, _BLOCK_ROWS):
        rows = min(_BLOCK_ROWS, count - first)
        _forward_rows(params, sizes, offsets, inputs, first, rows, acts_t)
        deltas[0, : rows * sizes[layers]] = 1
        deltas_t[0, : rows * sizes[layers]] = 1
        start = (sizes.sum() - sizes[layers]) * rows  # the output layer's activations
        current = 0
        for layer in range(layers - 1, -1, -1):
            n_in, n_out = sizes[layer], sizes[layer + 1]
            start -= n_in * rows  # this layer's inputs, (n_in, rows)
            weights = params[offsets[layer] : offsets[layer] + n_out * n_in].reshape(n_out, n_in)
            mask_t = ones if layer == 0 else acts_t[start : start + n_in * rows]
            below = 1 - current
            entering = deltas[below, : rows * n_in].reshape(rows, n_in)
            masked_back_product(  # the same sums as delta @ weights, and ReLU'
                weights,
                deltas_t[current, : n_out * rows].reshape(n_out, rows),
                deltas[current, : rows * n_out].reshape(rows, n_out),
                mask_t[: n_in * rows].reshape(n_in, rows),
                deltas_t[below, : n_in * rows].reshape(n_in, rows),
                entering,
                back[: rows * n_in].reshape(rows, n_in),
            )
            current = below
            if layer == 0:
                out[first : first + rows] = entering
    return out


@numba.njit(cache=True, fastmath=True, error_model="numpy")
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

    ``params``, ``first``, ``second`` (P,), ``inputs`` (N, sizes[0]) and ``targets``
    (N, sizes[-1]) share one float dtype, the arithmetic's (the float64 hyper-parameters
    are rounded to it once per step). Layer l has weight W_l (sizes[l+1], sizes[l]) then
    bias b_l (sizes[l+1],) in ``params``. Every buffer is allocated once per call: the
    mini-batch is gathered straight into the input activations, the forward pass runs
    feature-major (``acts_t``, layer l as (sizes[l], rows); bias and ReLU on the tiles,
    :func:`_dense`). In the backward pass ``deltas`` (rows, n) and ``deltas_t`` (n, rows)
    hold the gradient of the batch loss with respect to a layer's pre-activations, in two
    slots (this layer's, the one below's). Per layer: the weight gradient from the
    feature-major inputs and the batch-major deltas
    (:func:`~kutta.agents.microkernel.transposed_weight_gradient`), the bias gradient
    (sums over ``deltas_t`` rows) and the deltas below in both layouts, masked by ReLU'
    (:func:`~kutta.agents.microkernel.masked_back_product`). A layer whose width is not a
    multiple of 4 (the output) takes its weight gradient from
    :func:`~kutta.agents.microkernel.accumulate_product` and a batch-major copy of its
    inputs (``acts``), which sums its rows as the tiles do not.
    """
    dtype = params.dtype
    layers = sizes.size - 1
    offsets = _layer_offsets(sizes)
    width = sizes.max()
    units = np.zeros(layers + 2, dtype=np.int64)  # units[l]: sum(sizes[:l])
    for layer in range(layers + 1):
        units[layer + 1] = units[layer] + sizes[layer]
    acts_t = np.empty(units[layers + 1] * batch_size, dtype=dtype)
    acts = np.empty(units[layers + 1] * batch_size, dtype=dtype)
    deltas = np.empty((2, width * batch_size), dtype=dtype)  # this layer's, the one below's
    deltas_t = np.empty((2, width * batch_size), dtype=dtype)
    back = np.empty(width * batch_size, dtype=dtype)
    grad = np.empty(params.size, dtype=dtype)
    typed = np.zeros(8, dtype=dtype)  # the step's Adam scalars in the arithmetic's dtype, 0
    typed[2] = beta1
    typed[3] = 1.0 - beta1
    typed[4] = beta2
    typed[5] = 1.0 - beta2
    typed[6] = eps
    zero = typed[7]
    epochs, count = order.shape
    n0, n_last = sizes[0], sizes[layers]
    loss = 0.0
    for epoch in range(epochs):
        loss_sum = 0.0
        batches = 0
        for begin in range(0, count, batch_size):
            rows = min(batch_size, count - begin)
            for i in range(rows):  # gather the mini-batch, feature-major
                sample = order[epoch, begin + i]
                for k in range(n0):
                    acts_t[k * rows + i] = inputs[sample, k]
            if sizes[1] % 4 != 0:  # and batch-major, for the first layer's weight gradient
                for i in range(rows):
                    sample = order[epoch, begin + i]
                    for k in range(n0):
                        acts[i * n0 + k] = inputs[sample, k]
            for layer in range(layers):  # forward
                n_in, n_out = sizes[layer], sizes[layer + 1]
                below_t = acts_t[units[layer] * rows : units[layer + 1] * rows]
                above_t = acts_t[units[layer + 1] * rows : units[layer + 2] * rows]
                _dense(
                    params,
                    offsets[layer],
                    below_t.reshape(n_in, rows),
                    above_t.reshape(n_out, rows),
                    layer < layers - 1,
                )
                if layer < layers - 1 and sizes[layer + 2] % 4 != 0:
                    above = acts[units[layer + 1] * rows :]  # batch-major, for the layer above
                    for o in range(n_out):
                        for i in range(rows):
                            above[i * n_out + o] = above_t[o * rows + i]
            output_t = acts_t[units[layers] * rows :]
            size = rows * n_last  # mean squared error and its gradient
            scale = 2.0 / size
            batch_loss = 0.0
            delta, delta_t = deltas[0], deltas_t[0]
            for i in range(rows):
                sample = order[epoch, begin + i]
                for o in range(n_last):
                    diff = output_t[o * rows + i] - targets[sample, o]
                    batch_loss += diff * diff
                    delta[i * n_last + o] = diff * scale
                    delta_t[o * rows + i] = delta[i * n_last + o]
            loss_sum += batch_loss / size
            batches += 1
            current = 0
            for layer in range(layers - 1, -1, -1):  # backward
                n_in, n_out = sizes[layer], sizes[layer + 1]
                w0 = offsets[layer]
                b0 = w0 + n_out * n_in
                gradient = deltas[current, : rows * n_out].reshape(rows, n_out)
                gradient_t = deltas_t[current, : n_out * rows].reshape(n_out, rows)
                weight_grad = grad[w0:b0].reshape(n_out, n_in)
                entering_t = acts_t[units[layer] * rows : units[layer + 1] * rows]
                entering_t = entering_t.reshape(n_in, rows)
                if n_out % 4 == 0:  # the same sums, from the feature-major inputs
                    transposed_weight_gradient(entering_t, gradient, weight_grad)
                else:
                    weight_grad[:] = 0
                    entering = acts[units[layer] * rows : units[layer + 1] * rows]
                    accumulate_product(gradient_t, entering.reshape(rows, n_in), weight_grad)
                for o in range(n_out):
                    total = zero
                    for i in range(rows):
                        total += gradient_t[o, i]
                    grad[b0 + o] = total
                if layer > 0:
                    below = 1 - current
                    masked_back_product(
                        params[w0:b0].reshape(n_out, n_in),
                        gradient_t,
                        gradient,
                        entering_t,
                        deltas_t[below, : n_in * rows].reshape(n_in, rows),
                        deltas[below, : rows * n_in].reshape(rows, n_in),
                        back[: rows * n_in].reshape(rows, n_in),
                    )
                    current = below
            step += 1  # Adam, as torch.optim.Adam
            typed[0] = lr / (1.0 - beta1**step)
            typed[1] = math.sqrt(1.0 - beta2**step)
            step_size, root_correction2 = typed[0], typed[1]
            b1, c1, b2, c2, epsilon = typed[2], typed[3], typed[4], typed[5], typed[6]
            for p in range(params.size):
                g = grad[p]
                m = b1 * first[p] + c1 * g
                v = b2 * second[p] + c2 * g * g
                first[p] = m
                second[p] = v
                params[p] -= step_size * m / (np.sqrt(v) / root_correction2 + epsilon)
        loss = loss_sum / batches
    return step, loss
