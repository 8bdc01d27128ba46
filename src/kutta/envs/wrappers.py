"""Gymnasium wrappers for robustness studies: sensor noise, actuation latency, randomised bodies.

Each wraps one environment (``kutta/Sleigh-v0`` or ``kutta/Swimmer-v0``) and draws from the
environment's own generator (``env.np_random``), so a seeded reset makes an episode
repeatable. They are selectable by name from ``gymnasium.make``'s ``wrappers=`` keyword,
e.g. ``wrappers={"noise": {"std": 0.02}, "latency": 2, "randomize": {"mass": (0.8, 1.2)}}``
(:func:`apply_wrappers`), and are beyond the paper.

Their settings and arithmetic are :mod:`kutta.envs.disturbances`'; the batched
environments apply the same settings to B bodies at once (``SleighVectorEnv(...,
wrappers=...)``, ``kutta train``), body b drawing what one of these stacks reset with its
seed draws.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces

from kutta.envs.disturbances import (
    NOISELESS,
    ActionQueue,
    LatencySettings,
    NoiseSettings,
    RandomizationSettings,
    WrapperSettings,
    noisy_observation,
    randomized_body,
)
from kutta.envs.task import OBSERVATION_FIELDS, check_actions
from kutta.errors import ParameterError
from kutta.panel.swimmer import SwimmerParams
from kutta.sleigh import SleighParams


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
            per component. Each >= 0 (:class:`~kutta.envs.disturbances.NoiseSettings`).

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
        self.std = NoiseSettings(std).deviations(names)  # type: ignore[arg-type]

    def observation(self, observation: np.ndarray) -> np.ndarray:
        noise = self.std * self.np_random.standard_normal(self.std.shape)
        return noisy_observation(observation, noise, self._space.low, self._space.high)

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
        self.steps = LatencySettings(steps).steps  # type: ignore[arg-type]
        space = env.action_space
        if not isinstance(space, spaces.Box):
            raise ParameterError(f"ActionLatency needs a Box action space, got {space}")
        self._queue = ActionQueue(self.steps, space.shape, space.dtype.type)
        self._size = int(np.prod(space.shape))

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        self._queue.clear()
        return self.env.reset(seed=seed, options=options)

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        applied = self._queue.push(check_actions(action, self._size))
        observation, reward, terminated, truncated, info = self.env.step(applied)
        info["applied_action"] = applied.tolist()
        return observation, reward, terminated, truncated, info


class BodyRandomization(gymnasium.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray]):
    """Per-episode randomisation of the body's mass, inertia and damping coefficients.

    At each reset every parameter is its nominal value (the environment's at wrapping)
    times a factor drawn uniformly from its range, from ``env.np_random`` after the seed
    is applied: ``mass`` (m), ``inertia`` (I) and ``damping`` (each linear dissipation
    coefficient, drawn independently: c_u, c_v, c_omega on the swimmer, c_u, c_w on the
    sleigh). Ranges are (low, high) factors, 0 < low <= high; (1, 1) keeps a parameter
    (:class:`~kutta.envs.disturbances.RandomizationSettings`). ``info`` reports the
    episode's values (``body_mass``, ``body_inertia``, ``body_damping_u``, ...).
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
        settings = RandomizationSettings(mass, inertia, damping)  # type: ignore[arg-type]
        self.ranges = settings.ranges(params)
        self.params = params

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        base = self.env.unwrapped
        if seed is not None:
            gymnasium.Env.reset(base, seed=seed)  # seeds np_random only
        self.params = randomized_body(self.nominal, self.ranges, base.np_random)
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


def apply_wrappers(
    env: gymnasium.Env[np.ndarray, np.ndarray], wrappers: object
) -> gymnasium.Env[np.ndarray, np.ndarray]:
    """``env`` wrapped by the wrappers named in ``wrappers``.

    ``wrappers`` maps names of :data:`WRAPPERS` to their keyword arguments (a mapping), or
    to a bare value: the latency's ``steps``, the noise's ``std``; ``None`` or ``{}`` for
    a wrapper's defaults. A sequence of names takes every default; a
    :class:`~kutta.envs.disturbances.WrapperSettings` is taken as it is
    (:meth:`WrapperSettings.resolve`). They are stacked randomisation innermost, then
    latency, then noise (what the agent sees), whatever the order given.
    """
    settings = WrapperSettings.resolve(wrappers)
    if settings is None:
        return env
    if settings.randomize is not None:
        randomize = settings.randomize
        env = BodyRandomization(env, randomize.mass, randomize.inertia, randomize.damping)
    if settings.latency is not None:
        env = ActionLatency(env, settings.latency.steps)
    if settings.noise is not None:
        env = SensorNoise(env, settings.noise.std)
    return env


__all__ = [
    "NOISELESS",
    "WRAPPERS",
    "ActionLatency",
    "BodyRandomization",
    "SensorNoise",
    "apply_wrappers",
]
