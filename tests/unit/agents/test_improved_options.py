"""The options of kutta's improved controller (deviations 45), each off by default.

The undershoot term of the reward, the previous torque in the observation and the target
networks of eq. (15): their checks, what each changes, and that a run keeping target
networks resumes to the uninterrupted run.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from kutta.agents import trainer
from kutta.agents.buffer import ReplayBuffer
from kutta.agents.config import load_config
from kutta.agents.dpg import DPGSettings, Learner, update
from kutta.agents.fitting import AdamSettings
from kutta.agents.networks import Actor, Critic
from kutta.envs.sleigh_env import SleighEnv
from kutta.envs.task import RewardWeights, TaskConfig, tracking_reward
from kutta.errors import ParameterError

#: Round-off of a handful of float64 operations.
ROUND_OFF = 1e-12
#: The layout with the previous torque last.
WITH_TORQUE = ("u", "omega", "theta_e", "u_t", "previous_torque")
CONFIGS = Path(__file__).resolve().parents[3] / "configs"


def test_the_undershoot_weight_is_checked() -> None:
    with pytest.raises(ParameterError, match=r"reward\.speed_undershoot"):
        RewardWeights(speed_undershoot=-0.5)
    with pytest.raises(ParameterError, match="speed_undershoot"):  # listed among the allowed
        RewardWeights.resolve({"speed_under": 1.0})
    with pytest.raises(ParameterError, match=r"speed_undershoot"):
        load_config(
            "surrogate-dpg", None, ["environment.reward.speed_undershoot=-1"]
        ).environment.spec()


def test_the_undershoot_term_charges_only_a_speed_below_the_target() -> None:
    weights = RewardWeights(speed_undershoot=2.0)
    u, u_t, theta = np.array([0.5, 1.5]), 1.0, np.array([0.2, -0.2])
    got = tracking_reward(u, u_t, theta, weights)
    paper = tracking_reward(u, u_t, theta, RewardWeights())
    # eq. (13) at the two states: 0.25 + 0.1 + 0.02 + 0.02 each (|u - u_t| = 0.5)
    np.testing.assert_allclose(paper, [-0.39, -0.39], atol=ROUND_OFF)
    np.testing.assert_allclose(got, [-0.39 - 2.0 * 0.5, -0.39], atol=ROUND_OFF)
    zero = tracking_reward(u, u_t, theta, RewardWeights(speed_undershoot=0.0))
    np.testing.assert_array_equal(zero, paper)


def test_the_sleigh_env_pays_the_undershoot_term() -> None:
    reward = {"speed_undershoot": 1.0}
    env, paper = SleighEnv(reward=reward), SleighEnv()
    for e in (env, paper):
        e.reset(seed=0, options={"u_target": 2.0})
    _, with_term, *_ = env.step(np.array([0.3]))
    _, without, *_ = paper.step(np.array([0.3]))
    u = float(env.unwrapped.backend.kinematics()[0, 0])  # type: ignore[attr-defined]
    assert u < 2.0
    assert with_term == pytest.approx(without - (2.0 - u), abs=ROUND_OFF)


def test_the_previous_torque_is_observed_after_each_step() -> None:
    env = SleighEnv(observations=WITH_TORQUE)
    observation, _ = env.reset(seed=1, options={"u_target": 1.0})
    assert observation[4] == 0.0  # nothing applied yet
    for action, torque in ((0.5, 2.0), (-0.25, -1.0), (1.7, 4.0)):  # the last one clipped
        observation, *_ = env.step(np.array([action]))
        assert observation[4] == np.float32(torque)
    observation, _ = env.reset(seed=1)
    assert observation[4] == 0.0


def test_the_previous_torque_is_the_applied_one_and_not_noisy() -> None:
    wrappers = {"latency": 1, "noise": 0.1}
    env = SleighEnv(observations=WITH_TORQUE, wrappers=wrappers)
    env.reset(seed=2)
    first, *_ = env.step(np.array([0.5]))
    second, *_ = env.step(np.array([0.0]))
    assert first[4] == 0.0  # the latency's queue applied zero first
    assert second[4] == np.float32(2.0)  # then the action given one step before


def test_the_previous_torque_is_refused_nowhere_and_named_in_errors() -> None:
    assert TaskConfig(observations=WITH_TORQUE).observations == WITH_TORQUE
    with pytest.raises(ParameterError, match="previous_torque"):  # listed among the allowed
        TaskConfig(observations=("u", "previous_action"))


def test_the_target_rate_is_checked() -> None:
    for bad in (0.0, -0.1, 1.5):
        with pytest.raises(ParameterError, match=r"dpg\.target_rate"):
            DPGSettings(target_rate=bad)
    assert not DPGSettings().uses_targets
    assert DPGSettings(target_rate=0.2).uses_targets


def _buffer(rng: np.random.Generator) -> ReplayBuffer:
    buffer = ReplayBuffer(200)
    buffer.add(
        rng.normal(size=(120, 4)).astype(np.float32),
        rng.normal(size=(120, 1)),
        rng.normal(size=120),
        rng.normal(size=(120, 4)).astype(np.float32),
        np.zeros(120, dtype=bool),
    )
    return buffer


def _learner(seed: int) -> Learner:
    init = np.random.default_rng(seed)
    actor, critic = Actor(), Critic()
    actor.initialise(init)
    critic.initialise(init)
    return Learner.create(actor, critic, AdamSettings())


def test_the_target_networks_lag_the_learner_by_polyak_averaging() -> None:
    rng = np.random.default_rng(3)
    buffer = _buffer(rng)
    learner = _learner(4)
    settings = DPGSettings(sample_size=100, target_rate=0.1, precision="float64")
    start = [n.flat_parameters() for n in (learner.actor.network, learner.critic.network)]
    update(learner, buffer, rng, settings, alpha=0.01)
    assert learner.target_actor is not None
    assert learner.target_critic is not None
    targets = (learner.target_actor, learner.target_critic)
    learned = [n.flat_parameters() for n in (learner.actor.network, learner.critic.network)]
    for target, before, after in zip(targets, start, learned, strict=True):
        assert not np.array_equal(before, after)
        np.testing.assert_allclose(
            target.flat_parameters(), 0.1 * after + 0.9 * before, rtol=0, atol=ROUND_OFF
        )
    previous = [t.flat_parameters() for t in targets]
    update(learner, buffer, rng, settings, alpha=0.01)
    learned = [n.flat_parameters() for n in (learner.actor.network, learner.critic.network)]
    for target, before, after in zip(targets, previous, learned, strict=True):
        np.testing.assert_allclose(
            target.flat_parameters(), 0.1 * after + 0.9 * before, rtol=0, atol=ROUND_OFF
        )


def test_the_targets_bootstrap_from_the_target_networks() -> None:
    """The second update differs from the paper's once targets and learner part."""
    runs = []
    for rate in (1.0, 0.1):
        rng = np.random.default_rng(5)
        buffer = _buffer(rng)
        learner = _learner(6)
        settings = DPGSettings(sample_size=100, target_rate=rate, precision="float64")
        first = update(learner, buffer, rng, settings, alpha=0.01)
        second = update(learner, buffer, rng, settings, alpha=0.01)
        runs.append((first, second, learner))
    (paper_first, paper_second, paper), (lag_first, lag_second, _) = runs
    assert paper.target_actor is None
    assert paper.target_critic is None
    assert lag_first == paper_first  # the copies equal the learner at the first update
    assert lag_second.critic_loss != paper_second.critic_loss


