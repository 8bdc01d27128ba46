"""The paper's curriculum RL: networks, buffer, exploration, DPG, pre-training, training.

Arrows run one way: agents import environments and physics; nothing below imports agents.
"""

from kutta.agents.buffer import ReplayBuffer
from kutta.agents.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from kutta.agents.config import STAGES, TrainConfig, config_to_toml, load_config
from kutta.agents.curriculum import Curriculum
from kutta.agents.dpg import DPGSettings, Learner, UpdateResult, update
from kutta.agents.exploration import ExplorationSettings
from kutta.agents.fitting import AdamSettings, AdamState, FittedNetwork, fit
from kutta.agents.networks import Actor, Critic, attenuate, numpy_forward, raw_to_env_action
from kutta.agents.pretrain import PretrainResult, PretrainSettings, pretrain
from kutta.agents.rollout import EpisodeSpec, Trajectory, rollout
from kutta.agents.trainer import TrainResult, train
from kutta.envs.spec import EnvironmentSpec

__all__ = [
    "STAGES",
    "Actor",
    "AdamSettings",
    "AdamState",
    "Checkpoint",
    "Critic",
    "Curriculum",
    "DPGSettings",
    "EnvironmentSpec",
    "EpisodeSpec",
    "ExplorationSettings",
    "FittedNetwork",
    "Learner",
    "PretrainResult",
    "PretrainSettings",
    "ReplayBuffer",
    "TrainConfig",
    "TrainResult",
    "Trajectory",
    "UpdateResult",
    "attenuate",
    "config_to_toml",
    "fit",
    "load_checkpoint",
    "load_config",
    "numpy_forward",
    "pretrain",
    "raw_to_env_action",
    "rollout",
    "save_checkpoint",
    "train",
    "update",
]
