"""A trained policy as one object: load it, feed it observations, read torques.

>>> policy = Policy.load("policies/quick-low-speed")  # doctest: +SKIP
>>> policy.torque([1.0, 0.0, 0.1, 1.0])  # doctest: +SKIP
array([0.81...])

:meth:`Policy.load` takes a checkpoint directory (``RUN/checkpoints/best``) or a file that
``kutta export`` wrote (``.onnx``, run with onnxruntime; ``.pt``, TorchScript). The
observation is the training environment's (:mod:`kutta.envs.task`), as the policy records
it (:attr:`Policy.observation_fields`): by default ``(u, omega, theta_e, u_t)`` in BL/s,
rad/s, rad, BL/s, shape (4,) or (B, 4); with extras, e.g. ``(u, omega, theta_e, u_t, v)``,
shape (5,) or (B, 5). The action is ``tanh(a / tau_m)`` in [-1, 1] (what
``kutta/Sleigh-v0`` and ``kutta/Swimmer-v0`` take) and the torque ``tau_m`` times it.

A checkpoint's policy runs the float64 forward pass of the rollouts
(:func:`kutta.agents.networks.numpy_forward`), so its actions are the training's bit for
bit; an exported file runs in float32 and agrees to about 1e-6 tau_m (``docs/robot.md``).
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from kutta.agents.checkpoint import load_checkpoint
from kutta.agents.networks import (
    StateDict,
    attenuate,
    flatten,
    layer_sizes,
    numpy_forward,
    raw_to_env_action,
    state_size,
)
from kutta.agents.policy_record import (
    PolicyRecord,
    read_policy_record,
    record_of,
    units_of,
)
from kutta.envs.spec import EnvironmentSpec
from kutta.envs.task import (
    DEFAULT_TASK,
    OBSERVATION_FIELDS,
    observation_bounds,
    validate_observations,
)
from kutta.errors import ParameterError

#: Suffixes of the exported files :meth:`Policy.load` reads, by format.
EXPORT_SUFFIXES = {".onnx": "onnx", ".pt": "torchscript"}
#: Name of the JSON metadata inside an exported file (ONNX metadata key, TorchScript extra file).
METADATA_KEY = "kutta.policy"


class Policy:
    """A deterministic policy: observation -> action in [-1, 1] or torque.

    Build one with :meth:`load` (or :meth:`from_actor` from a state dict).

    Args:
        torque: (B, n) float64 observations -> (B, 1) float64 torques.
        record: ``tau_m``, ``dt``, the observation layout and the training environment.
        source: where the policy came from (for messages).
        actor: the actor's weights, when the policy holds them (a checkpoint).
    """

    def __init__(
        self,
        torque: Callable[[np.ndarray], np.ndarray],
        record: PolicyRecord,
        source: str = "policy",
        actor: StateDict | None = None,
    ) -> None:
        self._torque = torque
        self._record = record
        self.source = source
        self._actor = actor
        self._layers = flatten(actor) if actor is not None else None

    @classmethod
    def from_actor(
        cls,
        actor: StateDict,
        torque_limit: float = DEFAULT_TASK.torque_limit,
        dt: float = DEFAULT_TASK.dt,
        environment: EnvironmentSpec | None = None,
        source: str = "actor",
        observations: tuple[str, ...] | None = None,
    ) -> Policy:
        """The policy of an actor's state dict (``Actor.numpy_state()``).

        ``observations``: the actor's input layout; by default the environment's, else
        the paper's four. The actor's layer sizes must fit it.
        """
        names = validate_observations(
            observations
            if observations is not None
            else (environment.task.observations if environment is not None else OBSERVATION_FIELDS)
        )
        if environment is not None and environment.task.observations != names:
            raise ParameterError(
                f"{source}: observations {list(names)} differ from the environment's "
                f"{list(environment.task.observations)}"
            )
        record = PolicyRecord(torque_limit, dt, environment, names)
        if environment is not None:
            record = PolicyRecord(environment.torque_limit, environment.dt, environment, names)
        layers = flatten(actor)
        expected = layer_sizes(state_size(names))
        if tuple(layers.sizes) != expected:
            raise ParameterError(
                f"{source}: the actor's layer sizes must be {expected} for the observation "
                f"{list(names)}, got {tuple(int(s) for s in layers.sizes)}"
            )
        limit = record.torque_limit

        def torque(rows: np.ndarray) -> np.ndarray:
            return attenuate(numpy_forward(layers, rows), limit)

        return cls(torque, record, source, actor)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Policy:
        """A checkpoint directory, or a ``.onnx`` / ``.pt`` file that ``kutta export`` wrote.

        Raises:
            ParameterError: one line naming ``path``, if it is neither, is damaged, or
                records an observation layout or network sizes that do not fit.
        """
        source = Path(path)
        if source.is_dir():
            checkpoint = load_checkpoint(source)
            if "actor" not in checkpoint.networks:
                raise ParameterError(
                    f"checkpoint {source} holds no actor (roles: {sorted(checkpoint.networks)})"
                )
            record = read_policy_record(checkpoint.state, str(source / "state.json"))
            return cls.from_actor(
                checkpoint.networks["actor"],
                record.torque_limit,
                record.dt,
                record.environment,
                str(source),
                record.observations,
            )
        if not source.exists():
            raise ParameterError(f"policy {str(source)!r} does not exist")
        kind = EXPORT_SUFFIXES.get(source.suffix.lower())
        if kind == "onnx":
            return _load_onnx(source)
        if kind == "torchscript":
            return _load_torchscript(source)
        raise ParameterError(
            f"policy {str(source)!r} is neither a checkpoint directory nor an exported "
            f"policy ({', '.join(EXPORT_SUFFIXES)})"
        )

    # -- running ------------------------------------------------------------------------

    def __call__(self, observation: Any) -> np.ndarray:
        """The action ``tanh(a / tau_m)`` in [-1, 1]: (n,) -> (1,), (B, n) -> (B, 1)."""
        rows, single = self._rows(observation)
        if self._layers is not None:  # the rollouts' arithmetic, bit for bit
            action = raw_to_env_action(numpy_forward(self._layers, rows), self.torque_limit)
        else:
            action = np.clip(self._torque(rows) / self.torque_limit, -1.0, 1.0)
        return np.asarray(action[0] if single else action)

    def torque(self, observation: Any) -> np.ndarray:
        """The torque ``tau_m tanh(a / tau_m)``: (n,) -> (1,), (B, n) -> (B, 1)."""
        rows, single = self._rows(observation)
        torque = np.clip(self._torque(rows), -self.torque_limit, self.torque_limit)
        return np.asarray(torque[0] if single else torque)

    def raw(self, observation: Any) -> np.ndarray:
        """The actor's raw output ``a`` before the attenuation (checkpoint policies only)."""
        if self._layers is None:
            raise ParameterError(f"{self.source} is an exported policy: it gives torques only")
        rows, single = self._rows(observation)
        raw = numpy_forward(self._layers, rows)
        return raw[0] if single else raw

    def _rows(self, observation: Any) -> tuple[np.ndarray, bool]:
        return _observations(observation, self.source, self.observation_fields)

    # -- what it is -----------------------------------------------------------------------

    @property
    def observation_fields(self) -> tuple[str, ...]:
        """The observation's entries in order: ``("u", "omega", "theta_e", "u_t")`` for the
        paper's layout, the training environment's otherwise."""
        return self._record.observations

    @property
    def observation_units(self) -> tuple[str, ...]:
        """Their units: ``("BL/s", "rad/s", "rad", "BL/s")`` for the paper's layout."""
        return units_of(self.observation_fields)

    @property
    def observation_low(self) -> np.ndarray:
        """Lower corner of the environment's observation box (float32, a copy)."""
        return observation_bounds(self.observation_fields)[0].copy()

    @property
    def observation_high(self) -> np.ndarray:
        """Upper corner of the environment's observation box (float32, a copy)."""
        return observation_bounds(self.observation_fields)[1].copy()

    @property
    def torque_limit(self) -> float:
        """``tau_m``: torque = ``tau_m * action``."""
        return self._record.torque_limit

    @property
    def dt(self) -> float:
        """The control interval [s] the policy was trained at (hold each torque this long)."""
        return self._record.dt

    @property
    def environment(self) -> EnvironmentSpec | None:
        """The training environment, or None if the checkpoint does not record it."""
        return self._record.environment

    @property
    def actor(self) -> StateDict | None:
        """The actor's float64 weights (a checkpoint policy), else None."""
        return self._actor

    def metadata(self) -> dict[str, Any]:
        """What an exported file records: layout, units, ``tau_m``, ``dt``, environment."""
        return {
            **record_of(self.torque_limit, self.dt, self.environment, self.observation_fields),
            "output": "torque = tau_m * tanh(a / tau_m), shape (B, 1), float32",
            "source": self.source,
        }

    def __repr__(self) -> str:
        backend = self.environment.backend if self.environment is not None else "unrecorded"
        return (
            f"Policy({self.source!r}, torque_limit={self.torque_limit}, dt={self.dt}, "
            f"environment={backend})"
        )