#: A run small enough for a unit test (as test_trainer's), with target networks.
TINY = [
    "iterations=4",
    "trajectories_per_iteration=2",
    "updates_per_iteration=2",
    "dpg.sample_size=100",
    "dpg.target_rate=0.3",
    "environment.episode_seconds=10.0",
    "environment.reward.speed_undershoot=1.0",
    'environment.observations=["u", "omega", "theta_e", "u_t", "previous_torque"]',
    "checkpoint_every=2",
    "evaluate_every=0",
    "init.actor=random",
    "tensorboard=false",
    "progress_bar=false",
    "curriculum.actor_freeze_iterations=1",
]


def test_a_run_with_every_option_resumes_to_the_uninterrupted_run(
    tmp_path: Path, killed_and_resumed: Callable[..., None]
) -> None:
    config = load_config("surrogate-dpg", None, TINY)
    trainer.train(config, tmp_path / "whole")
    killed_and_resumed(config, tmp_path / "killed", None)
    whole = (tmp_path / "whole" / "metrics.csv").read_text().splitlines()
    killed = (tmp_path / "killed" / "metrics.csv").read_text().splitlines()
    assert [r.rsplit(",", 2)[0] for r in whole] == [r.rsplit(",", 2)[0] for r in killed]


@pytest.mark.parametrize(
    ("stage", "name", "paper"),
    [
        ("surrogate-dpg", "improved-surrogate-dpg.toml", "surrogate-dpg.toml"),
        ("surrogate-dpg", "quick-improved-surrogate-dpg.toml", "ablation-surrogate-dpg.toml"),
        ("transfer", "improved-transfer.toml", "transfer.toml"),
    ],
)
def test_an_improved_config_is_its_paper_config_with_the_options(
    stage: str, name: str, paper: str
) -> None:
    from kutta.experiments.stages import IMPROVED_REWARD

    improved = load_config(stage, CONFIGS / name)
    baseline = load_config(stage, CONFIGS / paper)
    reward = improved.environment.spec().task.reward
    assert reward.speed_undershoot > 0.0
    assert reward.heading_squared > RewardWeights().heading_squared
    assert dict(improved.environment.reward) == IMPROVED_REWARD  # what reproduce trains
    assert baseline.environment.reward == {}
    init = improved.init
    if stage == "transfer":  # it starts from the improved surrogate run, not the paper's
        assert "improved-surrogate-dpg" in init.checkpoint
        init = dataclasses.replace(init, checkpoint=baseline.init.checkpoint)
    undone = dataclasses.replace(
        improved, environment=dataclasses.replace(improved.environment, reward={}), init=init
    )
    assert undone == baseline  # nothing else differs from the paper's algorithm
