"""Transition data sets for the surrogate fit: ``(s, tau, s_next)`` under ``tau = A sin t``.

The paper's section "Parameter estimation for the Surrogate model" records, every
``dt = 0.1`` of a 100 s run from rest under the held torque ``tau = A sin t``, the reduced
state ``s = (u, omega)``, the torque ``tau`` and the next state ``s_next``. A data set is
one self-describing ``.npz`` file (written atomically, read without pickle):

============== ============ =====================================================
key            shape        content
============== ============ =====================================================
``state``      (T, 2)       ``(u, omega)`` at the start of each transition
``torque``     (T,)         torque on the body held over the transition
``next_state`` (T, 2)       ``(u, omega)`` one ``dt`` later
``time``       (T,)         time at the start of each transition
``metadata``   (1,) str     JSON of :class:`DatasetMetadata`
============== ============ =====================================================

Units: the sleigh is dimensionless; the swimmer's u is in BL/s, omega in rad/s, time in s
(``docs/deviations.md``, swimmer units).
"""

from __future__ import annotations

import dataclasses
import json
import os
import zipfile
from dataclasses import dataclass
from typing import Any

import numpy as np

from kutta import checks, fileio
from kutta._version import __version__
from kutta.errors import ParameterError
from kutta.panel.forcing import simulate_forced
from kutta.panel.swimmer import SwimmerParams
from kutta.parallel.executors import Executor, InProcessExecutor
from kutta.sleigh import DEFAULT_SUBSTEPS, SleighParams, resolve_params, simulate

#: Backends a data set can be recorded from.
BACKENDS = ("swimmer", "sleigh")
#: Sources of a data set: a backend, or a measured robot log (:mod:`kutta.identify.measured`).
SOURCES = (*BACKENDS, "measured")
#: Format tag stored in every data set's metadata.
FORMAT = "kutta-transitions-v1"
#: Keys of the arrays in a data-set file.
ARRAY_KEYS = ("state", "torque", "next_state", "time")
#: Relative tolerance on the spacing of the times for a data set to count as one trajectory.
_SPACING_RTOL = 1e-9


