"""The actor and critic networks of the paper's DPG (section "Deterministic policy gradient").

Both are dense networks of 5 hidden layers of 40 ReLU units and one linear output:

* the actor maps the state ``s = (u, omega, theta_e, u_t)`` (deviations 5: four
  inputs, not the three of the text) to its raw output ``a``, attenuated to the torque
  ``tau = tau_m tanh(a / tau_m)`` with ``tau_m = 4``; the environment's action in [-1, 1]
  is ``tau / tau_m = tanh(a / tau_m)`` (deviations 6);
* the critic maps ``(s, a)``, five inputs, to ``Q(s, a)``. Its action input is the actor's
  raw output ``a`` (the units of eq. 16's ``mu + alpha dQ/da``), not the env action, and
  comes last.

The state is the task's observation: the paper's four components by default
(:data:`STATE_SIZE`), or any layout of ``TaskConfig.observations`` (n components: the
actor has n inputs, the critic n + 1; :func:`state_size`).

The canonical networks are float64 ``torch.nn.Module`` objects; what the replay buffer,
the rollout layer and checkpoints exchange is their state dict of named numpy arrays
(``layers.0.weight`` (40, n), ``layers.0.bias`` (40,), ..., ``layers.10.weight`` (1, 40)).
A module's parameters are views of one float64 vector in that order, so that the fits read
and write them as one copy (:meth:`MultiLayerPerceptron.flat_parameters`).
Weights start Glorot-uniform and biases zero (the Keras ``Dense`` default the paper used).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numba
import numpy as np
import torch
from torch import nn

from kutta import checks
from kutta.envs.task import DEFAULT_TASK
from kutta.errors import ParameterError

#: Size of the paper's state ``(u, omega, theta_e, u_t)``, the default observation.
STATE_SIZE = 4
#: Size of the action (the raw actor output ``a``).
ACTION_SIZE = 1
#: Hidden layers and units per hidden layer (the paper's 5 x 40 ReLU).
HIDDEN_LAYERS = 5
HIDDEN_WIDTH = 40
#: ``tau_m``, the torque bound of the attenuation (paper: 4).
TORQUE_LIMIT = DEFAULT_TASK.torque_limit

StateDict = dict[str, np.ndarray]


def layer_sizes(input_size: int) -> tuple[int, ...]:
    """``(input, 40, 40, 40, 40, 40, 1)``: the widths of the paper's networks."""
    return (input_size, *([HIDDEN_WIDTH] * HIDDEN_LAYERS), 1)


def state_size(observations: tuple[str, ...]) -> int:
    """The actor's input count for an observation of the components ``observations``."""
    return len(observations)


