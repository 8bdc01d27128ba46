"""Gymnasium environments of the swimming task (kutta/Sleigh-v0) and their parts."""

from kutta.envs.backend import Backend, SleighBackend
from kutta.envs.sleigh_env import SleighEnv, SleighVectorEnv
from kutta.envs.swimming_env import SwimmingEnv
from kutta.envs.task import (
    OBSERVATION_FIELDS,
    RewardWeights,
    TaskConfig,
    tracking_reward,
)
from kutta.envs.vector import SwimmingVectorEnv

__all__ = [
    "OBSERVATION_FIELDS",
    "Backend",
    "RewardWeights",
    "SleighBackend",
    "SleighEnv",
    "SleighVectorEnv",
    "SwimmingEnv",
    "SwimmingVectorEnv",
    "TaskConfig",
    "tracking_reward",
]
