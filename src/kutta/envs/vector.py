"""Batched vector environments: B bodies stepping together in one call.

:class:`SwimmingVectorEnv` runs the task on a backend of B bodies;
:class:`~kutta.envs.sleigh_env.SleighVectorEnv` advances all its sleighs with one compiled
kernel call per step, which is what makes surrogate rollouts cheap. They follow
Gymnasium's vector API with next-step autoreset: after a sub-environment's episode ends,
its next ``step`` resets it and returns its first observation with reward 0.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from kutta.envs.backend import Backend
from kutta.envs.disturbances import WrapperSettings
from kutta.envs.runner import RunnerAccess, TaskRunner
from kutta.envs.task import TaskConfig, observation_bounds
from kutta.errors import ParameterError


class SwimmingVectorEnv(
    RunnerAccess, gymnasium.vector.VectorEnv[np.ndarray, np.ndarray, np.ndarray]
):
    """The swimming task for a batch backend of B bodies (all episodes in lock step).

    ``wrappers`` (the schema of :func:`kutta.envs.wrappers.apply_wrappers`, or a
    :class:`~kutta.envs.disturbances.WrapperSettings`) disturbs every body as those
    wrappers disturb one environment; body b then draws from its own generator, seeded
    ``seed + b`` by ``reset(seed=seed)`` (as Gymnasium seeds the sub-environments of a
    ``SyncVectorEnv``) or ``seeds[b]`` by ``reset(seed=seeds)``, so the batch sees what B
    wrapped single environments reset with those seeds see.
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP}  # noqa: RUF012

    def __init__(self, backend: Backend, config: TaskConfig, wrappers: object = None) -> None:
        self.config = config
        self.num_envs = backend.batch_size
        settings = WrapperSettings.resolve(wrappers)
        self._runner = TaskRunner(backend, config, isolate_failures=True, wrappers=settings)
        self._generators: list[np.random.Generator] | None = None
        low, high = observation_bounds(config.observations)
        self.single_observation_space = spaces.Box(low, high, dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._needs_reset = False
        self._rng = np.random.default_rng()

    def reset(
        self,
        *,
        seed: int | Sequence[int] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset all B bodies; options as for the single env, each a number or B values.

        ``seed``: one number seeds the batch's generator (and, with wrappers, body b's
        own with ``seed + b``); B numbers give each body a generator of its own, which
        then draws its u_t too (as B single environments would).
        """
        if seed is not None:
            self._seed(seed)
        if self._runner.wrappers is not None and self._generators is None:
            self._generators = [np.random.default_rng() for _ in range(self.num_envs)]
        observation, infos = self._runner.reset(self._rng, options, self._generators)
        self._needs_reset = False
        return observation, _stack_infos(infos)

    def _seed(self, seed: int | Sequence[int]) -> None:
        size = self.num_envs
        if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            self._rng = np.random.default_rng(seed)
            if self._runner.wrappers is not None:
                self._generators = [np.random.default_rng(int(seed) + b) for b in range(size)]
            return
        seeds = list(seed) if isinstance(seed, Sequence | np.ndarray) else []
        if len(seeds) != size or not all(
            isinstance(s, int | np.integer) and not isinstance(s, bool) and s >= 0 for s in seeds
        ):
            raise ParameterError(
                f"seed must be a whole number or {size} whole numbers >= 0, got {seed!r}"
            )
        self._rng = np.random.default_rng(int(seeds[0]))
        self._generators = [np.random.default_rng(int(s)) for s in seeds]

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step all B bodies with (B, 1) actions in [-1, 1].

        A body that leaves the physical envelope is terminated alone (``info["failure"]``
        says why; reward 0) and restarts at rest where it was; the others run on. All
        bodies share the time limit, after which the whole batch resets.
        """
        size = self.num_envs
        if self._needs_reset:
            observation, infos = self._runner.reset(self._rng, None, self._generators)
            self._needs_reset = False
            zeros = np.zeros(size, dtype=bool)
            return observation, np.zeros(size), zeros, zeros.copy(), _stack_infos(infos)
        observation, reward, terminated, truncated, infos = self._runner.step(actions)
        self._needs_reset = truncated
        return observation, reward, terminated, np.full(size, truncated), _stack_infos(infos)

    def set_targets(self, u_target: object = None, theta_target: object = None) -> np.ndarray:
        """Change the targets mid-episode (numbers or B values); return (B, n) observations."""
        return self._runner.set_targets(u_target, theta_target)

    # Gymnasium's vector-environment attribute API. The B bodies share one task, so a call
    # or an attribute acts on all of them at once; results come back once per body, as
    # SyncVectorEnv's do.
    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call method ``name`` of this environment once (it acts on every body) or read
        attribute ``name``; the result repeated ``num_envs`` times."""
        attribute = self._attribute(name)
        result = attribute(*args, **kwargs) if callable(attribute) else attribute
        return tuple(result for _ in range(self.num_envs))

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Attribute ``name``, repeated ``num_envs`` times."""
        value = self._attribute(name)
        return tuple(value for _ in range(self.num_envs))

    def set_attr(self, name: str, values: list[Any] | tuple[Any, ...] | Any) -> None:
        """Set attribute ``name``: one value, or a list/tuple of ``num_envs`` values (as
        Gymnasium's vector environments take them) that must all be equal, since the
        bodies share the setting."""
        self._attribute(name)
        if isinstance(values, list | tuple):
            if len(values) != self.num_envs:
                raise ParameterError(
                    f"set_attr({name!r}) takes one value or {self.num_envs} values (one per "
                    f"sub-environment), got {len(values)}; to give one tuple to all, use "
                    f"set_attr({name!r}, [value] * {self.num_envs})"
                )
            first = values[0]
            if any(not _same(first, value) for value in values[1:]):
                raise ParameterError(
                    f"the {self.num_envs} bodies of this batched environment share {name!r}: "
                    f"set_attr needs one value for all, got {list(values)!r}"
                )
            values = first
        setattr(self, name, values)

    def _attribute(self, name: str) -> Any:
        if name.startswith("_") or not hasattr(self, name):
            raise ParameterError(f"{type(self).__name__} has no public attribute {name!r}")
        return getattr(self, name)


def _same(first: Any, other: Any) -> bool:
    try:
        return bool(np.array_equal(first, other))
    except (TypeError, ValueError):
        return bool(first == other)


def _stack_infos(infos: dict[str, np.ndarray]) -> dict[str, Any]:
    """Gymnasium's vector info layout: each key an array over bodies, with a ``_key`` mask."""
    stacked: dict[str, Any] = dict(infos)
    size = len(next(iter(infos.values())))
    mask = np.ones(size, dtype=bool)
    for key in infos:
        stacked[f"_{key}"] = mask
    return stacked