def _observations(observation: Any, source: str, names: tuple[str, ...]) -> tuple[np.ndarray, bool]:
    """(B, n) float64 rows of ``observation`` and whether it was a single (n,) row; n is the
    number of the layout's components ``names``."""
    size = len(names)
    try:
        rows = np.asarray(observation, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(
            f"{source}: an observation must be numbers ({', '.join(names)}), got {observation!r}"
        ) from None
    single = rows.ndim == 1
    if single:
        rows = rows.reshape(1, -1)
    if rows.ndim != 2 or rows.shape[1] != size:
        raise ParameterError(
            f"{source}: an observation ({', '.join(names)}) must have shape ({size},) or "
            f"(B, {size}), got {np.shape(observation)}"
        )
    if not np.all(np.isfinite(rows)):
        raise ParameterError(f"{source}: an observation must be finite, got {observation!r}")
    return np.ascontiguousarray(rows), single


def _read_metadata(text: str | bytes | None, source: Path) -> PolicyRecord:
    if not text:
        raise ParameterError(f"{source} holds no kutta policy metadata ({METADATA_KEY})")
    try:
        entry = json.loads(text)
    except ValueError as error:
        raise ParameterError(f"{source}: damaged policy metadata: {error}") from None
    if not isinstance(entry, dict) or not str(entry.get("output", "")).startswith("torque"):
        raise ParameterError(f"{source}: the policy metadata does not describe a torque output")
    return read_policy_record({"policy": entry}, str(source))


def _load_onnx(source: Path) -> Policy:
    try:
        import onnxruntime
    except ImportError:
        raise ParameterError(
            f"{source}: running an ONNX policy needs onnxruntime (pip install 'kutta[export]')"
        ) from None
    options = onnxruntime.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    try:
        session = onnxruntime.InferenceSession(
            str(source), options, providers=["CPUExecutionProvider"]
        )
    except Exception as error:  # onnxruntime raises its own, undocumented error types
        raise ParameterError(f"{source} is not a readable ONNX model: {error}") from None
    meta = session.get_modelmeta().custom_metadata_map
    record = _read_metadata(meta.get(METADATA_KEY), source)
    name = session.get_inputs()[0].name

    def torque(rows: np.ndarray) -> np.ndarray:
        (out,) = session.run(None, {name: rows.astype(np.float32)})
        return np.asarray(out, dtype=np.float64)

    return Policy(torque, record, str(source))


def _load_torchscript(source: Path) -> Policy:
    import torch

    extra = {METADATA_KEY: ""}
    try:
        with warnings.catch_warnings():  # torch 2.13 deprecates TorchScript for torch.export
            warnings.simplefilter("ignore", DeprecationWarning)
            module = torch.jit.load(  # type: ignore[no-untyped-call]
                str(source), map_location="cpu", _extra_files=extra
            )
    except (RuntimeError, ValueError) as error:
        first = str(error).strip().splitlines()[0] if str(error).strip() else repr(error)
        raise ParameterError(f"{source} is not a readable TorchScript file: {first}") from None
    record = _read_metadata(extra[METADATA_KEY], source)
    module.eval()

    def torque(rows: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            out = module(torch.from_numpy(rows.astype(np.float32)))
        return np.asarray(out.numpy(), dtype=np.float64)

    return Policy(torque, record, str(source))