class MultiLayerPerceptron(nn.Module):
    """Dense ReLU network of float64 layers ``layers.0, layers.2, ...`` (ReLU in between)."""

    def __init__(self, sizes: tuple[int, ...]) -> None:
        super().__init__()
        if len(sizes) < 2:
            raise ParameterError(f"sizes must hold at least two widths, got {sizes!r}")
        self.sizes = tuple(checks.positive_int("layer width", s) for s in sizes)
        modules: list[nn.Module] = []
        for index, (fan_in, fan_out) in enumerate(itertools.pairwise(sizes)):
            modules.append(nn.Linear(fan_in, fan_out, dtype=torch.float64))
            if index < len(sizes) - 2:
                modules.append(nn.ReLU())
        self.layers = nn.Sequential(*modules)
        self._share_flat_buffer()

    def _share_flat_buffer(self) -> None:
        """Make every parameter a view of one float64 vector, ``self._flat`` (P,).

        The values stay; :meth:`flat_parameters` and :meth:`set_flat_parameters` then copy
        that vector (microseconds) instead of gathering and scattering the tensors through
        torch (hundreds of microseconds, paid by every DPG update).
        """
        parameters = [p for m in self._linears() for p in m._parameters.values() if p is not None]
        flat = np.concatenate([p.detach().numpy().ravel() for p in parameters])
        shared = torch.from_numpy(flat)
        start = 0
        for module in self._linears():
            for name, parameter in list(module._parameters.items()):
                if parameter is None:
                    continue
                size = parameter.numel()
                view = shared[start : start + size].view(parameter.shape)
                setattr(module, name, nn.Parameter(view, requires_grad=parameter.requires_grad))
                start += size
        self._flat = flat
        base = flat.ctypes.data
        #: Where each parameter starts, in bytes from the start of ``self._flat``.
        self._offsets = [pointer - base for pointer in self._parameter_pointers()]

    def _linears(self) -> list[nn.Linear]:
        return [m for m in self.layers if isinstance(m, nn.Linear)]

    def _parameter_pointers(self) -> list[int]:
        return [
            p.data_ptr() for m in self._linears() for p in m._parameters.values() if p is not None
        ]

    def _shares_flat(self) -> bool:
        """Whether the parameters are still views of ``self._flat`` (a deep copy, an
        unpickled copy or an assigned ``nn.Parameter`` breaks that; the slow paths then stay
        correct). Two live allocations cannot overlap, so matching addresses are shared."""
        base = self._flat.ctypes.data
        return [pointer - base for pointer in self._parameter_pointers()] == self._offsets

    def forward(self, inputs: torch.Tensor) -> torch.Tensor:
        """(N, sizes[0]) float64 -> (N, sizes[-1]) float64."""
        return self.layers(inputs)  # type: ignore[no-any-return]

    def initialise(self, rng: np.random.Generator) -> None:
        """Glorot-uniform weights, zero biases, drawn from ``rng`` (layer by layer)."""
        with torch.no_grad():
            for module in self.layers:
                if isinstance(module, nn.Linear):
                    fan_out, fan_in = module.weight.shape
                    limit = math.sqrt(6.0 / (fan_in + fan_out))
                    values = rng.uniform(-limit, limit, size=(fan_out, fan_in))
                    module.weight.copy_(torch.from_numpy(values))
                    module.bias.zero_()

    def flat_parameters(self) -> np.ndarray:
        """A copy of all parameters as one float64 vector, in ``parameters()`` order."""
        if self._shares_flat():
            return self._flat.copy()
        return torch.nn.utils.parameters_to_vector(self.parameters()).detach().numpy().copy()

    def set_flat_parameters(self, flat: np.ndarray) -> None:
        """Overwrite all parameters from a vector laid out as :meth:`flat_parameters`."""
        if self._shares_flat():
            if np.shape(flat) != self._flat.shape:
                raise ParameterError(
                    f"flat parameters must be {self._flat.shape}, got {np.shape(flat)}"
                )
            self._flat[:] = flat
            return
        vector = torch.from_numpy(np.ascontiguousarray(flat, dtype=np.float64))
        with torch.no_grad():
            torch.nn.utils.vector_to_parameters(vector, self.parameters())

    def numpy_state(self) -> StateDict:
        """The state dict as named float64 numpy arrays (copies)."""
        return {key: value.detach().numpy().copy() for key, value in self.state_dict().items()}

    def load_numpy_state(self, state: StateDict) -> None:
        """Load a state dict of named numpy arrays; names and shapes must match exactly."""
        own = self.state_dict()
        if set(state) != set(own):
            raise ParameterError(
                f"network weights must hold exactly {sorted(own)}, got {sorted(state)}"
            )
        for key, value in state.items():
            if tuple(value.shape) != tuple(own[key].shape):
                raise ParameterError(
                    f"network weight {key!r} must have shape {tuple(own[key].shape)}, "
                    f"got {tuple(value.shape)}"
                )
        self.load_state_dict(
            {k: torch.from_numpy(np.asarray(v, np.float64)) for k, v in state.items()}
        )


class Actor(MultiLayerPerceptron):
    """``mu(s)``: (N, n) states -> (N, 1) raw outputs ``a`` (actor-output units).

    ``inputs``: n, the observation's size (the paper's 4 by default).
    """

    def __init__(self, inputs: int = STATE_SIZE) -> None:
        super().__init__(layer_sizes(checks.positive_int("actor inputs", inputs)))
        #: n, the size of the state it reads.
        self.state_size = int(inputs)


