"""Checkpoints: named float arrays in ``.npz`` files plus JSON state, never pickled code.

A checkpoint is a directory:

==================  ==========================================================
file                content
==================  ==========================================================
``weights.npz``     ``actor.<name>`` and ``critic.<name>`` state-dict arrays (float64),
                    and ``best_actor.<name>`` / ``best_critic.<name>`` if kept
``optimizer.npz``   ``<network>.first_moment`` / ``.second_moment`` Adam moments
``buffer.npz``      the replay buffer (:meth:`ReplayBuffer.state_arrays`)
``rng.npz``         ``torch`` : torch's global RNG state as a uint8 array
``state.json``      iteration, numpy bit-generator state, Adam step counts, best reward,
                    metrics so far, and anything else the trainer records
==================  ==========================================================

Only ``weights.npz`` and ``state.json`` are required (a "best" or a pre-training
checkpoint has no buffer). Files load with ``numpy.load(allow_pickle=False)`` and
``json``. A checkpoint is written into a hidden temporary directory, each file atomically
(:mod:`kutta.fileio`), then renamed into place: a killed writer leaves no half checkpoint.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from kutta.agents.buffer import ReplayBuffer
from kutta.agents.fitting import AdamState
from kutta.agents.networks import StateDict
from kutta.errors import ParameterError
from kutta.fileio import load_npz, save_npz, write_json


@dataclass
class Checkpoint:
    """The content of a checkpoint directory.

    Attributes:
        networks: state dicts by role (``"actor"``, ``"critic"``, ``"best_actor"``, ...).
        optimizers: Adam states by network role.
        state: the JSON state.
        buffer: the replay buffer, if saved.
        torch_rng: torch's global RNG state (uint8 array), if saved.
    """

    networks: dict[str, StateDict]
    state: dict[str, Any]
    optimizers: dict[str, AdamState] = field(default_factory=dict)
    buffer: ReplayBuffer | None = None
    torch_rng: np.ndarray | None = None


def save_checkpoint(directory: str | os.PathLike[str], checkpoint: Checkpoint) -> Path:
    """Write ``checkpoint`` to ``directory`` (replacing it) and return the path."""
    target = Path(directory)
    staging = target.with_name(f".{target.name}.staging")
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    weights = {
        f"{role}.{key}": value
        for role, net in checkpoint.networks.items()
        for key, value in net.items()
    }
    save_npz(staging / "weights.npz", **weights)
    state = dict(checkpoint.state)
    if checkpoint.optimizers:
        moments: dict[str, np.ndarray] = {}
        for role, adam in checkpoint.optimizers.items():
            moments[f"{role}.first_moment"] = adam.first_moment
            moments[f"{role}.second_moment"] = adam.second_moment
        save_npz(staging / "optimizer.npz", **moments)
        state["adam_steps"] = {role: adam.step for role, adam in checkpoint.optimizers.items()}
    if checkpoint.buffer is not None:
        save_npz(staging / "buffer.npz", **checkpoint.buffer.state_arrays())
    if checkpoint.torch_rng is not None:
        save_npz(staging / "rng.npz", torch=checkpoint.torch_rng)
    write_json(staging / "state.json", state)
    old = target.with_name(f".{target.name}.old")
    shutil.rmtree(old, ignore_errors=True)
    if target.exists():
        os.replace(target, old)
    os.replace(staging, target)
    shutil.rmtree(old, ignore_errors=True)
    return target


def load_checkpoint(directory: str | os.PathLike[str]) -> Checkpoint:
    """Read a checkpoint directory written by :func:`save_checkpoint`."""
    source = Path(directory)
    for required in ("weights.npz", "state.json"):
        if not (source / required).is_file():
            raise ParameterError(f"{source} is not a kutta checkpoint: it has no {required}")
    try:
        state = json.loads((source / "state.json").read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise ParameterError(f"{source / 'state.json'}: not valid JSON ({error})") from None
    networks: dict[str, StateDict] = {}
    for key, value in load_npz(source / "weights.npz").items():
        role, _, name = key.partition(".")
        networks.setdefault(role, {})[name] = value
    optimizers: dict[str, AdamState] = {}
    if (source / "optimizer.npz").is_file():
        moments = load_npz(source / "optimizer.npz")
        for role, step in state.get("adam_steps", {}).items():
            optimizers[role] = AdamState(
                moments[f"{role}.first_moment"], moments[f"{role}.second_moment"], int(step)
            )
    buffer = None
    if (source / "buffer.npz").is_file():
        buffer = ReplayBuffer.from_state_arrays(load_npz(source / "buffer.npz"))
    torch_rng = load_npz(source / "rng.npz")["torch"] if (source / "rng.npz").is_file() else None
    return Checkpoint(networks, state, optimizers, buffer, torch_rng)


def torch_rng_state() -> np.ndarray:
    """torch's global CPU RNG state as a uint8 array (to store in ``rng.npz``)."""
    return torch.get_rng_state().numpy().copy()


def restore_torch_rng(state: np.ndarray) -> None:
    """Restore torch's global CPU RNG state saved by :func:`torch_rng_state`."""
    torch.set_rng_state(torch.from_numpy(np.asarray(state, dtype=np.uint8).copy()))


def remove_checkpoint(directory: str | os.PathLike[str]) -> None:
    """Delete a checkpoint directory (missing is fine)."""
    with contextlib.suppress(FileNotFoundError):
        shutil.rmtree(directory)
