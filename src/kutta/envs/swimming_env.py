"""A Gymnasium environment of the swimming task over any single-body backend."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces

from kutta.envs.backend import Backend
from kutta.envs.disturbances import WrapperSettings
from kutta.envs.runner import RunnerAccess, TaskRunner
from kutta.envs.task import TaskConfig, observation_bounds
from kutta.errors import ParameterError

RENDER_MODES = ("rgb_array",)


class SwimmingEnv(RunnerAccess, gymnasium.Env[np.ndarray, np.ndarray]):
    """The task of :mod:`kutta.envs.task` for one body; subclasses choose the backend.

    ``set_targets`` changes u_t and theta_target mid-episode (used for path tracking);
    ``u_target_range`` is a settable attribute, so a curriculum reaches it through vector
    environments with ``envs.call("set_u_target_range", 0.8, 1.2)``.

    ``wrappers`` (the schema of :func:`kutta.envs.wrappers.apply_wrappers`) disturbs the
    body inside the task, drawing from ``np_random`` as the Gymnasium wrappers of the same
    settings do (the same episode for the same seed), while the environment stays a
    :class:`SwimmingEnv` (``set_targets`` keeps working).
    """

    metadata: dict[str, Any] = {"render_modes": list(RENDER_MODES), "render_fps": 10}  # noqa: RUF012

    def __init__(
        self,
        backend: Backend,
        config: TaskConfig,
        render_mode: str | None = None,
        wrappers: object = None,
    ) -> None:
        if backend.batch_size != 1:
            raise ParameterError(
                f"a single environment needs batch_size 1, got {backend.batch_size}"
            )
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ParameterError(
                f"render_mode must be None or one of {RENDER_MODES}, got {render_mode!r}"
            )
        self.config = config
        self.render_mode = render_mode
        settings = WrapperSettings.resolve(wrappers)
        self._runner = TaskRunner(backend, config, wrappers=settings)
        low, high = observation_bounds(config.observations)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self._track: list[tuple[float, float]] = []

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        generators = None if self._runner.wrappers is None else [self.np_random]
        observation, infos = self._runner.reset(self.np_random, options, generators)
        info = _first(infos)
        self._track = [(info["x"], info["y"])]
        return observation[0], info

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        observation, reward, _, truncated, infos = self._runner.step(action)
        info = _first(infos)
        self._track.append((info["x"], info["y"]))
        # The episode ends only by its time limit: never a terminal state.
        return observation[0], float(reward[0]), False, truncated, info

    def set_targets(
        self, u_target: float | None = None, theta_target: float | None = None
    ) -> np.ndarray:
        """Change the targets mid-episode; returns the updated observation."""
        observation: np.ndarray = self._runner.set_targets(u_target, theta_target)[0]
        return observation

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        from kutta.plotting.render import render_frame  # matplotlib only when rendering

        return render_frame(
            track=np.asarray(self._track),
            outline=self.backend.outline(0),
            wake=self.backend.wake(0),
            title=f"t = {self._runner.time:.1f} s",
        )


class EnvCreator:
    """An environment class with the ``wrappers`` keyword, as a Gymnasium entry point.

    ``EnvCreator(SwimmerEnv)(wrappers={...}, **kwargs)`` is
    ``apply_wrappers(SwimmerEnv(**kwargs), wrappers)``; ``metadata`` is the class's, so
    ``gymnasium.make`` still sees its render modes.
    """

    def __init__(self, cls: type[SwimmingEnv]) -> None:
        self.cls = cls
        self.metadata = cls.metadata

    def __call__(self, wrappers: object = None, **kwargs: Any) -> gymnasium.Env[Any, Any]:
        from kutta.envs.wrappers import apply_wrappers

        return apply_wrappers(self.cls(**kwargs), wrappers)


def _first(infos: dict[str, np.ndarray]) -> dict[str, Any]:
    """The info of body 0 as plain Python values (scalars, or lists for vector entries)."""
    return {
        key: value[0].item() if value[0].ndim == 0 else value[0].tolist()
        for key, value in infos.items()
    }
