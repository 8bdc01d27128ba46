"""An SB3 actor as kutta weights, saved without pickles, loaded as a :class:`kutta.Policy`.

SB3's TD3 actor is ``tanh(W_L relu(... relu(W_1 s + b_1) ...) + b_L)`` and SAC's
deterministic action is the ``tanh`` of its mean head on the same ReLU trunk: both give the
environment's action ``tanh(z)`` in [-1, 1], and the environment applies the torque
``tau_m tanh(z)``. kutta's actor gives the raw output ``a`` and the action
``tanh(a / tau_m)`` (deviations 6). Scaling the last layer by ``tau_m`` (``a = tau_m z``)
makes the SB3 actor a kutta actor with the same actions, bit for bit up to SB3's float32
arithmetic: with the paper's 5 x 40 ReLU trunk it is stored as an ordinary kutta checkpoint
(``weights.npz`` ``actor.layers.*``, ``state.json`` with the ``policy`` entry), so
``Policy.load``, ``kutta evaluate``, ``kutta track`` and ``kutta export`` take it like any
kutta policy.

Beside it, ``sb3.npz`` holds every parameter of the SB3 policy (actor, critics, their
targets; SAC's entropy coefficient), as float32 arrays, for fine-tuning; ``state.json``'s
``baseline`` entry records the algorithm and the run's resolved configuration. Nothing is
pickled: SB3's own ``.zip`` (which pickles objects) is never written.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from kutta.agents.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from kutta.agents.networks import (
    STATE_SIZE,
    StateDict,
    attenuate,
    flatten,
    layer_sizes,
    numpy_forward,
)
from kutta.agents.policy_record import PolicyRecord, environment_from_dict, policy_record
from kutta.envs.spec import EnvironmentSpec
from kutta.errors import ParameterError
from kutta.fileio import load_npz, read_json_object, save_npz
from kutta.policy import Policy

#: The file of the full SB3 policy inside a baseline checkpoint.
SB3_FILE = "sb3.npz"
#: Key prefix of the SB3 policy's state dict in :data:`SB3_FILE`.
POLICY_PREFIX = "policy."
#: Key of SAC's log entropy coefficient in :data:`SB3_FILE` (absent for TD3, fixed ent_coef).
ENTROPY_KEY = "log_ent_coef"


def actor_layers(model: Any) -> list[tuple[np.ndarray, np.ndarray]]:
    """The (weight (out, in), bias (out,)) float32 arrays of an SB3 TD3/SAC actor, in order.

    Raises:
        ParameterError: if the actor is not a plain ReLU MLP on the raw observation (a
            features extractor with parameters, gSDE, another activation).
    """
    from torch import nn

    actor = model.actor
    if not issubclass(actor.activation_fn, nn.ReLU):
        raise ParameterError(
            f"the SB3 actor's activation must be ReLU (kutta's actor), got {actor.activation_fn}"
        )
    if any(True for _ in actor.features_extractor.parameters()):
        raise ParameterError("the SB3 actor's features extractor has parameters: not kutta's MLP")
    if hasattr(actor, "latent_pi"):  # SAC: ReLU trunk, then the linear mean head
        if getattr(actor, "use_sde", False) or not isinstance(actor.mu, nn.Linear):
            raise ParameterError("a SAC actor with gSDE or a clipped mean is not a kutta MLP")
        linears = [m for m in actor.latent_pi if isinstance(m, nn.Linear)] + [actor.mu]
    else:  # TD3: Linear, ReLU, ..., Linear, Tanh
        linears = [m for m in actor.mu if isinstance(m, nn.Linear)]
    return [
        (
            module.weight.detach().cpu().numpy().copy(),
            module.bias.detach().cpu().numpy().copy(),
        )
        for module in linears
    ]


def kutta_actor(layers: list[tuple[np.ndarray, np.ndarray]], torque_limit: float) -> StateDict:
    """kutta's float64 actor state dict (``layers.0.weight``, ...) of SB3 actor layers.

    The last layer is scaled by ``torque_limit`` so that ``tanh(a / tau_m)`` is SB3's
    ``tanh(z)``.
    """
    state: StateDict = {}
    last = len(layers) - 1
    for index, (weight, bias) in enumerate(layers):
        scale = torque_limit if index == last else 1.0
        state[f"layers.{2 * index}.weight"] = np.asarray(weight, np.float64) * scale
        state[f"layers.{2 * index}.bias"] = np.asarray(bias, np.float64) * scale
    return state


def is_paper_actor(state: StateDict) -> bool:
    """True if the actor has the paper's sizes (4, 40 x 5, 1): a kutta checkpoint holds it."""
    return tuple(int(s) for s in flatten(state).sizes) == layer_sizes(STATE_SIZE)


def sb3_arrays(model: Any) -> dict[str, np.ndarray]:
    """Every parameter of the SB3 policy (and SAC's log entropy coefficient) as arrays."""
    arrays = {
        f"{POLICY_PREFIX}{key}": value.detach().cpu().numpy().copy()
        for key, value in model.policy.state_dict().items()
    }
    log_ent_coef = getattr(model, "log_ent_coef", None)
    if log_ent_coef is not None:
        arrays[ENTROPY_KEY] = log_ent_coef.detach().cpu().numpy().copy()
    return arrays


