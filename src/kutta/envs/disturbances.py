"""The wrappers' settings, written once, and the arithmetic they share with the batched task.

Three disturbances of the task, beyond the paper, each selected by name: ``wrappers=`` of
``gymnasium.make`` and of the environment classes, ``[environment] wrappers`` of
``kutta train``:

=============  ================================  ===============================================
name           settings                          effect
=============  ================================  ===============================================
``noise``      :class:`NoiseSettings`            Gaussian noise on what the agent observes
``latency``    :class:`LatencySettings`          each action applied ``steps`` control steps late
``randomize``  :class:`RandomizationSettings`    per-episode factors on the body's m, I, damping
=============  ================================  ===============================================

:class:`WrapperSettings` holds the three (each None when off) and reads the wrappers' schema
(:meth:`WrapperSettings.resolve`). The Gymnasium wrappers of one environment
(:mod:`kutta.envs.wrappers`), the batched task (:class:`~kutta.envs.runner.TaskRunner`, under
the single and the vector environments) and the compiled sleigh rollout of
:mod:`kutta.agents.rollout` all take these classes and the functions below, so each option
has one definition, one check and one arithmetic.

Every random draw of a body comes from that body's own generator, in the order in which one
wrapped environment draws from its ``np_random`` (:func:`draw_episode`): at reset the
randomisation's factors (mass, inertia, then each damping coefficient), the task's draw of
u_t, then the noise of the reset's observation; then the noise of each step's observation.
So B bodies seeded s_0, ..., s_{B-1} see what B single environments
``gymnasium.make(..., wrappers=W)`` reset with those seeds see, draw for draw.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from kutta import checks
from kutta.errors import ParameterError
from kutta.panel.swimmer import SwimmerParams
from kutta.sleigh import SleighParams

#: Components the scalar form of ``noise.std`` leaves exact: the target and the torque last
#: applied are known to the controller, not measured.
NOISELESS = ("u_t", "previous_torque")
#: Wrapper names, in the order they stack on one environment (innermost first).
WRAPPER_NAMES = ("randomize", "latency", "noise")
#: Damping coefficients the randomisation scales, by the body's parameter type (drawn in
#: this order, each with its own factor).
DAMPINGS: dict[type, tuple[str, ...]] = {
    SwimmerParams: ("damping_u", "damping_v", "damping_omega"),
    SleighParams: ("damping_u", "damping_omega"),
}


@dataclass(frozen=True)
class NoiseSettings:
    """Sensor noise: zero-mean Gaussian deviations added to the observation, in its units.

    Attributes:
        std: one number for every measured component (all but ``u_t`` and
            ``previous_torque``: the target and the last torque are the
            controller's own), a mapping from component names (``"u"``, ``"omega"``,
            ``"theta_e"``, ...) to deviations (the others exact), or one number per
            component; each >= 0.
    """

    std: float | tuple[float, ...] | Mapping[str, float] = 0.01

    def __post_init__(self) -> None:
        std: float | tuple[float, ...] | dict[str, float]
        if isinstance(self.std, Mapping):
            std = {
                str(k): checks.non_negative(f"wrappers.noise.std.{k}", v)
                for k, v in self.std.items()
            }
        elif isinstance(self.std, Sequence) and not isinstance(self.std, str):
            std = tuple(
                checks.non_negative(f"wrappers.noise.std[{i}]", v) for i, v in enumerate(self.std)
            )
        else:
            std = checks.non_negative("wrappers.noise.std", self.std)
        object.__setattr__(self, "std", std)

    def __hash__(self) -> int:  # the mapping form holds a dict: hash its items
        std = self.std
        return hash(tuple(sorted(std.items())) if isinstance(std, Mapping) else std)

    def deviations(self, names: tuple[str, ...]) -> np.ndarray:
        """(n,) float64 deviations of an observation of the components ``names``.

        Raises:
            ParameterError: naming ``wrappers.noise.std``, if a mapping names a component
                the observation lacks or a list has the wrong length.
        """
        if isinstance(self.std, Mapping):
            unknown = sorted(k for k in self.std if k not in names)
            if unknown:
                raise ParameterError(
                    f"wrappers.noise.std: unknown observation(s) {unknown}; the observation "
                    f"is {names}"
                )
            return np.array([self.std.get(name, 0.0) for name in names], dtype=np.float64)
        if isinstance(self.std, tuple):
            if len(self.std) != len(names):
                raise ParameterError(
                    f"wrappers.noise.std must give {len(names)} deviations ({', '.join(names)}), "
                    f"got {len(self.std)}"
                )
            return np.array(self.std, dtype=np.float64)
        return np.array([0.0 if n in NOISELESS else self.std for n in names], dtype=np.float64)

    def as_dict(self) -> dict[str, Any]:
        """The settings as plain JSON / TOML values."""
        std = self.std
        if isinstance(std, Mapping):
            return {"std": dict(std)}
        return {"std": list(std) if isinstance(std, tuple) else std}


@dataclass(frozen=True)
class LatencySettings:
    """Actuation latency: the action given at step t is applied at step t + ``steps``.

    Attributes:
        steps: whole number of control steps >= 0 (``steps`` x dt seconds; 0: no delay).
            The first ``steps`` actions of an episode are zeros.
    """

    steps: int = 1

    def __post_init__(self) -> None:
        steps = self.steps
        if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 0:
            raise ParameterError(
                f"wrappers.latency.steps must be a whole number >= 0, got {steps!r}"
            )
        object.__setattr__(self, "steps", int(steps))

    def as_dict(self) -> dict[str, Any]:
        """The settings as plain JSON / TOML values."""
        return {"steps": self.steps}


def _factor_range(name: str, value: object) -> tuple[float, float]:
    low, high = checks.interval(name, value)
    if low <= 0.0:
        raise ParameterError(f"{name} must be a range of factors > 0, got ({low}, {high})")
    return low, high


@dataclass(frozen=True)
class RandomizationSettings:
    """Per-episode randomisation of the body: each parameter is its nominal value times a
    factor drawn uniformly from its range at every reset.

    Attributes:
        mass: (low, high) factors of the mass m.
        inertia: (low, high) factors of the yaw inertia I.
        damping: (low, high) factors of each linear damping coefficient, drawn
            independently (c_u, c_v, c_omega on the swimmer; c_u, c_w on the sleigh).

    Ranges hold factors 0 < low <= high; (1, 1) keeps a parameter.
    """

    mass: tuple[float, float] = (0.9, 1.1)
    inertia: tuple[float, float] = (0.9, 1.1)
    damping: tuple[float, float] = (0.8, 1.2)

    def __post_init__(self) -> None:
        for name in ("mass", "inertia", "damping"):
            value = _factor_range(f"wrappers.randomize.{name}", getattr(self, name))
            object.__setattr__(self, name, value)

    def ranges(self, params: SleighParams | SwimmerParams) -> dict[str, tuple[float, float]]:
        """The factor range of each field of ``params`` drawn, in the order of the draws."""
        ranges = {"mass": self.mass, "inertia": self.inertia}
        for name in DAMPINGS[type(params)]:
            ranges[name] = self.damping
        return ranges

    def as_dict(self) -> dict[str, Any]:
        """The settings as plain JSON / TOML values."""
        return {name: list(getattr(self, name)) for name in ("mass", "inertia", "damping")}


#: The settings class of each wrapper, and the keyword a bare value (not a mapping) sets.
_SETTINGS: dict[str, type[NoiseSettings | LatencySettings | RandomizationSettings]] = {
    "randomize": RandomizationSettings,
    "latency": LatencySettings,
    "noise": NoiseSettings,
}
_SHORTHAND = {"latency": "steps", "noise": "std"}


@dataclass(frozen=True)
class WrapperSettings:
    """The task's disturbances by wrapper name; None: that wrapper is off.

    Build it with :meth:`resolve` from the wrappers' schema (what ``gymnasium.make``'s
    ``wrappers=`` and ``[environment] wrappers`` take).
    """

    noise: NoiseSettings | None = None
    latency: LatencySettings | None = None
    randomize: RandomizationSettings | None = None

    @classmethod
    def resolve(cls, value: object) -> WrapperSettings | None:
        """The settings of ``value``; None when it selects no wrapper.

        ``value`` maps names of :data:`WRAPPER_NAMES` to their keyword arguments (a
        mapping), or to a bare value (the latency's ``steps``, the noise's ``std``); None or
        ``{}`` takes a wrapper's defaults. A sequence of names takes every default. A
        :class:`WrapperSettings` is returned as it is.

        Raises:
            ParameterError: naming the wrapper and the setting, for an unknown name or
                keyword or a value its settings class refuses.
        """
        if value is None or isinstance(value, WrapperSettings):
            return value
        if isinstance(value, Sequence) and not isinstance(value, str):
            value = {name: None for name in value}
        if not isinstance(value, Mapping):
            raise ParameterError(
                f"wrappers must map names ({', '.join(WRAPPER_NAMES)}) to settings, got {value!r}"
            )
        unknown = sorted(str(name) for name in value if name not in _SETTINGS)
        if unknown:
            raise ParameterError(
                f"unknown wrapper(s) {unknown}; allowed: {', '.join(WRAPPER_NAMES)}"
            )
        if not value:
            return None
        chosen: dict[str, Any] = {}
        for name, settings_class in _SETTINGS.items():
            if name not in value:
                continue
            settings = value[name]
            if settings is None:
                settings = {}
            elif not isinstance(settings, Mapping):
                if name not in _SHORTHAND:
                    raise ParameterError(f"wrappers.{name} must be a mapping, got {settings!r}")
                settings = {_SHORTHAND[name]: settings}
            known = [f.name for f in dataclasses.fields(settings_class)]
            checks.known_keys(f"wrappers.{name} setting(s)", set(settings), known)
            chosen[name] = settings_class(**settings)
        return cls(**chosen)

    def as_dict(self) -> dict[str, dict[str, Any]]:
        """The wrappers that are on, with every setting, as plain JSON / TOML values
        (:meth:`resolve` reads it back)."""
        return {
            name: settings.as_dict()
            for name in WRAPPER_NAMES
            if (settings := getattr(self, name)) is not None
        }

    def check(self, names: tuple[str, ...], params: SleighParams | SwimmerParams) -> None:
        """Refuse settings that do not fit an observation of ``names`` or the body
        ``params`` (ParameterError naming the setting)."""
        if self.noise is not None:
            self.noise.deviations(names)
        if self.randomize is not None:
            self.randomize.ranges(params)


def noisy_observation(
    observation: np.ndarray, noise: np.ndarray, low: np.ndarray, high: np.ndarray
) -> np.ndarray:
    """What a noisy sensor reports: float32 ``clip(observation + noise, low, high)``.

    Args:
        observation: (..., n) float32 exact observations.
        noise: (..., n) float64 noise (deviation times a standard normal draw).
        low, high: (n,) bounds of the observation space.
    """
    noisy: np.ndarray = np.clip(observation + noise, low, high).astype(np.float32)
    return noisy


def randomized_body(
    nominal: SleighParams | SwimmerParams,
    ranges: Mapping[str, tuple[float, float]],
    rng: np.random.Generator,
) -> SleighParams | SwimmerParams:
    """``nominal`` with each field of ``ranges`` scaled by a factor drawn uniformly from its
    range, in the order of ``ranges`` (one draw of ``rng`` each)."""
    values = {
        name: getattr(nominal, name) * float(rng.uniform(low, high))
        for name, (low, high) in ranges.items()
    }
    return dataclasses.replace(nominal, **values)


def skip_target_draw(rng: np.random.Generator, u_target_range: tuple[float, float]) -> None:
    """Draw what the task's reset draws for u_t (:meth:`TaskRunner.reset
    <kutta.envs.runner.TaskRunner.reset>`), and drop it: the reset draws it even when its
    options give u_t, so a body's later draws follow it."""
    rng.uniform(u_target_range[0], u_target_range[1], size=1)


class ActionQueue:
    """The latency's FIFO: actions in, the actions given ``steps`` pushes ago out.

    Holds ``steps`` zero actions after :meth:`clear` (and at construction).

    Args:
        steps: the delay in pushes (control steps), >= 0.
        shape: the shape of one push (``(B,)`` for a batch, the action space's for one env).
        dtype: the dtype actions are held in.
    """

    def __init__(
        self, steps: int, shape: tuple[int, ...], dtype: type[np.generic] = np.float64
    ) -> None:
        self.steps = LatencySettings(steps).steps
        self._zero = np.zeros(shape, dtype=dtype)
        self._queue: deque[np.ndarray] = deque()
        self.clear()

    def clear(self) -> None:
        """Empty the queue: the next ``steps`` pushes return zeros."""
        self._queue = deque(self._zero.copy() for _ in range(self.steps))

    def push(self, actions: np.ndarray) -> np.ndarray:
        """Queue ``actions`` (shape as constructed) and return the ones now applied."""
        self._queue.append(np.array(actions, dtype=self._zero.dtype).reshape(self._zero.shape))
        return self._queue.popleft()


@dataclass(frozen=True)
class EpisodeDraws:
    """What the wrappers draw for one body's episode of T steps, drawn up front.

    Attributes:
        params: the episode's body (the nominal one without randomisation).
        noise: (T + 1, n) float64 noise of the reset's and each step's observation
            (deviation times a standard normal draw); (T + 1, 0) without noise.
    """

    params: SleighParams | SwimmerParams
    noise: np.ndarray


def draw_episode(
    settings: WrapperSettings,
    nominal: SleighParams | SwimmerParams,
    names: tuple[str, ...],
    u_target_range: tuple[float, float],
    rng: np.random.Generator,
    steps: int,
) -> EpisodeDraws:
    """One body's draws for an episode of ``steps`` steps, in the order the task's reset and
    steps make them (module docstring): the batched task's draws, made at once.

    Args:
        settings: the wrappers.
        nominal: the body's nominal parameters.
        names: the observation's components.
        u_target_range: the task's range of u_t (only the number of draws matters).
        rng: the body's generator, freshly seeded.
        steps: T.
    """
    params = nominal
    if settings.randomize is not None:
        params = randomized_body(nominal, settings.randomize.ranges(nominal), rng)
    skip_target_draw(rng, u_target_range)
    if settings.noise is None:
        return EpisodeDraws(params, np.zeros((steps + 1, 0)))
    deviations = settings.noise.deviations(names)
    noise = deviations * rng.standard_normal((steps + 1, len(names)))
    return EpisodeDraws(params, noise)


__all__ = [
    "ActionQueue",
    "EpisodeDraws",
    "LatencySettings",
    "NoiseSettings",
    "RandomizationSettings",
    "WrapperSettings",
    "draw_episode",
    "noisy_observation",
    "randomized_body",
]
