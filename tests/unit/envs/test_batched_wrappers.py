"""The wrappers applied to a batch (the task runner) against the Gymnasium wrappers of one env.

A vector environment built with ``wrappers=W`` and seeded with B seeds must give body b
what ``gymnasium.make(..., wrappers=W)`` reset with seed b gives: the same noise, the same
delayed torques, the same randomised body, draw for draw. The noise must also have the
deviations asked for, and the latency must delay by exactly k steps.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
import pytest

import kutta  # noqa: F401  (registers the environments)
from kutta.envs.disturbances import LatencySettings, NoiseSettings, WrapperSettings
from kutta.envs.sleigh_env import SleighVectorEnv
from kutta.envs.spec import EnvironmentSpec
from kutta.envs.swimmer_env import SwimmerVectorEnv
from kutta.errors import ParameterError
from kutta.panel.swimmer import SwimmerParams
from kutta.sleigh import SleighParams

FIVE = ("u", "omega", "theta_e", "u_t", "v")
#: Every wrapper at once: noise on some components, a delay, every body parameter drawn.
ALL = {
    "noise": {"std": {"u": 0.05, "omega": 0.1, "theta_e": 0.2, "v": 0.03}},
    "latency": 2,
    "randomize": {"mass": (0.7, 1.3), "inertia": (0.8, 1.2), "damping": (0.5, 1.5)},
}
#: Small, short swimmers: the sequences matter here, not the flow.
SWIMMER = {"panels": 24, "episode_seconds": 1.0}
SEEDS = (3, 11, 2024)


def _actions(steps: int) -> np.ndarray:
    """Open-loop actions, exact in float32 (the single env's latency queue holds float32)."""
    values = np.round(np.sin(0.7 * np.arange(steps)) * 64.0) / 64.0
    return values.astype(np.float32)


def _single(backend: str, wrappers: Any, **settings: Any) -> gymnasium.Env[Any, Any]:
    name = "kutta/Sleigh-v0" if backend == "sleigh" else "kutta/Swimmer-v0"
    extra = SWIMMER if backend == "swimmer" else {}
    return gymnasium.make(name, wrappers=wrappers, observations=FIVE, **extra, **settings)


def _vector(backend: str, wrappers: Any, size: int, **settings: Any) -> Any:
    if backend == "sleigh":
        return SleighVectorEnv(size, wrappers=wrappers, observations=FIVE, **settings)
    return SwimmerVectorEnv(size, wrappers=wrappers, observations=FIVE, **SWIMMER, **settings)


@pytest.mark.parametrize("backend", ["sleigh", "swimmer"])
@pytest.mark.parametrize(
    "wrappers",
    [ALL, {"noise": 0.02}, {"latency": 3}, {"randomize": {}}],
    ids=["all", "noise", "latency", "randomize"],
)
def test_each_body_of_a_batch_sees_what_a_single_wrapped_env_sees(
    backend: str, wrappers: dict[str, Any]
) -> None:
    batch = _vector(backend, wrappers, len(SEEDS))
    options = {"u_target": [0.8, 1.0, 1.3], "theta_target": 0.3}
    batched, _ = batch.reset(seed=list(SEEDS), options=options)
    steps = 10
    actions = _actions(steps)
    rows: list[list[tuple[Any, ...]]] = [[] for _ in SEEDS]
    for action in actions:
        observation, reward, _, _, info = batch.step(np.full((len(SEEDS), 1), action))
        for b in range(len(SEEDS)):
            rows[b].append((observation[b], reward[b], info["torque"][b]))
    for b, seed in enumerate(SEEDS):
        env = _single(backend, wrappers)
        first, info = env.reset(
            seed=seed, options={"u_target": options["u_target"][b], "theta_target": 0.3}
        )
        np.testing.assert_array_equal(first, batched[b])
        for action, (observation, reward, torque) in zip(actions, rows[b], strict=True):
            got, got_reward, *_, info = env.step(np.array([action]))
            np.testing.assert_array_equal(got, observation)
            assert got_reward == reward
            assert info["torque"] == torque
        env.close()


@pytest.mark.parametrize("backend", ["sleigh", "swimmer"])
def test_an_int_seed_seeds_body_b_with_seed_plus_b(backend: str) -> None:
    wrappers = {"noise": 0.05, "randomize": {}}
    by_int = _vector(backend, wrappers, 3)
    by_list = _vector(backend, wrappers, 3)
    first, info = by_int.reset(seed=40)
    second, again = by_list.reset(seed=[40, 41, 42])
    np.testing.assert_array_equal(first, second)
    np.testing.assert_array_equal(info["body_mass"], again["body_mass"])
    assert len(set(info["body_mass"])) == 3  # each body drew its own


@pytest.mark.parametrize("steps", [0, 1, 3])
def test_the_latency_delays_the_applied_torque_by_exactly_k_steps(steps: int) -> None:
    actions = _actions(12)
    limit = 4.0
    batch = _vector("sleigh", {"latency": steps}, 2)
    batch.reset(seed=[0, 1])
    single = _single("sleigh", {"latency": steps})
    single.reset(seed=0)
    for t, action in enumerate(actions):
        *_, info = batch.step(np.full((2, 1), action))
        *_, alone = single.step(np.array([action]))
        expected = limit * (actions[t - steps] if t >= steps else 0.0)
        np.testing.assert_array_equal(info["torque"], [expected, expected])
        assert alone["torque"] == expected
        assert alone["applied_action"] == [actions[t - steps] if t >= steps else 0.0]


def test_the_noise_has_the_deviations_asked_for_and_leaves_the_target_exact() -> None:
    deviations = {"u": 0.05, "omega": 0.2, "theta_e": 0.1, "v": 0.02}
    size, steps = 8, 400
    batch = _vector("sleigh", {"noise": {"std": deviations}}, size)
    observation, info = batch.reset(seed=list(range(size)), options={"u_target": 1.0})
    arm = SleighParams.low_speed().constraint_distance
    errors = []
    for action in _actions(steps):
        exact = np.stack(
            [info["u"], info["omega"], info["theta_error"], info["u_target"], arm * info["omega"]],
            axis=1,
        ).astype(np.float32)
        errors.append(observation.astype(np.float64) - exact)
        observation, _, _, _, info = batch.step(np.full((size, 1), action))
    noise = np.concatenate(errors)
    draws = len(noise)
    expected = np.array([deviations["u"], deviations["omega"], deviations["theta_e"], 0.0, 0.02])
    # The sample deviation of N draws is within 4 / sqrt(2 N) of the true one (relative).
    tolerance = 4.0 / np.sqrt(2.0 * draws)
    measured = noise.std(axis=0)
    np.testing.assert_allclose(measured[[0, 1, 2, 4]], expected[[0, 1, 2, 4]], rtol=tolerance)
    assert np.all(np.abs(noise.mean(axis=0)) <= 4.0 * expected / np.sqrt(draws) + 1e-7)
    assert measured[3] == 0.0  # u_t is the controller's own: exact


@pytest.mark.parametrize("backend", ["sleigh", "swimmer"])
def test_the_randomised_bodies_are_drawn_per_body_and_per_episode(backend: str) -> None:
    ranges = {"mass": (0.5, 1.5), "inertia": (0.9, 1.1), "damping": (0.8, 1.2)}
    batch = _vector(backend, {"randomize": ranges}, 4)
    _, first = batch.reset(seed=7)
    _, second = batch.reset()
    nominal = SleighParams.low_speed() if backend == "sleigh" else SwimmerParams()
    dampings = ("damping_u", "damping_omega")
    if backend == "swimmer":
        dampings = ("damping_u", "damping_v", "damping_omega")
    for info in (first, second):
        for name, (low, high) in [("mass", ranges["mass"]), ("inertia", ranges["inertia"])] + [
            (d, ranges["damping"]) for d in dampings
        ]:
            values = info[f"body_{name}"] / getattr(nominal, name)
            assert np.all((values >= low) & (values <= high)), name
            assert len(set(values)) == 4, name  # every body its own draw
    assert not np.array_equal(first["body_mass"], second["body_mass"])  # a new episode
    backend_object = batch.backend
    if backend == "swimmer":
        masses = [s.params.mass for s in backend_object.swimmers]
        np.testing.assert_array_equal(masses, second["body_mass"])


def test_the_randomised_sleigh_moves_as_its_own_parameters_say() -> None:
    """Body b of a randomised batch is a sleigh of body b's parameters, bit for bit."""
    batch = _vector("sleigh", {"randomize": {"mass": (0.5, 1.5)}}, 3)
    _, info = batch.reset(seed=5, options={"u_target": 1.0})
    torque = _actions(20)
    for action in torque:
        observation, *_ = batch.step(np.full((3, 1), action))
    for b in range(3):
        params = batch._runner.body_params[b]
        assert params.mass == info["body_mass"][b]
        alone = SleighVectorEnv(1, params=params, observations=FIVE)
        alone.reset(seed=0, options={"u_target": 1.0})
        for action in torque:
            expected, *_ = alone.step(np.full((1, 1), action))
        np.testing.assert_array_equal(observation[b], expected[0])


def test_one_definition_of_each_setting_and_its_refusals() -> None:
    settings = WrapperSettings.resolve({"noise": 0.1, "latency": 2, "randomize": None})
    assert settings is not None
    assert settings.as_dict() == {
        "randomize": {"mass": [0.9, 1.1], "inertia": [0.9, 1.1], "damping": [0.8, 1.2]},
        "latency": {"steps": 2},
        "noise": {"std": 0.1},
    }
    assert WrapperSettings.resolve(settings.as_dict()) == settings
    assert WrapperSettings.resolve({}) is None
    np.testing.assert_array_equal(NoiseSettings(0.1).deviations(FIVE), [0.1, 0.1, 0.1, 0.0, 0.1])
    cases = [
        ({"randomise": {}}, r"unknown wrapper\(s\) \['randomise'\]; allowed: randomize"),
        ({"latency": -1}, r"wrappers\.latency\.steps must be a whole number >= 0"),
        ({"latency": {"delay": 1}}, r"unknown wrappers\.latency setting\(s\) delay"),
        ({"noise": {"std": -0.1}}, r"wrappers\.noise\.std must be >= 0"),
        ({"randomize": {"mass": (0.0, 1.0)}}, r"wrappers\.randomize\.mass must be a range"),
        ({"randomize": 0.5}, r"wrappers\.randomize must be a mapping"),
    ]
    for value, message in cases:
        with pytest.raises(ParameterError, match=message):
            WrapperSettings.resolve(value)
    with pytest.raises(ParameterError, match=r"wrappers\.noise\.std: unknown observation"):
        EnvironmentSpec.sleigh(wrappers={"noise": {"std": {"force_x": 0.1}}})
    with pytest.raises(ParameterError, match="5 deviations"):
        SleighVectorEnv(2, wrappers={"noise": [0.1, 0.2]}, observations=FIVE)
    with pytest.raises(ParameterError, match=r"2 whole numbers"):
        SleighVectorEnv(2, wrappers={"noise": 0.1}).reset(seed=[1, 2, 3])
    assert LatencySettings(0).steps == 0