@dataclass(frozen=True)
class DatasetMetadata:
    """What made a data set, stored beside its arrays.

    Attributes:
        backend: one of :data:`SOURCES` (``"measured"``: a robot's log).
        parameters: the backend's parameters by field name (JSON values; {} if measured).
        amplitude: forcing amplitude A of ``tau = A sin t`` [torque units]; None for a
            measured log, whose torque is whatever was logged.
        dt: control interval, the time between ``state`` and ``next_state`` [s or -].
        duration: length of the recorded run [s or -].
        seed: seed of the measurement noise, or None when no randomness was used.
        noise: standard deviation of the Gaussian noise added to the recorded u and omega.
        kutta_version: ``kutta.__version__`` of the writer.
        command: the command (or call) that made the data set.
        format: :data:`FORMAT`.
        preprocessing: how the samples became transitions (a measured log's units,
            resampling and torque hold; :func:`kutta.identify.measured.resample`), or {}.
    """

    backend: str
    parameters: dict[str, Any]
    amplitude: float | None
    dt: float
    duration: float
    seed: int | None = None
    noise: float = 0.0
    kutta_version: str = __version__
    command: str = ""
    format: str = FORMAT
    preprocessing: dict[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.backend not in SOURCES:
            raise ParameterError(f"backend must be one of {SOURCES}, got {self.backend!r}")
        for name in ("parameters", "preprocessing"):
            if not isinstance(getattr(self, name), dict):
                raise ParameterError(f"{name} must be a mapping, got {getattr(self, name)!r}")
        if self.amplitude is not None or self.backend != "measured":
            object.__setattr__(self, "amplitude", checks.finite("amplitude", self.amplitude))
        object.__setattr__(self, "dt", checks.positive("dt", self.dt))
        object.__setattr__(self, "duration", checks.positive("duration", self.duration))
        object.__setattr__(self, "noise", checks.non_negative("noise", self.noise))
        if self.seed is not None and (
            isinstance(self.seed, bool) or not isinstance(self.seed, int)
        ):
            raise ParameterError(f"seed must be a whole number or None, got {self.seed!r}")
        for name in ("kutta_version", "command", "format"):
            if not isinstance(getattr(self, name), str):
                raise ParameterError(f"{name} must be a string, got {getattr(self, name)!r}")
        if self.format != FORMAT:
            raise ParameterError(f"format must be {FORMAT!r}, got {self.format!r}")

    def to_json(self) -> str:
        """The metadata as one JSON object."""
        return json.dumps(dataclasses.asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str, source: str = "metadata") -> DatasetMetadata:
        """Parse :meth:`to_json` output, naming ``source`` in every error."""
        try:
            values = json.loads(text)
        except json.JSONDecodeError as error:
            raise ParameterError(f"{source}: metadata is not valid JSON ({error})") from None
        if not isinstance(values, dict):
            raise ParameterError(f"{source}: metadata must be a JSON object, got {values!r}")
        names = {f.name for f in dataclasses.fields(cls)}
        required = {f.name for f in dataclasses.fields(cls) if f.default is dataclasses.MISSING}
        missing = sorted((required | {"kutta_version", "command"}) - values.keys())
        if missing:
            raise ParameterError(f"{source}: metadata lacks {', '.join(missing)}")
        unknown = sorted(values.keys() - names)
        if unknown:
            raise ParameterError(f"{source}: unknown metadata field(s) {', '.join(unknown)}")
        try:
            return cls(**values)
        except ParameterError as error:
            raise ParameterError(f"{source}: metadata: {error}") from None


@dataclass(frozen=True, eq=False)
class TransitionDataset:
    """One-step transitions of a forced run (validated, arrays read-only).

    Attributes:
        state: (T, 2) float64, ``(u, omega)`` at the start of each step.
        torque: (T,) float64, torque on the body held over the step (counter-clockwise).
        next_state: (T, 2) float64, ``(u, omega)`` one ``metadata.dt`` later.
        time: (T,) float64, time at the start of each step.
        metadata: what made the data set.
    """

    state: np.ndarray
    torque: np.ndarray
    next_state: np.ndarray
    time: np.ndarray
    metadata: DatasetMetadata

    def __post_init__(self) -> None:
        state = checks.finite_array("state", self.state, (None, 2))
        count = state.shape[0]
        arrays = {
            "state": state,
            "torque": checks.finite_array("torque", self.torque, (count,)),
            "next_state": checks.finite_array("next_state", self.next_state, (count, 2)),
            "time": checks.finite_array("time", self.time, (count,)),
        }
        if count < 1:
            raise ParameterError("a data set needs at least one transition, got 0")
        if not isinstance(self.metadata, DatasetMetadata):
            raise ParameterError(f"metadata must be a DatasetMetadata, got {self.metadata!r}")
        for name, array in arrays.items():
            frozen = array.copy()
            frozen.setflags(write=False)
            object.__setattr__(self, name, frozen)

    def __len__(self) -> int:
        return int(self.state.shape[0])

    @property
    def is_trajectory(self) -> bool:
        """Whether the transitions are consecutive steps of one run, evenly spaced by dt."""
        consecutive = np.array_equal(self.state[1:], self.next_state[:-1])
        steps = np.diff(self.time)
        dt = self.metadata.dt
        return bool(consecutive and np.allclose(steps, dt, rtol=_SPACING_RTOL, atol=0.0))

    def trajectory(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The run as ``(t, u, omega)``, each (T + 1,) float64; needs :attr:`is_trajectory`."""
        if not self.is_trajectory:
            raise ParameterError(
                "the transitions are not consecutive steps of one run (state[k+1] != "
                "next_state[k] or uneven times), so they have no trajectory"
            )
        t = np.append(self.time, self.time[-1] + self.metadata.dt)
        u = np.append(self.state[:, 0], self.next_state[-1, 0])
        omega = np.append(self.state[:, 1], self.next_state[-1, 1])
        return t, u, omega


def transitions_from_trajectory(
    t: np.ndarray,
    u: np.ndarray,
    omega: np.ndarray,
    torque: np.ndarray,
    metadata: DatasetMetadata,
) -> TransitionDataset:
    """Cut a sampled run into transitions.

    Args:
        t: (T + 1,) float64 sample times, spaced by ``metadata.dt``.
        u: (T + 1,) float64 longitudinal speed at the samples.
        omega: (T + 1,) float64 yaw rate at the samples.
        torque: (T,) float64 torque held from ``t[k]`` to ``t[k + 1]``.
        metadata: what made the run.
    """
    t = checks.finite_array("t", t, (None,))
    samples = t.shape[0]
    if samples < 2:
        raise ParameterError(f"a trajectory needs at least 2 samples, got {samples}")
    u = checks.finite_array("u", u, (samples,))
    omega = checks.finite_array("omega", omega, (samples,))
    torque = checks.finite_array("torque", torque, (samples - 1,))
    states = np.stack([u, omega], axis=1)
    return TransitionDataset(states[:-1], torque, states[1:], t[:-1], metadata)


def _add_noise(
    u: np.ndarray, omega: np.ndarray, noise: float, seed: int | None
) -> tuple[np.ndarray, np.ndarray]:
    """Add independent Gaussian noise of deviation ``noise`` to every recorded sample."""
    if noise == 0.0:
        return u, omega
    if seed is None:
        raise ParameterError("noise > 0 needs a seed, so that the data set is reproducible")
    rng = np.random.default_rng(seed)
    return u + noise * rng.standard_normal(u.shape), omega + noise * rng.standard_normal(
        omega.shape
    )


def make_sleigh_dataset(
    params: SleighParams | str | os.PathLike[str],
    amplitude: float,
    duration: float,
    dt: float = 0.1,
    seed: int | None = None,
    noise: float = 0.0,
    command: str = "",
) -> TransitionDataset:
    """Record the Chaplygin sleigh under the held torque ``A sin t`` from rest.

    Uses the sleigh's own integrator (:func:`kutta.sleigh.simulate`, RK4 with
    :data:`~kutta.sleigh.DEFAULT_SUBSTEPS` substeps, zero-order hold), so that the default
    fit recovers the parameters exactly.
    """
    sleigh = resolve_params(params)
    metadata = DatasetMetadata(
        "sleigh", sleigh.as_dict(), amplitude, dt, duration, seed, noise, command=command
    )
    amplitude = checks.finite("amplitude", amplitude)
    t, states, torque = simulate(
        sleigh,
        lambda times: amplitude * np.sin(times),
        metadata.duration,
        metadata.dt,
        DEFAULT_SUBSTEPS,
        hold=True,
    )
    u, omega = _add_noise(states[:, 0], states[:, 1], metadata.noise, seed)
    return transitions_from_trajectory(t, u, omega, torque, metadata)


def _json_safe(value: Any) -> Any:
    """Parameters as JSON values: numbers, strings, lists and objects."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _json_safe(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(key): _json_safe(item) for key, item in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [_json_safe(item) for item in value]
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return str(value)


def make_swimmer_dataset(
    params: SwimmerParams | str | os.PathLike[str] | None = None,
    amplitude: float = 1.0,
    duration: float = 100.0,
    dt: float = 0.1,
    seed: int | None = None,
    noise: float = 0.0,
    command: str = "",
) -> TransitionDataset:
    """Record the panel-method swimmer under the held torque ``A sin t`` from rest.

    ``params`` is a :class:`~kutta.panel.swimmer.SwimmerParams`, None (its defaults) or
    the path of a TOML file with a ``[swimmer]`` table (:meth:`SwimmerParams.from_toml`).
    """
    if params is None or isinstance(params, SwimmerParams):
        resolved = params or SwimmerParams()
    else:
        resolved = SwimmerParams.from_toml(params)
    parameters = _json_safe(resolved)
    metadata = DatasetMetadata(
        "swimmer", parameters, amplitude, dt, duration, seed, noise, command=command
    )
    amplitude = checks.finite("amplitude", amplitude)
    run = simulate_forced(resolved, amplitude, metadata.duration, control_dt=metadata.dt)
    u, omega = _add_noise(run.u, run.omega, metadata.noise, seed)
    return transitions_from_trajectory(run.t, u, omega, run.tau, metadata)


def build_dataset(
    backend: str,
    amplitude: float,
    duration: float,
    dt: float = 0.1,
    params: Any = None,
    seed: int | None = None,
    noise: float = 0.0,
    command: str = "",
) -> TransitionDataset:
    """Record a data set from ``backend`` (one of :data:`BACKENDS`).

    ``params`` is the backend's parameters; for the sleigh a :class:`SleighParams`, a
    preset name or a ``.toml`` path, default ``"low-speed"``.
    """
    if backend == "sleigh":
        sleigh = "low-speed" if params is None else params
        return make_sleigh_dataset(sleigh, amplitude, duration, dt, seed, noise, command)
    if backend == "swimmer":
        return make_swimmer_dataset(params, amplitude, duration, dt, seed, noise, command)
    raise ParameterError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")


@dataclass(frozen=True)
class DatasetRequest:
    """The arguments of one :func:`build_dataset` call (picklable, for executors)."""

    backend: str
    amplitude: float
    duration: float
    dt: float = 0.1
    params: Any = None
    seed: int | None = None
    noise: float = 0.0
    command: str = ""


def build_from_request(request: DatasetRequest) -> TransitionDataset:
    """:func:`build_dataset` on a :class:`DatasetRequest` (what a worker runs)."""
    return build_dataset(**dataclasses.asdict(request))


def build_datasets(
    requests: list[DatasetRequest], executor: Executor | None = None
) -> list[TransitionDataset]:
    """Record several data sets, in the order asked, on ``executor`` (in-process if None).

    The swimmer simulations are independent, so a process pool or Ray cluster runs them
    side by side; each data set is the same whichever executor made it.
    """
    runner = executor if executor is not None else InProcessExecutor()
    return runner.map(build_from_request, requests)


def save_dataset(path: str | os.PathLike[str], dataset: TransitionDataset) -> None:
    """Write ``dataset`` to one ``.npz`` file atomically (see the module docstring)."""
    fileio.save_npz(
        path,
        **{key: getattr(dataset, key) for key in ARRAY_KEYS},
        metadata=np.array([dataset.metadata.to_json()]),
    )


def load_dataset(path: str | os.PathLike[str]) -> TransitionDataset:
    """Read and validate a data set written by :func:`save_dataset` (no pickle)."""
    source = os.fspath(path)
    try:
        arrays = fileio.load_npz(path)
    except FileNotFoundError:
        raise ParameterError(f"data set {source} does not exist") from None
    except (OSError, ValueError, zipfile.BadZipFile) as error:
        raise ParameterError(f"{source}: not a kutta data set (.npz) ({error})") from None
    missing = [key for key in (*ARRAY_KEYS, "metadata") if key not in arrays]
    if missing:
        raise ParameterError(f"{source}: data set lacks the array(s) {', '.join(missing)}")
    text = arrays["metadata"]
    if text.shape != (1,) or text.dtype.kind != "U":
        raise ParameterError(f"{source}: metadata must be a (1,) string array, got {text.shape}")
    metadata = DatasetMetadata.from_json(str(text[0]), source)
    try:
        return TransitionDataset(**{key: arrays[key] for key in ARRAY_KEYS}, metadata=metadata)
    except ParameterError as error:
        raise ParameterError(f"{source}: {error}") from None
