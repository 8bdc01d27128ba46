"""The tuned gait: its table, its JSON file, and the search that fills it."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from kutta.envs.spec import EnvironmentSpec
from kutta.errors import ParameterError
from kutta.experiments.controller_grid import PAPER_REWARD, EvaluationGrid, evaluate_grid
from kutta.experiments.gait import (
    GaitSearchSettings,
    GaitTable,
    SineGaits,
    TunedGait,
    coarse_then_refine,
    load_gait,
    save_gait,
    search_gait,
    write_search,
)

TABLE = GaitTable((0.5, 1.0, 2.0), (1.0, 2.0, 4.0), (2.0, 3.0, 5.0), (0.5, 1.0, 0.0))
#: The compass search halves its steps down to this after 12 rounds from 0.5.
RESOLUTION = 0.5 / 2**6


def test_the_table_interpolates_and_holds_its_ends() -> None:
    amplitude, frequency, gain = TABLE.parameters(np.array([0.2, 0.75, 1.5, 2.0, 3.0]))
    np.testing.assert_allclose(amplitude, [1.0, 1.5, 3.0, 4.0, 4.0])
    np.testing.assert_allclose(frequency, [2.0, 2.5, 4.0, 5.0, 5.0])
    np.testing.assert_allclose(gain, [0.5, 0.75, 0.5, 0.0, 0.0])
    nearest = dataclasses.replace(TABLE, between=("linear", "nearest"))
    amplitude, _, _ = nearest.parameters(np.array([0.75, 1.4, 1.5, 1.6, 2.5]))
    np.testing.assert_allclose(amplitude, [1.5, 2.0, 2.0, 4.0, 4.0])  # midpoint: lower row


def test_the_gait_is_a_sine_plus_heading_feedback() -> None:
    gait = TunedGait(TABLE, "g")
    observations = np.array([[0.3, 0.5], [-0.2, 2.0]])  # (theta_e, u_t)
    time = 7.3
    expected = [
        1.0 * math.sin(2.0 * time) + 0.5 * 0.3,
        4.0 * math.sin(5.0 * time) + 0.0 * -0.2,
    ]
    np.testing.assert_allclose(gait.torque(observations, time), expected, rtol=1e-15)
    fixed = SineGaits(np.array([1.0, 4.0]), np.array([2.0, 5.0]), np.array([0.5, 0.0]))
    np.testing.assert_array_equal(fixed.torque(observations[:, :1], time), expected)
    with pytest.raises(ParameterError, match="holds 2 gaits, not 3"):
        fixed.reset(3)


def test_the_gait_file_round_trips(tmp_path: Path) -> None:
    table = dataclasses.replace(TABLE, between=("nearest", "linear"))
    save_gait(tmp_path / "gait.json", TunedGait(table, "mine"), {"episodes": 3})
    loaded = load_gait(tmp_path / "gait.json")
    assert loaded.name == "mine"
    assert loaded.table == table
    observations = np.random.default_rng(1).uniform(0.0, 2.5, (9, 2))
    np.testing.assert_array_equal(
        loaded.torque(observations, 3.2), TunedGait(table).torque(observations, 3.2)
    )
    assert json.loads((tmp_path / "gait.json").read_text())["search"] == {"episodes": 3}


def test_damaged_gait_files_are_refused(tmp_path: Path) -> None:
    good = json.loads(json.dumps({"kind": "kutta.sine-gait", "format": 1, "table": {}}))
    good["table"] = TABLE.to_dict()
    cases = {
        "missing.json": None,
        "text.json": "not json",
        "kind.json": {**good, "kind": "other"},
        "columns.json": {**good, "table": {k: v for k, v in good["table"].items() if k != "gain"}},
        "extra.json": {**good, "table": {**good["table"], "phase": [0, 0, 0]}},
        "lengths.json": {**good, "table": {**good["table"], "gain": [1.0]}},
        "order.json": {**good, "table": {**good["table"], "u_target": [1.0, 0.5, 2.0]}},
        "negative.json": {**good, "table": {**good["table"], "amplitude": [-1, 1, 1]}},
        "mode.json": {**good, "table": {**good["table"], "between": ["cubic", "linear"]}},
    }
    messages = {
        "missing.json": "does not exist",
        "text.json": "cannot read the gait file",
        "kind.json": "not a kutta gait file",
        "columns.json": "lacks gain",
        "extra.json": "unknown gait table column",
        "lengths.json": "same number",
        "order.json": "increase strictly",
        "negative.json": "amplitudes must be >= 0",
        "mode.json": "linear, nearest",
    }
    for name, content in cases.items():
        path = tmp_path / name
        if isinstance(content, str):
            path.write_text(content)
        elif content is not None:
            path.write_text(json.dumps(content))
        with pytest.raises(ParameterError, match=messages[name]):
            load_gait(path)
    with pytest.raises(ParameterError, match="is a directory"):
        load_gait(tmp_path)


def test_coarse_then_refine_finds_a_known_optimum_off_the_grid() -> None:
    optimum = np.array([[1.3, 2.7, 0.45], [3.1, 0.6, 1.9]])  # two problems
    calls = []

    def objective(points: np.ndarray) -> np.ndarray:
        calls.append(points.shape)
        return -np.sum((points - optimum[:, None, :]) ** 2 * [1.0, 2.0, 0.5], axis=2)

    axes = ((0.0, 1.0, 2.0, 3.0, 4.0), (0.0, 1.0, 2.0, 3.0), (0.0, 1.0, 2.0))
    found = coarse_then_refine(objective, 2, axes, (0, 0, 0), (4, 4, 4), (0.5, 0.5, 0.5), 12)
    np.testing.assert_allclose(found.coarse, [[1.0, 3.0, 0.0], [3.0, 1.0, 2.0]])
    np.testing.assert_allclose(found.best, optimum, atol=RESOLUTION)
    assert np.all(found.values >= found.coarse_values)
    assert found.points == 5 * 4 * 3 + 12 * 26
    assert calls[0] == (2, 60, 3)
    assert all(shape == (2, 26, 3) for shape in calls[1:])


def test_the_compass_search_stays_within_its_bounds() -> None:
    def objective(points: np.ndarray) -> np.ndarray:
        return points.sum(axis=2)  # best at the upper corner

    found = coarse_then_refine(
        objective, 1, ((0.0, 1.0),) * 3, (0, 0, 0), (1.5, 2, 3), (1, 1, 1), 6
    )
    np.testing.assert_allclose(found.best, [[1.5, 2.0, 3.0]])


def test_the_search_finds_no_stroke_when_the_target_is_rest() -> None:
    """At u_t -> 0 from rest, any stroke moves the sleigh away from the target: the best
    gait has A = 0, and its reward is eq. (13) at rest."""
    spec = EnvironmentSpec.sleigh("low-speed")
    settings = GaitSearchSettings(
        targets=(0.01,),
        amplitudes=(0.0, 1.0, 2.0),
        frequencies=(1.0, 3.0),
        gains=(0.0, 1.0),
        rounds=2,
        episodes=((0, 0.0),),
        episode_seconds=5.0,
        step_time=2.0,
        initial_spread=(0.0, 0.0, 0.0),
    )
    result = search_gait(spec, settings)
    assert result.gait.table.amplitude == (0.0,)
    at_rest = -(PAPER_REWARD.speed_squared * 0.01**2 + PAPER_REWARD.speed_absolute * 0.01)
    assert result.refinement.values[0] == pytest.approx(at_rest, abs=1e-15)
    assert result.episodes == 3 * 2 * 2 + 2 * 26
    assert result.describe()["targets"][0]["reward_per_step"] == result.refinement.values[0]


def test_a_searched_gait_is_saved_and_runs_on_a_grid(tmp_path: Path) -> None:
    spec = EnvironmentSpec.sleigh("low-speed")
    settings = GaitSearchSettings(
        targets=(0.8, 1.6),
        amplitudes=(1.0, 3.0),
        frequencies=(2.0, 4.0),
        gains=(0.5,),
        rounds=1,
        episodes=((7, 0.0), (7, 0.5)),
        episode_seconds=20.0,
        step_time=10.0,
    )
    result = search_gait(spec, settings)
    assert result.episodes == (2 * 2 * 1 + 26) * 2 * 2 + 1 * 3 * 2
    assert len(result.midpoints) == 1
    assert result.midpoints[0]["u_target"] == pytest.approx(1.2)
    assert result.gait.table.between == (result.midpoints[0]["mode"],)
    path = write_search(result, tmp_path / "search")
    loaded = load_gait(path)
    assert loaded.table == result.gait.table
    stored = json.loads(path.read_text())["search"]
    assert stored["episodes"] == result.episodes
    assert stored["wall_seconds"] > 0.0
    grid = EvaluationGrid(
        speeds=(1.6,), heading_steps=(), seeds=(7,), episode_seconds=20.0, transient=5.0
    )
    evaluated = evaluate_grid(loaded, spec, grid)
    # u_t = 1.6 (float32 in the observation: just above the last row) runs that row, from
    # the start of the first training episode: the same episode, bit for bit.
    assert evaluated.episodes[0].reward_per_step == _training_reward(result, 1)


def _training_reward(result: object, row: int) -> float:
    """Reward per step of a tuned row's first training episode, rerun alone."""
    from kutta.experiments.controller_grid import (
        GridCase,
        GridEpisode,
        grid_environment,
        initial_state,
        run_batch,
    )
    from kutta.experiments.gait import GaitSearchResult, _reward_per_step

    assert isinstance(result, GaitSearchResult)
    settings = result.settings
    seed, _ = settings.episodes[0]
    u = settings.targets[row]
    episode = GridEpisode(GridCase(u), seed, initial_state(seed, settings.initial_spread))
    spec = grid_environment(
        EnvironmentSpec.sleigh("low-speed"), ("theta_e",), settings.episode_seconds
    )
    a, w, k = result.refinement.best[row]
    record = run_batch(SineGaits([a], [w], [k]), spec, [episode], settings.step_time)
    return float(_reward_per_step(record, [episode])[0])


def test_bad_search_settings_are_refused() -> None:
    for bad, message in (
        ({"targets": ()}, "one or more speeds"),
        ({"targets": (0.5, 0.5)}, "must not repeat"),
        ({"targets": (11.0,)}, "one or more speeds"),
        ({"frequencies": (0.0,)}, "frequencies > 0"),
        ({"lower": (0.0, 0.0, 0.0)}, "0 < w"),
        ({"steps": (0.5, 0.0, 0.5)}, "steps must be > 0"),
        ({"rounds": -1}, "rounds must be"),
        ({"episodes": ()}, "at least one training episode"),
        ({"episodes": ((1, 4.0),)}, "heading step must lie"),
        ({"step_time": 200.0}, "step_time must lie"),
    ):
        with pytest.raises(ParameterError, match=message):
            GaitSearchSettings(**bad)  # type: ignore[arg-type]
