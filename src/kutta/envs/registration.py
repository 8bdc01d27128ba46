"""Registration of kutta's Gymnasium environments (called on ``import kutta``)."""

from __future__ import annotations

import gymnasium


def register_envs() -> None:
    """Register ``kutta/Sleigh-v0`` and ``kutta/Swimmer-v0`` (idempotent).

    The entry points take every keyword of :class:`~kutta.envs.sleigh_env.SleighEnv` /
    :class:`~kutta.envs.swimmer_env.SwimmerEnv` and ``wrappers``
    (:func:`kutta.envs.wrappers.apply_wrappers`); the vector entry points, for
    ``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``, the batched
    environments.
    """
    if "kutta/Sleigh-v0" not in gymnasium.registry:
        gymnasium.register(
            id="kutta/Sleigh-v0",
            entry_point="kutta.envs.sleigh_env:make_sleigh_env",
            vector_entry_point="kutta.envs.sleigh_env:SleighVectorEnv",
            # The episode length is the environment's own (episode_seconds / dt), so
            # that changing dt or episode_seconds keeps the time-limit consistent.
        )
    if "kutta/Swimmer-v0" not in gymnasium.registry:
        gymnasium.register(
            id="kutta/Swimmer-v0",
            entry_point="kutta.envs.swimmer_env:make_swimmer_env",
            vector_entry_point="kutta.envs.swimmer_env:SwimmerVectorEnv",
        )
