"""Gymnasium wrappers for robustness studies: sensor noise, actuation latency, randomised bodies.

Each wraps one environment (``kutta/Sleigh-v0`` or ``kutta/Swimmer-v0``) and draws from the
environment's own generator (``env.np_random``), so a seeded reset makes an episode
repeatable. They are selectable by name from ``gymnasium.make``'s ``wrappers=`` keyword,
e.g. ``wrappers={"noise": {"std": 0.02}, "latency": 2, "randomize": {"mass": (0.8, 1.2)}}``
(:func:`apply_wrappers`), and are beyond the paper.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from collections.abc import Mapping, Sequence
from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces

from kutta import checks
from kutta.envs.task import OBSERVATION_FIELDS, check_actions
from kutta.errors import ParameterError
from kutta.panel.swimmer import SwimmerParams
from kutta.sleigh import SleighParams

#: Components the scalar form of ``SensorNoise(std=...)`` leaves exact: the target is
#: known to the controller, not measured.
NOISELESS = ("u_t",)


def _observation_names(env: gymnasium.Env[Any, Any]) -> tuple[str, ...]:
    config = getattr(env.unwrapped, "config", None)
    names = getattr(config, "observations", OBSERVATION_FIELDS)
    return tuple(names)


class SensorNoise(gymnasium.ObservationWrapper[np.ndarray, np.ndarray, np.ndarray]):
    """Gaussian noise on each observation component, drawn from ``env.np_random``.

    Args:
        env: the environment.
        std: standard deviations in the observation's units: one number for every measured
            component (all but ``u_t``), a mapping from component names (``"u"``,
            ``"omega"``, ``"theta_e"``, ...) to deviations (others exact), or one number
            per component. Each >= 0.

    The noisy observation is clipped to the observation space (e.g. ``theta_e`` to
    [-pi, pi]), so it stays a valid observation. The exact one is ``info["exact_observation"]``.
    """

    def __init__(self, env: gymnasium.Env[np.ndarray, np.ndarray], std: object = 0.01) -> None:
        super().__init__(env)
        names = _observation_names(env)
        space = env.observation_space
        if not isinstance(space, spaces.Box) or space.shape != (len(names),):
            raise ParameterError(f"SensorNoise needs a Box observation of {names}, got {space}")
        self._space = space
        if isinstance(std, Mapping):
            unknown = sorted(str(k) for k in std if k not in names)
            if unknown:
                raise ParameterError(
                    f"noise.std: unknown observation(s) {unknown}; the observation is {names}"
                )
            values = [std.get(name, 0.0) for name in names]
        elif isinstance(std, Sequence) and not isinstance(std, str):
            values = list(std)
            if len(values) != len(names):
                raise ParameterError(
                    f"noise.std must give {len(names)} deviations ({', '.join(names)}), "
                    f"got {len(values)}"
                )
        else:
            scalar = checks.non_negative("noise.std", std)
            values = [0.0 if name in NOISELESS else scalar for name in names]
        self.std = np.array(
            [checks.non_negative(f"noise.std[{n}]", v) for n, v in zip(names, values, strict=True)]
        )

    def observation(self, observation: np.ndarray) -> np.ndarray:
        noise = self.std * self.np_random.standard_normal(self.std.shape)
        noisy = np.clip(observation + noise, self._space.low, self._space.high)
        return noisy.astype(np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        observation, info = self.env.reset(seed=seed, options=options)
        info["exact_observation"] = observation.tolist()
        return self.observation(observation), info

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        info["exact_observation"] = observation.tolist()
        return self.observation(observation), reward, terminated, truncated, info


class ActionLatency(gymnasium.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray]):
    """Actuation delayed by ``steps`` control steps: a FIFO of actions, zeros after reset.

    The action given at step t is applied at step t + steps (``steps`` x dt seconds
    later); ``info["applied_action"]`` is the action the body received. ``steps = 0`` is
    no delay. Actions are checked when given (finite numbers), not when applied.
    """

    def __init__(self, env: gymnasium.Env[np.ndarray, np.ndarray], steps: object = 1) -> None:
        super().__init__(env)
        if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 0:
            raise ParameterError(f"latency.steps must be a whole number >= 0, got {steps!r}")
        self.steps = int(steps)
        space = env.action_space
        if not isinstance(space, spaces.Box):
            raise ParameterError(f"ActionLatency needs a Box action space, got {space}")
        self._zero = np.zeros(space.shape, dtype=space.dtype)
        self._queue: deque[np.ndarray] = deque()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        self._queue = deque(self._zero.copy() for _ in range(self.steps))
        return self.env.reset(seed=seed, options=options)

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        given = check_actions(action, int(self._zero.size)).reshape(self._zero.shape)
        self._queue.append(given.astype(self._zero.dtype))
        applied = self._queue.popleft()
        observation, reward, terminated, truncated, info = self.env.step(applied)
        info["applied_action"] = applied.tolist()
        return observation, reward, terminated, truncated, info


#: Body parameters :class:`BodyRandomization` scales, by backend parameter type.
_DAMPINGS = {
    SwimmerParams: ("damping_u", "damping_v", "damping_omega"),
    SleighParams: ("damping_u", "damping_omega"),
}


def _factor_range(name: str, value: object) -> tuple[float, float]:
    low, high = checks.interval(name, value)
    if low <= 0.0:
        raise ParameterError(f"{name} must be a range of factors > 0, got ({low}, {high})")
    return low, high


class BodyRandomization(gymnasium.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray]):
    """Per-episode randomisation of the body's mass, inertia and damping coefficients.

    At each reset every parameter is its nominal value (the environment's at wrapping)
    times a factor drawn uniformly from its range, from ``env.np_random`` after the seed
    is applied: ``mass`` (m), ``inertia`` (I) and ``damping`` (each linear dissipation
    coefficient, drawn independently: c_u, c_v, c_omega on the swimmer, c_u, c_w on the
    sleigh). Ranges are (low, high) factors, 0 < low <= high; (1, 1) keeps a parameter.
    ``info`` reports the episode's values (``body_mass``, ``body_inertia``,
    ``body_damping_u``, ...).
    """

    def __init__(
        self,
        env: gymnasium.Env[np.ndarray, np.ndarray],
        mass: object = (0.9, 1.1),
        inertia: object = (0.9, 1.1),
        damping: object = (0.8, 1.2),
    ) -> None:
        super().__init__(env)
        backend = getattr(env.unwrapped, "backend", None)
        params = getattr(backend, "params", None)
        if backend is None or not isinstance(params, SwimmerParams | SleighParams):
            raise ParameterError("BodyRandomization needs a kutta Sleigh or Swimmer environment")
        self._backend = backend
        self.nominal = params
        self.ranges = {
            "mass": _factor_range("randomize.mass", mass),
            "inertia": _factor_range("randomize.inertia", inertia),
        }
        damping_range = _factor_range("randomize.damping", damping)
        for name in _DAMPINGS[type(params)]:
            self.ranges[name] = damping_range
        self.params = params

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        base = self.env.unwrapped
        if seed is not None:
            gymnasium.Env.reset(base, seed=seed)  # seeds np_random only
        rng = base.np_random
        values = {
            name: getattr(self.nominal, name) * float(rng.uniform(low, high))
            for name, (low, high) in self.ranges.items()
        }
        self.params = dataclasses.replace(self.nominal, **values)
        self._backend.set_params(self.params)
        observation, info = self.env.reset(seed=None, options=options)
        return observation, self._report(info)

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        return observation, reward, terminated, truncated, self._report(info)

    def _report(self, info: dict[str, Any]) -> dict[str, Any]:
        for name in self.ranges:
            info[f"body_{name}"] = float(getattr(self.params, name))
        return info


#: Wrappers by name, in the order :func:`apply_wrappers` stacks them (innermost first).
WRAPPERS: dict[str, type[gymnasium.Wrapper[Any, Any, Any, Any]]] = {
    "randomize": BodyRandomization,
    "latency": ActionLatency,
    "noise": SensorNoise,
}
#: The keyword a bare value (not a mapping) sets, per wrapper name.
_SHORTHAND = {"latency": "steps", "noise": "std"}


def apply_wrappers(
    env: gymnasium.Env[np.ndarray, np.ndarray], wrappers: object
) -> gymnasium.Env[np.ndarray, np.ndarray]:
    """``env`` wrapped by the wrappers named in ``wrappers``.

    ``wrappers`` maps names of :data:`WRAPPERS` to their keyword arguments (a mapping), or
    to a bare value: the latency's ``steps``, the noise's ``std``; ``None`` or ``{}`` for
    a wrapper's defaults. A sequence of names takes every default. They are stacked
    randomisation innermost, then latency, then noise (what the agent sees), whatever the
    order given.
    """
    if wrappers is None:
        return env
    if isinstance(wrappers, Sequence) and not isinstance(wrappers, str):
        wrappers = {name: None for name in wrappers}
    if not isinstance(wrappers, Mapping):
        raise ParameterError(
            f"wrappers must map names ({', '.join(WRAPPERS)}) to settings, got {wrappers!r}"
        )
    unknown = sorted(str(name) for name in wrappers if name not in WRAPPERS)
    if unknown:
        raise ParameterError(f"unknown wrapper(s) {unknown}; allowed: {', '.join(WRAPPERS)}")
    for name, wrapper in WRAPPERS.items():
        if name not in wrappers:
            continue
        settings = wrappers[name]
        if settings is None:
            settings = {}
        elif not isinstance(settings, Mapping):
            if name not in _SHORTHAND:
                raise ParameterError(f"wrappers.{name} must be a mapping, got {settings!r}")
            settings = {_SHORTHAND[name]: settings}
        try:
            env = wrapper(env, **settings)
        except TypeError as error:
            raise ParameterError(f"wrappers.{name}: {error}") from None
    return env


__all__ = ["WRAPPERS", "ActionLatency", "BodyRandomization", "SensorNoise", "apply_wrappers"]
