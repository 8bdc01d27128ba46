"""The compiled sleigh loop against the Gymnasium vector environment, bit for bit.

:func:`~kutta.agents.rollout.sleigh_rollout` runs all steps of all episodes in one numba
kernel; :func:`~kutta.agents.rollout.env_rollout` steps ``SwimmingVectorEnv`` from Python,
as users do. Every array of every trajectory must agree exactly (``np.array_equal``, same
dtypes and shapes), over both surrogate presets, every exploration kind, heading
schedules, initial states and targets, observation layouts with the extra v and every
wrapper (noise, latency, randomised bodies), the previous torque and the undershoot term
of the reward, and so must the errors.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from kutta.agents.exploration import ExplorationSettings, draw_noise, explore
from kutta.agents.networks import Actor, numpy_forward, raw_to_env_action
from kutta.agents.rollout import (
    EpisodeSpec,
    HeadingSchedule,
    Trajectory,
    disturbance_seed,
    env_rollout,
    rollout,
    sleigh_rollout,
)
from kutta.envs.sleigh_env import SleighEnv
from kutta.envs.spec import EnvironmentSpec
from kutta.envs.task import OBSERVATION_FIELDS, tracking_reward
from kutta.errors import ParameterError, SimulationError

#: The module (``kutta.agents.rollout`` the attribute is the function).
rollout_module = importlib.import_module("kutta.agents.rollout")
#: 20 s episodes: long enough for the heading schedule's changes and the closed loop.
SECONDS = 20.0
EXPLORATIONS = (
    ExplorationSettings(),
    ExplorationSettings("gaussian", deviation=0.2),
    ExplorationSettings("none"),
    ExplorationSettings(epsilon=0.6, deviation=5.0),
)
SCHEDULE = HeadingSchedule((0.0, 4.0, 11.0), (0.0, 0.7, -0.4), (0.0, 0.05, -0.1))
#: Observation layouts: the paper's four and v, a reordered subset, the previous torque
#: among them, and the paper's own.
LAYOUTS = (
    ("u", "omega", "theta_e", "u_t", "v"),
    ("v", "theta_e", "u"),
    ("previous_torque", "u", "omega", "theta_e", "u_t", "v"),
    OBSERVATION_FIELDS,
)
#: The wrappers, alone and together.
WRAPPERS = {
    "noise": {"noise": {"std": {"u": 0.05, "theta_e": 0.3}}},
    "latency": {"latency": 3},
    "randomize": {"randomize": {"mass": (0.6, 1.4), "inertia": (0.7, 1.3), "damping": (0.5, 2)}},
    "all": {"noise": 0.04, "latency": 1, "randomize": {}},
}


def _actor(seed: int, scale: float = 1.0, inputs: int = 4) -> dict[str, np.ndarray]:
    actor = Actor(inputs)
    actor.initialise(np.random.default_rng(seed))
    return {key: scale * value for key, value in actor.numpy_state().items()}


def _episodes(rng: np.random.Generator, count: int) -> list[EpisodeSpec]:
    episodes = []
    for i in range(count):
        state = None if i % 2 else tuple(float(v) for v in rng.normal(size=5) * [0.5, 0.3, 2, 2, 5])
        episodes.append(
            EpisodeSpec(
                seed=int(rng.integers(1 << 30)),
                u_target=float(rng.uniform(0.0, 3.0)),
                theta_target=float(rng.normal() * 3.0),
                initial_state=state,  # type: ignore[arg-type]
                exploration=EXPLORATIONS[i % len(EXPLORATIONS)],
                heading=SCHEDULE if i % 3 == 1 else None,
            )
        )
    return episodes


def assert_identical(expected: list[Trajectory], got: list[Trajectory]) -> None:
    """Every array of every trajectory equal, bit for bit, with the same dtype and shape."""
    assert len(expected) == len(got)
    for want, have in zip(expected, got, strict=True):
        for name in ("observations", "actions", "rewards", "terminated", "truncated"):
            a, b = getattr(want, name), getattr(have, name)
            assert (a.dtype, a.shape) == (b.dtype, b.shape), name
            assert np.array_equal(a, b), name
        assert want.infos.keys() == have.infos.keys()
        for key, a in want.infos.items():
            b = have.infos[key]
            assert (a.dtype, a.shape) == (b.dtype, b.shape), key
            assert np.array_equal(a, b), key


@pytest.mark.parametrize("preset", ["low-speed", "high-speed"])
@pytest.mark.parametrize("seed", [0, 1])
def test_compiled_loop_matches_the_vector_env(preset: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    environment = EnvironmentSpec.sleigh(preset, episode_seconds=SECONDS)
    actor = _actor(seed, scale=float(rng.uniform(0.5, 3.0)))
    episodes = _episodes(rng, 7)
    assert_identical(
        env_rollout(actor, environment, episodes), sleigh_rollout(actor, environment, episodes)
    )


@pytest.mark.parametrize("layout", LAYOUTS, ids=["five", "three", "torque", "paper"])
@pytest.mark.parametrize("wrappers", list(WRAPPERS))
def test_compiled_loop_matches_the_vector_env_with_extras_and_wrappers(
    layout: tuple[str, ...], wrappers: str
) -> None:
    rng = np.random.default_rng(len(layout) + len(wrappers))
    environment = EnvironmentSpec.sleigh(
        "high-speed", episode_seconds=SECONDS, observations=layout, wrappers=WRAPPERS[wrappers]
    )
    actor = _actor(3, scale=2.0, inputs=len(layout))
    episodes = _episodes(rng, 5)
    expected = env_rollout(actor, environment, episodes)
    assert_identical(expected, sleigh_rollout(actor, environment, episodes))
    assert expected[0].observations.shape == (201, len(layout))
    # each trajectory depends on its own specification alone
    assert_identical(expected[3:4], sleigh_rollout(actor, environment, episodes[3:4]))


def test_an_episode_is_the_single_wrapped_env_seeded_with_its_disturbance_seed() -> None:
    """The rollout's noise, latency and body are a single env's, reset with
    ``disturbance_seed(seed)``; the actor sees the noisy observation, the reward the truth."""
    layout, wrappers = LAYOUTS[0], WRAPPERS["all"]
    environment = EnvironmentSpec.sleigh(
        episode_seconds=5.0, observations=layout, wrappers=wrappers
    )
    actor = _actor(4, inputs=5)
    spec = EpisodeSpec(seed=99, u_target=1.2, exploration=EXPLORATIONS[1])
    (trajectory,) = sleigh_rollout(actor, environment, [spec])
    env = SleighEnv(episode_seconds=5.0, observations=layout, wrappers=wrappers)
    options = {"u_target": 1.2, "theta_target": 0.0, "initial_state": np.zeros(5)}
    observation, info = env.reset(seed=disturbance_seed(99), options=options)
    noise = draw_noise(spec.exploration, spec.seed, environment.steps)
    np.testing.assert_array_equal(trajectory.observations[0], observation)
    for t in range(environment.steps):
        greedy = numpy_forward(actor, observation[None].astype(np.float64))[:, 0]
        raw = explore(
            greedy,
            noise.replace[t : t + 1],
            noise.replacement[t : t + 1],
            noise.additive[t : t + 1],
        )
        observation, reward, *_, info = env.step(raw_to_env_action(raw, 4.0))
        np.testing.assert_array_equal(trajectory.observations[t + 1], observation)
        assert trajectory.rewards[t] == reward
        assert trajectory.infos["torque"][t] == info["torque"]
        true = tracking_reward(info["u"], 1.2, info["theta_error"], environment.task.reward)
        assert reward == float(true)  # the reward is the true state's
    exact = trajectory.infos["u"].astype(np.float32)
    assert not np.array_equal(trajectory.observations[:, 0], exact)  # the actor saw noise


def test_rollout_takes_the_compiled_loop_for_the_sleigh(monkeypatch: pytest.MonkeyPatch) -> None:
    environment = EnvironmentSpec.sleigh(episode_seconds=2.0)
    episodes = _episodes(np.random.default_rng(5), 3)
    expected = env_rollout(_actor(5), environment, episodes)
    monkeypatch.setattr(rollout_module, "env_rollout", None)  # not called for the sleigh
    got = rollout(_actor(5), environment, episodes)
    assert_identical(expected, got)
    assert got[0].observations.dtype == np.float32
    assert got[0].observations.shape == (21, 4)
    assert got[0].truncated.tolist() == [False] * 19 + [True]
    assert not got[0].terminated.any()


def test_a_state_leaving_the_envelope_raises_as_the_env_does() -> None:
    # A torque bound of 1e4 spins the sleigh past |omega| = 100 within a few steps.
    environment = EnvironmentSpec.sleigh(episode_seconds=5.0, torque_limit=1e4)
    episodes = [EpisodeSpec(seed=s, u_target=1.0, exploration=EXPLORATIONS[0]) for s in range(3)]
    with pytest.raises(SimulationError) as from_env:
        env_rollout(_actor(2, scale=30.0), environment, episodes)
    with pytest.raises(SimulationError) as compiled:
        sleigh_rollout(_actor(2, scale=30.0), environment, episodes)
    assert str(compiled.value) == str(from_env.value)


def test_a_bad_initial_state_raises_as_the_env_does() -> None:
    environment = EnvironmentSpec.sleigh(episode_seconds=1.0)
    episodes = [EpisodeSpec(0, 1.0), EpisodeSpec(1, 1.0, initial_state=(500.0, 0, 0, 0, 0))]
    with pytest.raises(ParameterError, match="physical envelope") as from_env:
        env_rollout(_actor(0), environment, episodes)
    with pytest.raises(ParameterError, match="physical envelope") as compiled:
        sleigh_rollout(_actor(0), environment, episodes)
    assert str(compiled.value) == str(from_env.value)


def test_a_non_finite_action_raises_as_the_env_does() -> None:
    environment = EnvironmentSpec.sleigh(episode_seconds=1.0)
    actor = _actor(0)
    actor["layers.10.bias"] = np.array([np.nan])
    with pytest.raises(ParameterError, match="finite") as from_env:
        env_rollout(actor, environment, [EpisodeSpec(0, 1.0)])
    with pytest.raises(ParameterError, match="finite") as compiled:
        sleigh_rollout(actor, environment, [EpisodeSpec(0, 1.0)])
    assert str(compiled.value) == str(from_env.value)


def test_a_bad_target_speed_is_refused() -> None:
    environment = EnvironmentSpec.sleigh(episode_seconds=1.0)
    with pytest.raises(ParameterError, match="u_target"):
        sleigh_rollout(_actor(0), environment, [EpisodeSpec(0, 11.0)])


def test_the_swimmer_is_not_taken() -> None:
    with pytest.raises(ParameterError, match="sleigh"):
        sleigh_rollout(_actor(0), EnvironmentSpec.swimmer(), [EpisodeSpec(0, 1.0)])


def test_compiled_loop_matches_the_vector_env_with_the_undershoot_reward() -> None:
    rng = np.random.default_rng(11)
    reward = {"speed_undershoot": 1.5, "heading_absolute": 0.4}
    environment = EnvironmentSpec.sleigh("low-speed", episode_seconds=SECONDS, reward=reward)
    actor = _actor(5, scale=2.0)
    episodes = _episodes(rng, 4)
    expected = env_rollout(actor, environment, episodes)
    assert_identical(expected, sleigh_rollout(actor, environment, episodes))
    paper = sleigh_rollout(
        actor, EnvironmentSpec.sleigh("low-speed", episode_seconds=SECONDS), episodes
    )
    for with_term, without in zip(expected, paper, strict=True):  # same states, other reward
        assert np.array_equal(with_term.infos["u"], without.infos["u"])
        u, u_t = with_term.infos["u"][1:], with_term.infos["u_target"][1:]
        error = with_term.infos["theta_error"][1:]
        extra = -1.5 * np.maximum(u_t - u, 0.0) - 0.3 * np.abs(error)
        np.testing.assert_allclose(with_term.rewards - without.rewards, extra, atol=1e-12)
