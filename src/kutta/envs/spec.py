"""The environment of a rollout, typed: the task's settings and the body's parameters.

An :class:`EnvironmentSpec` is built once (from a run's configuration, or by
:meth:`EnvironmentSpec.sleigh` / :meth:`EnvironmentSpec.swimmer`) and passed down to
whatever builds environments: the rollout layer, pre-training, evaluation. It is a
frozen, picklable value, so it travels to a process pool or a Ray worker as it is; no
preset name or parameter file is read again on the way.

The backend follows from the parameters: :class:`~kutta.sleigh.SleighParams` drive the
Chaplygin sleigh (``kutta/Sleigh-v0``), :class:`~kutta.panel.swimmer.SwimmerParams` the
panel-method swimmer (``kutta/Swimmer-v0``).
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from typing import Any

from kutta import checks
from kutta.envs.backend import Backend, SleighBackend
from kutta.envs.current import Current, CurrentBackend
from kutta.envs.disturbances import WrapperSettings
from kutta.envs.swimmer_backend import SwimmerBackend, resolve_swimmer_params
from kutta.envs.swimming_env import SwimmingEnv
from kutta.envs.task import EXTRA_OBSERVATIONS, TaskConfig
from kutta.envs.vector import SwimmingVectorEnv
from kutta.errors import ParameterError
from kutta.panel import DEFAULT_PANELS
from kutta.panel.geometry import Contour, check_panels
from kutta.panel.swimmer import SwimmerParams, default_geometry
from kutta.sleigh import DEFAULT_SUBSTEPS, SleighParams, resolve_params

#: Backend names, in the order ``--backend`` lists them.
BACKENDS = ("sleigh", "swimmer")


@dataclass(frozen=True)
class EnvironmentSpec:
    """The swimming task on one body: everything needed to build its environments.

    Attributes:
        params: the body's parameters; their type chooses the backend.
        task: the task's settings (control interval, episode length, ``tau_m``, reward).
        substeps: integration steps per control interval (the sleigh's RK4 steps, the
            swimmer's solver steps).
        foil: the swimmer's foil (swimmer only): one of :data:`~kutta.panel.swimmer.FOILS`,
            a NACA 4-digit code (``"naca0012"``, ``"naca2412"``), a Selig/Lednicer ``.dat``
            coordinate file or a :class:`~kutta.panel.geometry.Contour`.
        panels: panels on the swimmer's foil (swimmer only; even, >= 8).
        current: the ambient water current (:class:`~kutta.envs.current.Current`), or
            None for still water (the paper's).
        wrappers: the disturbances of every episode (sensor noise, actuation latency,
            randomised bodies: :class:`~kutta.envs.disturbances.WrapperSettings`, or the
            schema of :func:`~kutta.envs.wrappers.apply_wrappers`), or None (the paper's).
            The environments this spec builds apply them to each body.
    """

    params: SleighParams | SwimmerParams = field(default_factory=SleighParams.low_speed)
    task: TaskConfig = field(default_factory=TaskConfig)
    substeps: int = DEFAULT_SUBSTEPS
    foil: str | Contour = "naca0018"
    panels: int = DEFAULT_PANELS
    current: Current | None = None
    wrappers: WrapperSettings | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.params, SleighParams | SwimmerParams):
            raise ParameterError(
                f"params must be a SleighParams or a SwimmerParams, got {self.params!r}"
            )
        checks.positive_int("substeps", self.substeps)
        check_panels(self.panels)
        if isinstance(self.foil, os.PathLike):
            object.__setattr__(self, "foil", os.fspath(self.foil))
        if isinstance(self.params, SwimmerParams) or self.foil != "naca0018":
            default_geometry(self.foil, self.panels)  # refuses a bad name, code or file
        object.__setattr__(self, "current", Current.resolve(self.current))
        backend = SleighBackend if isinstance(self.params, SleighParams) else SwimmerBackend
        missing = [
            name
            for name in self.task.observations
            if name in EXTRA_OBSERVATIONS and name not in backend.EXTRA_OBSERVATIONS
        ]
        if missing:
            raise ParameterError(
                f"observations {missing} need the swimmer backend: the sleigh has no fluid "
                f"force or moment (its extra is {', '.join(backend.EXTRA_OBSERVATIONS)} = "
                "b omega, the knife-edge constraint; the swimmer's are "
                f"{', '.join(SwimmerBackend.EXTRA_OBSERVATIONS)})"
            )
        wrappers = WrapperSettings.resolve(self.wrappers)
        if wrappers is not None:
            wrappers.check(self.task.observations, self.params)
        object.__setattr__(self, "wrappers", wrappers)

    @classmethod
    def sleigh(
        cls,
        params: SleighParams | str | os.PathLike[str] = "low-speed",
        substeps: int = DEFAULT_SUBSTEPS,
        current: object = None,
        **task: Any,
    ) -> EnvironmentSpec:
        """The sleigh (a preset name, a ``.toml`` file or parameters); ``current`` as
        :meth:`Current.resolve <kutta.envs.current.Current.resolve>` takes it; ``task``:
        TaskConfig fields (``dt``, ``episode_seconds``, ``torque_limit``, ``reward``,
        ``observations``, ...) and ``wrappers``."""
        wrappers = task.pop("wrappers", None)
        return cls(
            resolve_params(params),
            _task(task),
            substeps,
            current=_current(current),
            wrappers=WrapperSettings.resolve(wrappers),
        )

    @classmethod
    def swimmer(
        cls,
        params: SwimmerParams | str | os.PathLike[str] | None = None,
        foil: str | os.PathLike[str] | Contour = "naca0018",
        panels: int = DEFAULT_PANELS,
        substeps: int = 1,
        current: object = None,
        **task: Any,
    ) -> EnvironmentSpec:
        """The swimmer (its defaults, a ``.toml`` file with a ``[swimmer]`` table, or
        parameters); ``foil``, ``panels``, ``current`` as the attributes; ``task``:
        TaskConfig fields and ``wrappers``."""
        if isinstance(foil, os.PathLike):
            foil = os.fspath(foil)
        wrappers = WrapperSettings.resolve(task.pop("wrappers", None))
        return cls(
            resolve_swimmer_params(params),
            _task(task),
            substeps,
            foil,
            panels,
            _current(current),
            wrappers,
        )

    @property
    def backend(self) -> str:
        """``"sleigh"`` or ``"swimmer"``, from the type of :attr:`params`."""
        return "sleigh" if isinstance(self.params, SleighParams) else "swimmer"

    @property
    def dt(self) -> float:
        """Control interval [s]."""
        return self.task.dt

    @property
    def steps(self) -> int:
        """Control steps per episode."""
        return self.task.episode_steps

    @property
    def torque_limit(self) -> float:
        """``tau_m`` [-]: torque = ``torque_limit * action``."""
        return self.task.torque_limit

    def with_seconds(self, episode_seconds: float) -> EnvironmentSpec:
        """The same environment with episodes of ``episode_seconds`` [s]."""
        task = dataclasses.replace(self.task, episode_seconds=episode_seconds)
        return dataclasses.replace(self, task=task)

    def without_wrappers(self) -> EnvironmentSpec:
        """The same environment without its disturbances (noise, latency, randomisation)."""
        return dataclasses.replace(self, wrappers=None)

    def make_backend(self, batch_size: int) -> Backend:
        """A backend of ``batch_size`` bodies."""
        backend: Backend
        if isinstance(self.params, SleighParams):
            backend = SleighBackend(self.params, batch_size, self.task.dt, self.substeps)
        else:
            backend = SwimmerBackend(
                self.params, batch_size, self.task.dt, self.foil, self.panels, self.substeps
            )
        if self.current is not None:
            return CurrentBackend(backend, self.current)
        return backend

    def make_vector_env(self, batch_size: int) -> SwimmingVectorEnv:
        """The task on ``batch_size`` bodies in lock step (one vector environment), with
        the spec's wrappers on every body."""
        return SwimmingVectorEnv(self.make_backend(batch_size), self.task, self.wrappers)

    def make_env(self) -> SwimmingEnv:
        """The task on one body (a single environment), with the spec's wrappers."""
        return SwimmingEnv(self.make_backend(1), self.task, wrappers=self.wrappers)


def _task(settings: dict[str, Any]) -> TaskConfig:
    known = {f.name for f in dataclasses.fields(TaskConfig)}
    allowed = sorted(known | {"params", "foil", "panels", "substeps", "current", "wrappers"})
    checks.known_keys("environment setting(s)", set(settings) - known, allowed)
    if "observations" in settings and isinstance(settings["observations"], list):
        settings = {**settings, "observations": tuple(settings["observations"])}
    return TaskConfig(**settings)


def _current(value: object) -> Current | None:
    return Current.resolve(value)
