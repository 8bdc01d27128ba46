"""Batched vector environments: B bodies stepping together in one call.

:class:`SwimmingVectorEnv` runs the task on a backend of B bodies;
:class:`~kutta.envs.sleigh_env.SleighVectorEnv` advances all its sleighs with one compiled
kernel call per step, which is what makes surrogate rollouts cheap. They follow
Gymnasium's vector API with next-step autoreset: after a sub-environment's episode ends,
its next ``step`` resets it and returns its first observation with reward 0.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from kutta.envs.backend import Backend
from kutta.envs.runner import RunnerAccess, TaskRunner
from kutta.envs.task import OBSERVATION_HIGH, OBSERVATION_LOW, TaskConfig


class SwimmingVectorEnv(
    RunnerAccess, gymnasium.vector.VectorEnv[np.ndarray, np.ndarray, np.ndarray]
):
    """The swimming task for a batch backend of B bodies (all episodes in lock step)."""

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP}  # noqa: RUF012

    def __init__(self, backend: Backend, config: TaskConfig) -> None:
        self.config = config
        self.num_envs = backend.batch_size
        self._runner = TaskRunner(backend, config)
        self.single_observation_space = spaces.Box(
            OBSERVATION_LOW, OBSERVATION_HIGH, dtype=np.float32
        )
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._needs_reset = False
        self._rng = np.random.default_rng()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset all B bodies; options as for the single env, each a number or B values."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        observation, infos = self._runner.reset(self._rng, options)
        self._needs_reset = False
        return observation, _stack_infos(infos)

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step all B bodies with (B, 1) actions in [-1, 1]."""
        size = self.num_envs
        if self._needs_reset:
            observation, infos = self._runner.reset(self._rng, None)
            self._needs_reset = False
            zeros = np.zeros(size, dtype=bool)
            return observation, np.zeros(size), zeros, zeros.copy(), _stack_infos(infos)
        observation, reward, truncated, infos = self._runner.step(actions)
        self._needs_reset = truncated
        return (
            observation,
            reward,
            np.zeros(size, dtype=bool),
            np.full(size, truncated),
            _stack_infos(infos),
        )

    def set_targets(self, u_target: object = None, theta_target: object = None) -> np.ndarray:
        """Change the targets mid-episode (numbers or B values); return (B, 4) observations."""
        return self._runner.set_targets(u_target, theta_target)


def _stack_infos(infos: dict[str, np.ndarray]) -> dict[str, Any]:
    """Gymnasium's vector info layout: each key an array over bodies, with a ``_key`` mask."""
    stacked: dict[str, Any] = dict(infos)
    size = len(next(iter(infos.values())))
    mask = np.ones(size, dtype=bool)
    for key in infos:
        stacked[f"_{key}"] = mask
    return stacked