class Critic(MultiLayerPerceptron):
    """``Q(s, a)``: (N, n) states and (N, 1) raw actions -> (N, 1) values.

    ``state_size``: n, the observation's size (the paper's 4 by default); the critic's
    input is ``(s, a)``, n + 1 numbers, the action last.
    """

    def __init__(self, state_size: int = STATE_SIZE) -> None:
        size = checks.positive_int("critic state size", state_size)
        super().__init__(layer_sizes(size + ACTION_SIZE))
        #: n, the size of the state it reads beside the action.
        self.state_size = size

    def value(self, states: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """Q of (N, n) states and (N, 1) raw actions, (N, 1) float64."""
        return self.forward(torch.cat([states, actions], dim=1))


@numba.njit(cache=True)
def _tanh_into(values: np.ndarray, out: np.ndarray) -> None:
    for i in range(values.size):
        out[i] = math.tanh(values[i])


def libm_tanh(values: np.ndarray) -> np.ndarray:
    """tanh of float64 ``values`` (any shape) by the C library's ``tanh``, element by element.

    The one tanh of the attenuation: the compiled sleigh loop calls the same ``math.tanh``
    per step, so its actions equal these bit for bit (numpy's own ``np.tanh`` runs a SIMD
    approximation that rounds differently, and calling it back from compiled code costs
    more than the rest of a step).
    """
    array = np.asarray(values, dtype=np.float64)
    flat = np.ascontiguousarray(array).reshape(-1)
    out = np.empty_like(flat)
    _tanh_into(flat, out)
    return out.reshape(array.shape)


def attenuate(raw: np.ndarray, torque_limit: float = TORQUE_LIMIT) -> np.ndarray:
    """Torque ``tau_m tanh(a / tau_m)`` of raw actor outputs ``a`` (any shape, float64)."""
    return torque_limit * libm_tanh(np.asarray(raw, dtype=np.float64) / torque_limit)


def raw_to_env_action(raw: np.ndarray, torque_limit: float = TORQUE_LIMIT) -> np.ndarray:
    """The environment's action ``tanh(a / tau_m)`` in [-1, 1] (deviations 6)."""
    return libm_tanh(np.asarray(raw, dtype=np.float64) / torque_limit)


def torque_to_raw(torque: np.ndarray, torque_limit: float = TORQUE_LIMIT) -> np.ndarray:
    """Inverse of :func:`attenuate`: the raw output ``tau_m artanh(tau / tau_m)``.

    Raises ParameterError if a torque is not strictly inside ``(-tau_m, tau_m)``.
    """
    values = np.asarray(torque, dtype=np.float64)
    if not np.all(np.abs(values) < torque_limit):
        raise ParameterError(
            f"torques must lie strictly inside (-{torque_limit}, {torque_limit}) to invert "
            f"the attenuation, got max |tau| = {float(np.max(np.abs(values)))!r}"
        )
    return torque_limit * np.arctanh(values / torque_limit)


@dataclass(frozen=True)
class FlatNetwork:
    """A network as one float64 parameter vector (``parameters()`` order) and its widths."""

    parameters: np.ndarray
    sizes: np.ndarray


def flatten(state: StateDict) -> FlatNetwork:
    """The :class:`FlatNetwork` of a numpy state dict (``layers.<i>.weight`` / ``.bias``)."""
    indices = sorted(int(key.split(".")[1]) for key in state if key.endswith(".weight"))
    weights = [np.asarray(state[f"layers.{i}.weight"], dtype=np.float64) for i in indices]
    pieces = [
        p
        for i, w in zip(indices, weights, strict=True)
        for p in (w.ravel(), np.asarray(state[f"layers.{i}.bias"], np.float64))
    ]
    sizes = np.array([weights[0].shape[1], *(w.shape[0] for w in weights)], dtype=np.int64)
    return FlatNetwork(np.ascontiguousarray(np.concatenate(pieces)), sizes)


def numpy_forward(state: StateDict | FlatNetwork, inputs: np.ndarray) -> np.ndarray:
    """Forward pass of a network given as its numpy state dict (or :func:`flatten` of it).

    Args:
        state: named arrays as :meth:`MultiLayerPerceptron.numpy_state` returns them, or
            their :func:`flatten` (faster in a loop).
        inputs: (N, input size) float64.

    Returns:
        (N, output size) float64, the same numbers as the torch module (to round-off);
        row i depends on ``inputs[i]`` alone, bit for bit, whatever N is (so a trajectory
        does not depend on which episodes share its batch).
    """
    flat = flatten(state) if isinstance(state, dict) else state
    rows = np.ascontiguousarray(inputs, dtype=np.float64)
    result: np.ndarray = _forward_kernel(flat.parameters, flat.sizes, rows)
    return result


@numba.njit(cache=True, fastmath=True)
def forward_row(
    params: np.ndarray,
    sizes: np.ndarray,
    inputs: np.ndarray,
    current: np.ndarray,
    following: np.ndarray,
    out: np.ndarray,
) -> None:
    """One row of the forward pass of the ReLU MLP laid out as in :func:`flatten` (compiled).

    The one definition of the forward arithmetic: :func:`numpy_forward` and the compiled
    rollout loop (:mod:`kutta.agents.rollout`) both call it, so their actions agree bit for
    bit.

    Args:
        params: (P,) float64 parameters (:attr:`FlatNetwork.parameters`).
        sizes: (L + 1,) int64 layer widths (:attr:`FlatNetwork.sizes`).
        inputs: (sizes[0],) float64 input row.
        current, following: (max(sizes),) float64 scratch, overwritten.
        out: (sizes[-1],) float64, receives the outputs.
    """
    layers = sizes.size - 1
    for k in range(sizes[0]):
        current[k] = inputs[k]
    offset = 0
    for layer in range(layers):
        n_in, n_out = sizes[layer], sizes[layer + 1]
        bias = offset + n_out * n_in
        for o in range(n_out):
            # A slice, so the loads index from 0 (no wraparound checks) and vectorise.
            weights = params[offset + o * n_in : offset + (o + 1) * n_in]
            total = params[bias + o]
            for k in range(n_in):
                total += weights[k] * current[k]
            following[o] = total if layer == layers - 1 or total > 0.0 else 0.0
        offset = bias + n_out
        current, following = following, current
    for o in range(sizes[layers]):
        out[o] = current[o]


@numba.njit(cache=True)
def _forward_kernel(params: np.ndarray, sizes: np.ndarray, inputs: np.ndarray) -> np.ndarray:
    """Row-by-row forward pass (:func:`forward_row`) of (N, sizes[0]) float64 inputs.

    Every row runs the same compiled function, so its rounding does not depend on the others.
    """
    width = sizes.max()
    out = np.empty((inputs.shape[0], sizes[sizes.size - 1]))
    current = np.empty(width)
    following = np.empty(width)
    for row in range(inputs.shape[0]):
        forward_row(params, sizes, inputs[row], current, following, out[row])
    return out
