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
(:mod:`kutta.fileio`); the checkpoint's name is a relative symbolic link to that directory,
switched in one rename (:func:`save_checkpoint`): a killed writer leaves no half checkpoint
and no moment without one. Loading names the file and what is wrong with it.
"""

from __future__ import annotations

import contextlib
import glob
import os
import secrets
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from kutta.agents.buffer import ReplayBuffer
from kutta.agents.fitting import AdamState
from kutta.agents.networks import StateDict
from kutta.envs.task import OBSERVATION_FIELDS
from kutta.errors import ParameterError
from kutta.fileio import load_npz, read_json_object, save_npz, save_npz_stored, write_json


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
    """Write ``checkpoint`` to ``directory`` (replacing it in one rename) and return the path.

    The files go into a new hidden directory ``.<name>.<token>`` beside ``directory``;
    ``directory`` itself is a relative symbolic link to it, switched by one atomic
    rename, so a reader (or a kill) at any moment sees the old checkpoint or the new one,
    never none. The parent directory is fsynced after the switch.
    """
    target = Path(directory)
    target.parent.mkdir(parents=True, exist_ok=True)
    content = target.with_name(f".{target.name}.{secrets.token_hex(6)}")
    content.mkdir()
    weights = {
        f"{role}.{key}": value
        for role, net in checkpoint.networks.items()
        for key, value in net.items()
    }
    save_npz(content / "weights.npz", **weights)
    state = dict(checkpoint.state)
    if checkpoint.optimizers:
        moments: dict[str, np.ndarray] = {}
        for role, adam in checkpoint.optimizers.items():
            moments[f"{role}.first_moment"] = adam.first_moment
            moments[f"{role}.second_moment"] = adam.second_moment
        save_npz(content / "optimizer.npz", **moments)
        state["adam_steps"] = {role: adam.step for role, adam in checkpoint.optimizers.items()}
    if checkpoint.buffer is not None:
        save_npz_stored(content / "buffer.npz", **checkpoint.buffer.state_arrays())
    if checkpoint.torch_rng is not None:
        save_npz(content / "rng.npz", torch=checkpoint.torch_rng)
    write_json(content / "state.json", state)
    previous = target.resolve() if target.is_symlink() else None
    if target.exists() and not target.is_symlink():  # a checkpoint of an earlier layout
        os.replace(target, target.with_name(f".{target.name}.{secrets.token_hex(6)}.old"))
    link = target.with_name(f".{target.name}.link")
    with contextlib.suppress(FileNotFoundError):
        link.unlink()
    link.symlink_to(content.name)
    os.replace(link, target)  # the switch: one rename
    _fsync_directory(target.parent)
    for stale in target.parent.glob(f".{glob.escape(target.name)}.*"):
        if stale.resolve() != content.resolve() and stale != link:
            _remove_tree(stale)
    if previous is not None and previous != content.resolve():
        _remove_tree(previous)
    return target


def _fsync_directory(directory: Path) -> None:
    """Flush a directory's entries (the renames in it) to disk."""
    descriptor = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def _remove_tree(path: Path) -> None:
    if path.is_symlink() or path.is_file():
        path.unlink(missing_ok=True)
    else:
        shutil.rmtree(path, ignore_errors=True)


