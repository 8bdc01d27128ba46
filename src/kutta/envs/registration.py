"""Registration of kutta's Gymnasium environments (called on ``import kutta``)."""

from __future__ import annotations

import gymnasium


def register_envs() -> None:
    """Register ``kutta/Sleigh-v0`` and ``kutta/Swimmer-v0`` (idempotent)."""
    if "kutta/Sleigh-v0" not in gymnasium.registry:
        gymnasium.register(
            id="kutta/Sleigh-v0",
            entry_point="kutta.envs.sleigh_env:SleighEnv",
            vector_entry_point="kutta.envs.sleigh_env:SleighVectorEnv",
            # The episode length is the environment's own (episode_seconds / dt), so
            # that changing dt or episode_seconds keeps the time-limit consistent.
        )
    if "kutta/Swimmer-v0" not in gymnasium.registry:
        gymnasium.register(
            id="kutta/Swimmer-v0",
            entry_point="kutta.envs.swimmer_env:SwimmerEnv",
        )
