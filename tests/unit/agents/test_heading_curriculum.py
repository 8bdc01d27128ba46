"""The heading curriculum: schedules as episode data, deterministic rollouts, stage limits."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from kutta.agents import trainer
from kutta.agents.config import config_to_toml, load_config
from kutta.agents.curriculum import HeadingCurriculum
from kutta.agents.exploration import ExplorationSettings
from kutta.agents.networks import Actor
from kutta.agents.rollout import EpisodeSpec, HeadingSchedule, rollout
from kutta.envs.spec import EnvironmentSpec
from kutta.errors import ParameterError
from kutta.frames import wrap_angle

#: float32 observations hold theta_e to about 1e-7 rad (pi * 2^-24 ~ 2e-7).
FLOAT32_ANGLE = 1e-6
#: 30 s sleigh episodes: long enough for a hold and two changes of the target.
SHORT = {"params": "low-speed", "episode_seconds": 30.0}
#: A curriculum whose episodes all change heading: steps, then ramps too, from iteration 2.
CURRICULUM = HeadingCurriculum(
    kind="mixed",
    starts=(0, 2, 4),
    max_steps=(0.0, 0.2, 0.8),
    max_rates=(0.0, 0.02, 0.1),
    segment_seconds=10.0,
    hold_seconds=5.0,
    fraction=1.0,
)


def _actor() -> dict[str, np.ndarray]:
    actor = Actor()
    actor.initialise(np.random.default_rng(1))
    return actor.numpy_state()


def test_schedule_is_piecewise_linear() -> None:
    schedule = HeadingSchedule((0.0, 10.0, 20.0), (0.0, 0.5, -0.2), (0.0, 0.1, 0.0))
    values = schedule.values(np.array([0.0, 9.9, 10.0, 15.0, 20.0, 50.0]))
    np.testing.assert_allclose(values, [0.0, 0.0, 0.5, 1.0, -0.2, -0.2], atol=1e-15)


@pytest.mark.parametrize(
    ("times", "headings", "rates", "message"),
    [
        ((0.0, 5.0), (0.0,), (0.0,), "as many times, headings and rates"),
        ((1.0,), (0.0,), (0.0,), "must start at 0"),
        ((0.0, 5.0, 5.0), (0.0, 0.1, 0.2), (0.0, 0.0, 0.0), "increase strictly"),
        ((0.0,), (math.nan,), (0.0,), "must be finite"),
    ],
)
def test_bad_schedules_are_refused(
    times: tuple[float, ...], headings: tuple[float, ...], rates: tuple[float, ...], message: str
) -> None:
    with pytest.raises(ParameterError, match=message):
        HeadingSchedule(times, headings, rates)


def test_stage_limits_grow_and_bound_the_draws() -> None:
    assert [CURRICULUM.limits(i) for i in (0, 1, 2, 3, 4, 99)] == [
        (0.0, 0.0),
        (0.0, 0.0),
        (0.2, 0.02),
        (0.2, 0.02),
        (0.8, 0.1),
        (0.8, 0.1),
    ]
    assert CURRICULUM.draw(0, seed=5, seconds=30.0) is None  # stage 0: no heading changes
    for iteration in (2, 4):
        largest_step, largest_rate = CURRICULUM.limits(iteration)
        for seed in range(20):
            schedule = CURRICULUM.draw(iteration, seed, seconds=30.0)
            assert schedule is not None
            assert schedule.times == (0.0, 5.0, 15.0, 25.0)
            assert schedule.headings[0] == schedule.rates[0] == 0.0  # the hold
            assert max(abs(r) for r in schedule.rates) <= largest_rate
            ends = schedule.values(np.array(schedule.times[1:]) - 1e-9)
            steps = np.abs(np.array(schedule.headings[1:]) - ends)
            assert np.all(steps <= largest_step + 1e-9)
    later = [CURRICULUM.draw(4, seed, 30.0) for seed in range(20)]
    assert max(max(abs(r) for r in s.rates) for s in later if s) > 0.02  # grew past stage 1


def test_draws_are_a_function_of_iteration_and_seed() -> None:
    assert CURRICULUM.draw(3, 7, 30.0) == CURRICULUM.draw(3, 7, 30.0)
    assert CURRICULUM.draw(3, 7, 30.0) != CURRICULUM.draw(3, 8, 30.0)
    assert HeadingCurriculum().draw(10_000, 7, 30.0) is None  # the default draws nothing
    half = HeadingCurriculum("steps", (0,), (0.5,), (0.0,), fraction=0.5)
    drawn = sum(half.draw(0, seed, 30.0) is not None for seed in range(200))
    assert 70 < drawn < 130  # binomial(200, 0.5): 100 +- 3.5 sigma


def test_rollout_follows_the_schedule_and_ignores_batching() -> None:
    weights = _actor()
    explore = ExplorationSettings("epsilon-greedy", 0.2, 3.0)
    specs = [
        EpisodeSpec(
            seed=s,
            u_target=1.0,
            theta_target=0.3,
            exploration=explore,
            heading=CURRICULUM.draw(4, s, 30.0),
        )
        for s in (1, 2)
    ]
    specs.append(EpisodeSpec(seed=3, u_target=1.2, exploration=explore))  # constant heading
    together = rollout(weights, EnvironmentSpec.sleigh(**SHORT), specs)
    again = rollout(weights, EnvironmentSpec.sleigh(**SHORT), specs)
    alone = rollout(weights, EnvironmentSpec.sleigh(**SHORT), specs[1:2])
    single = [rollout(weights, EnvironmentSpec.sleigh(**SHORT), [s])[0] for s in specs]
    np.testing.assert_array_equal(together[0].observations, again[0].observations)
    np.testing.assert_array_equal(together[1].observations, alone[0].observations)
    np.testing.assert_array_equal(together[1].actions, alone[0].actions)
    for batched, sequential in zip(together, single, strict=True):
        np.testing.assert_array_equal(batched.observations, sequential.observations)
        np.testing.assert_array_equal(batched.actions, sequential.actions)
    for spec, trajectory in zip(specs, together, strict=True):
        times = trajectory.infos["time"]
        offset = np.zeros(times.size) if spec.heading is None else spec.heading.values(times)
        expected = wrap_angle(spec.theta_target + offset - trajectory.infos["theta"])
        np.testing.assert_allclose(trajectory.observations[:, 2], expected, atol=FLOAT32_ANGLE)
    schedule = specs[0].heading
    assert schedule is not None
    assert np.ptp(schedule.values(together[0].infos["time"])) > 0.1


def test_config_round_trip_and_refusals(tmp_path: Path) -> None:
    overrides = [
        "heading_curriculum.kind=ramps",
        "heading_curriculum.starts=[0, 50]",
        "heading_curriculum.max_steps=[0.0, 0.5]",
        "heading_curriculum.max_rates=[0.01, 0.05]",
    ]
    config = load_config("surrogate-dpg", None, overrides)
    assert config.heading_curriculum.limits(60) == (0.5, 0.05)
    file = tmp_path / "config.toml"
    file.write_text(config_to_toml(config))
    assert load_config("surrogate-dpg", file) == config
    for bad, message in [
        ("heading_curriculum.kind=spiral", "kind must be one of none, steps, ramps, mixed"),
        ("heading_curriculum.max_steps=[4.0]", "max_steps must lie in \\[0, pi\\]"),
        ("heading_curriculum.fraction=1.5", "fraction must lie in \\[0, 1\\]"),
        ("heading_curriculum.starts=[0, 5]", "must be non-empty lists of one length"),
    ]:
        with pytest.raises(ParameterError, match=message):
            load_config("surrogate-dpg", None, [bad])


def test_trainer_draws_schedules_deterministically(tmp_path: Path) -> None:
    tiny = [
        "iterations=3",
        "trajectories_per_iteration=2",
        "updates_per_iteration=1",
        "dpg.sample_size=100",
        "environment.episode_seconds=30.0",
        "evaluate_every=0",
        "init.actor=random",
        "tensorboard=false",
        "progress_bar=false",
        "heading_curriculum.kind=mixed",
        "heading_curriculum.starts=[0, 1]",
        "heading_curriculum.max_steps=[0.0, 0.8]",
        "heading_curriculum.max_rates=[0.0, 0.1]",
        "heading_curriculum.fraction=1.0",
        "heading_curriculum.hold_seconds=5.0",
        "heading_curriculum.segment_seconds=10.0",
    ]
    with_headings = load_config("surrogate-dpg", None, tiny)
    without = load_config("surrogate-dpg", None, [*tiny, "heading_curriculum.kind=none"])
    runs = {}
    for name, config in (("a", with_headings), ("b", with_headings), ("none", without)):
        trainer.train(config, tmp_path / name)
        runs[name] = (tmp_path / name / "metrics.csv").read_text().splitlines()
    header = runs["a"][0].split(",")
    assert {"heading_step_max", "heading_rate_max"} <= set(header)
    assert "heading_step_max" not in runs["none"][0]
    timing = [header.index(c) for c in trainer.TIME_COLUMNS]

    def untimed(lines: list[str]) -> list[list[str]]:
        return [[v for k, v in enumerate(line.split(",")) if k not in timing] for line in lines]

    assert untimed(runs["a"]) == untimed(runs["b"])
    rewards = [line.split(",")[header.index("episode_reward")] for line in runs["a"][1:]]
    plain = runs["none"][0].split(",").index("episode_reward")
    baseline = [line.split(",")[plain] for line in runs["none"][1:]]
    assert rewards[0] == baseline[0]  # iteration 0: stage without heading changes
    assert rewards[1:] != baseline[1:]  # the schedules change the episodes from iteration 1