def load_checkpoint(directory: str | os.PathLike[str]) -> Checkpoint:
    """Read a checkpoint directory written by :func:`save_checkpoint`.

    Raises:
        ParameterError: naming the file, if the checkpoint is incomplete, a file is
            damaged, or an array does not fit kutta's networks or buffer.
    """
    source = Path(directory)
    for required in ("weights.npz", "state.json"):
        if not (source / required).is_file():
            raise ParameterError(f"{source} is not a kutta checkpoint: it has no {required}")
    state = read_json_object(source / "state.json", "checkpoint state")
    networks: dict[str, StateDict] = {}
    for key, value in load_npz(source / "weights.npz").items():
        role, _, name = key.partition(".")
        networks.setdefault(role, {})[name] = value
    inputs = len(recorded_observation(state, source / "state.json"))
    _check_networks(source / "weights.npz", networks, inputs)
    optimizers: dict[str, AdamState] = {}
    if (source / "optimizer.npz").is_file():
        moments = load_npz(source / "optimizer.npz")
        try:
            for role, step in state.get("adam_steps", {}).items():
                optimizers[role] = AdamState(
                    _vector(moments[f"{role}.first_moment"]),
                    _vector(moments[f"{role}.second_moment"]),
                    int(step),
                )
        except (KeyError, TypeError, ValueError) as error:
            raise ParameterError(f"{source / 'optimizer.npz'} does not fit: {error}") from None
    buffer = None
    if (source / "buffer.npz").is_file():
        try:
            buffer = ReplayBuffer.from_state_arrays(load_npz(source / "buffer.npz"))
        except (TypeError, ValueError, IndexError) as error:
            raise ParameterError(f"{source / 'buffer.npz'} does not fit: {error}") from None
        if buffer.state_size != inputs:
            raise ParameterError(
                f"{source / 'buffer.npz'} does not fit: its states hold {buffer.state_size} "
                f"numbers, the checkpoint's observation {inputs}"
            )
    torch_rng = (
        load_npz(source / "rng.npz").get("torch") if (source / "rng.npz").is_file() else None
    )
    return Checkpoint(networks, state, optimizers, buffer, torch_rng)


def _vector(array: np.ndarray) -> np.ndarray:
    if array.ndim != 1 or not np.issubdtype(array.dtype, np.floating):
        raise ValueError(f"Adam moments must be 1-d float arrays, got {array.dtype} {array.shape}")
    return np.asarray(array, dtype=np.float64)


def recorded_observation(state: dict[str, Any], source: str | os.PathLike[str]) -> tuple[str, ...]:
    """The observation layout a checkpoint's ``state.json`` records in its ``policy`` entry:
    the names its networks read, in order (the paper's four for a checkpoint that records
    none). :func:`~kutta.agents.policy_record.read_policy_record` checks the names.

    Raises:
        ParameterError: naming ``source``, if the entry is not a non-empty list.
    """
    entry = state.get("policy")
    observation = entry.get("observation") if isinstance(entry, dict) else None
    if observation is None:
        return OBSERVATION_FIELDS
    if not isinstance(observation, list) or not observation:
        raise ParameterError(
            f"{source}: the policy's observation must be a non-empty list of names, "
            f"got {observation!r}"
        )
    return tuple(str(name) for name in observation)


def _check_networks(path: Path, networks: dict[str, StateDict], inputs: int) -> None:
    """ParameterError naming ``path`` unless each network's arrays fit kutta's Actor/Critic
    of ``inputs`` state inputs (the recorded observation's size)."""
    from kutta.agents.networks import Actor, Critic

    expected = {"actor": Actor(inputs).numpy_state(), "critic": Critic(inputs).numpy_state()}
    for role, state in networks.items():
        shapes = expected.get(role.removeprefix("best_").removeprefix("target_"))
        if shapes is None:
            raise ParameterError(f"{path} holds an unknown network {role!r}")
        if set(state) != set(shapes):
            raise ParameterError(
                f"{path}: network {role!r} must hold {sorted(shapes)}, got {sorted(state)}"
            )
        for key, value in state.items():
            if value.shape != shapes[key].shape or not np.issubdtype(value.dtype, np.floating):
                raise ParameterError(
                    f"{path}: {role}.{key} must be a float array of shape "
                    f"{shapes[key].shape}, got {value.dtype} {value.shape}"
                )
            if not np.all(np.isfinite(value)):
                raise ParameterError(f"{path}: {role}.{key} holds non-finite values")


def torch_rng_state() -> np.ndarray:
    """torch's global CPU RNG state as a uint8 array (to store in ``rng.npz``)."""
    return torch.get_rng_state().numpy().copy()


def restore_torch_rng(state: np.ndarray) -> None:
    """Restore torch's global CPU RNG state saved by :func:`torch_rng_state`."""
    torch.set_rng_state(torch.from_numpy(np.asarray(state, dtype=np.uint8).copy()))


def remove_checkpoint(directory: str | os.PathLike[str]) -> None:
    """Delete a checkpoint: its link and the directory it points to (missing is fine)."""
    path = Path(directory)
    if path.is_symlink():
        content = path.resolve()
        path.unlink()
        _remove_tree(content)
    elif path.exists():
        _remove_tree(path)