def load_sb3_arrays(model: Any, arrays: dict[str, np.ndarray], source: str) -> None:
    """Load :func:`sb3_arrays` into ``model`` (same algorithm and sizes), in place."""
    import torch

    state = {
        key.removeprefix(POLICY_PREFIX): torch.from_numpy(value)
        for key, value in arrays.items()
        if key.startswith(POLICY_PREFIX)
    }
    own = model.policy.state_dict()
    if set(state) != set(own):
        missing, extra = sorted(set(own) - set(state)), sorted(set(state) - set(own))
        raise ParameterError(
            f"{source} does not fit this SB3 policy: missing {missing}, unexpected {extra}"
        )
    for key, value in state.items():
        if tuple(value.shape) != tuple(own[key].shape):
            raise ParameterError(
                f"{source}: {key} has shape {tuple(value.shape)}, the policy's is "
                f"{tuple(own[key].shape)}"
            )
    model.policy.load_state_dict(state)
    log_ent_coef = getattr(model, "log_ent_coef", None)
    if log_ent_coef is not None and ENTROPY_KEY in arrays:
        with torch.no_grad():
            log_ent_coef.copy_(torch.from_numpy(arrays[ENTROPY_KEY]))


def save_baseline(
    directory: str | os.PathLike[str],
    model: Any,
    spec: EnvironmentSpec,
    baseline: dict[str, Any],
) -> Path:
    """Write the baseline checkpoint ``directory`` (module description) and return it.

    ``baseline`` is the JSON entry that records the algorithm, configuration and budget.
    The checkpoint is switched in one rename (:func:`~kutta.agents.checkpoint.save_checkpoint`);
    ``sb3.npz`` is written (atomically) into it right after.
    """
    actor = kutta_actor(actor_layers(model), spec.torque_limit)
    networks = {"actor": actor} if is_paper_actor(actor) else {}
    state = {"policy": policy_record(spec), "baseline": baseline}
    if not networks:  # other sizes: the actor lives in sb3.npz only (load_policy reads it)
        state["policy"] = {**state["policy"], "layer_sizes": [int(s) for s in flatten(actor).sizes]}
    target = save_checkpoint(directory, Checkpoint(networks, state))
    save_npz(target.resolve() / SB3_FILE, **sb3_arrays(model))
    return target


def read_baseline(directory: str | os.PathLike[str]) -> tuple[dict[str, Any], dict[str, Any]]:
    """(state.json, sb3.npz arrays) of a baseline checkpoint; ParameterError naming it."""
    source = Path(directory)
    state_file = source / "state.json"
    if not state_file.is_file():
        raise ParameterError(f"{source} is not a checkpoint directory: it has no state.json")
    state = read_json_object(state_file, "checkpoint state")
    if not isinstance(state.get("baseline"), dict):
        raise ParameterError(
            f"{source} is not an SB3 baseline checkpoint (its state.json has no baseline "
            "entry; kutta train's checkpoints are continued with kutta train transfer)"
        )
    if not (source / SB3_FILE).is_file():
        raise ParameterError(f"{source} is incomplete: it has no {SB3_FILE}")
    return state, load_npz(source / SB3_FILE)


def load_policy(directory: str | os.PathLike[str]) -> Policy:
    """The :class:`kutta.Policy` of a baseline checkpoint (any hidden sizes).

    A checkpoint with the paper's sizes is an ordinary kutta checkpoint
    (``Policy.load``); another one runs the actor from ``sb3.npz`` in float64.
    """
    source = Path(directory)
    state, arrays = read_baseline(source)
    if (source / "weights.npz").is_file() and load_checkpoint(source).networks.get("actor"):
        return Policy.load(source)
    entry = state.get("policy", {})
    environment = environment_from_dict(entry.get("environment"), str(source / "state.json"))
    actor = kutta_actor(_actor_arrays(arrays, state, str(source)), environment.torque_limit)
    flat = flatten(actor)
    limit = environment.torque_limit

    def torque(rows: np.ndarray) -> np.ndarray:
        return attenuate(numpy_forward(flat, rows), limit)

    record = PolicyRecord(environment.torque_limit, environment.dt, environment)
    return Policy(torque, record, str(source))


def _layer_names(arrays: dict[str, Any], prefix: str, group: str) -> list[str]:
    """``group.0``, ``group.2``, ...: the linear layers of ``prefix + group`` in
    ``arrays``, by their index in the torch ``Sequential``."""
    names = {
        key[len(prefix) : -len(".weight")]
        for key in arrays
        if key.startswith(f"{prefix}{group}.") and key.endswith(".weight")
    }
    return sorted(names, key=lambda name: int(name.split(".")[1]))


def _actor_arrays(
    arrays: dict[str, Any], state: dict[str, Any], source: str
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The actor's (weight, bias) pairs from ``sb3.npz`` (TD3: actor.mu.*, SAC: latent_pi +
    mu)."""
    algorithm = state["baseline"].get("algorithm")
    prefix = POLICY_PREFIX + "actor."
    if algorithm == "td3":
        names = _layer_names(arrays, prefix, "mu")
    elif algorithm == "sac":
        names = [*_layer_names(arrays, prefix, "latent_pi"), "mu"]
    else:
        raise ParameterError(f"{source}: unknown baseline algorithm {algorithm!r}")
    try:
        return [
            (np.asarray(arrays[f"{prefix}{n}.weight"]), np.asarray(arrays[f"{prefix}{n}.bias"]))
            for n in names
            if f"{prefix}{n}.weight" in arrays
        ]
    except KeyError as error:
        raise ParameterError(f"{source}: {SB3_FILE} lacks {error}") from None
