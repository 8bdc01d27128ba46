"""Tracking from a checkpoint: built-in paths, progress on closed paths, the swimmer."""

from __future__ import annotations

import math
from pathlib import Path as FilePath

import numpy as np
import pytest

from kutta.agents.checkpoint import Checkpoint, save_checkpoint
from kutta.agents.networks import Actor
from kutta.agents.policy_record import policy_record
from kutta.envs import SleighEnv
from kutta.envs.spec import EnvironmentSpec
from kutta.errors import ParameterError
from kutta.experiments.track_checkpoint import (
    BUILTIN_PATHS,
    DEFAULT_SPEEDS,
    EXTRA_PATHS,
    TRACKING_PATHS,
    TrackingSettings,
    load_actor,
    parse_speeds,
    resolve_path,
    track_checkpoint,
)
from kutta.experiments.tracking_run import SpeedSchedule, track
from kutta.tracking import LEMNISCATE_PERIMETER, Path, ideal_pursuit

#: A spinning sleigh's centre stays this close to its start [BL] (measured 3.3 in 20 s).
NEAR_START = 5.0


def _spin(observation: np.ndarray) -> np.ndarray:
    """A policy of constant torque: the body spins on the spot (its centre barely moves)."""
    return np.full(1, 0.2)


def test_builtin_paths_start_at_the_origin_along_x() -> None:
    lengths = {name: make().length for name, make in TRACKING_PATHS.items()}
    assert lengths["line"] == pytest.approx(300.0)
    assert lengths["circle"] == pytest.approx(1.5 * 2 * math.pi * 30.0, rel=1e-3)  # chords
    assert lengths["square"] == pytest.approx(1.25 * 4 * 60.0, abs=1e-9)
    assert lengths["figure-eight"] == pytest.approx(LEMNISCATE_PERIMETER * 60.0, rel=1e-4)
    for name in TRACKING_PATHS:
        _, path = resolve_path(name)
        np.testing.assert_allclose(path.points[0], [0.0, 0.0], atol=1e-12)
        assert path.points[1, 0] > 0.0
        assert name in DEFAULT_SPEEDS
    # The paper's three are what `kutta reproduce` tracks; the others are beyond it.
    assert set(BUILTIN_PATHS) == {"line", "sinusoid", "circle"}
    assert set(EXTRA_PATHS) == {"square", "figure-eight"}


def test_the_square_floor_is_the_one_measured_in_the_issue() -> None:
    """The issue that asked for the floor measured, independently, a point at the reference
    speed turning instantly to pure pursuit's heading on the built-in square at d = 10:
    about 1.22 BL mean and 4.87 BL max cross-track (default speeds, 200 s, dt 0.1)."""
    _, square = resolve_path("square")
    schedule = SpeedSchedule.parse(DEFAULT_SPEEDS["square"])
    floor = ideal_pursuit(square, schedule.at, 10.0, 0.1, 200.0).metrics()
    assert floor["ideal_mean_cross_track"] == pytest.approx(1.22, abs=0.005)  # 1.216
    assert floor["ideal_max_cross_track"] == pytest.approx(4.87, abs=0.005)  # 4.871


def test_a_bad_progress_window_is_refused_by_its_flag(tmp_path: FilePath) -> None:
    with pytest.raises(ParameterError, match="--progress-window must be > 0"):
        TrackingSettings(progress_window=0.0)
    actor = Actor()
    actor.initialise(np.random.default_rng(3))
    save_checkpoint(tmp_path / "best", Checkpoint({"actor": actor.numpy_state()}, {}))
    with pytest.raises(ParameterError, match="--progress-window must be at least two control"):
        track_checkpoint(
            tmp_path / "best",
            Path.line(length=50.0),
            SpeedSchedule.parse("0:1.0"),
            TrackingSettings("sleigh", max_seconds=1.0, progress_window=0.1),
        )


def test_a_body_at_the_start_of_an_overlapping_circle_has_not_completed_it() -> None:
    """The start of a path that overlaps itself (1.5 laps) is also a point of its second
    lap: progress is sought near the pursuer's target, so a body spinning on the first
    point has completed ~0 (the nearest-point projection alone can answer 2/3)."""
    _, circle = resolve_path("circle")
    result = track(
        SleighEnv(episode_seconds=20.0),
        _spin,
        circle,
        SpeedSchedule.parse("0:1"),
        sight_horizon=10.0,
        max_seconds=20.0,
    )
    assert np.max(np.hypot(*result.position.T)) < NEAR_START
    assert result.completed * circle.length < NEAR_START


def test_speeds_and_checkpoints_are_checked(tmp_path: FilePath) -> None:
    assert parse_speeds("0:1.0,100:1.5").at(100.0) == 1.5
    with pytest.raises(ParameterError, match="--speeds '0:11'"):
        parse_speeds("0:11")
    with pytest.raises(ParameterError, match="does not exist"):
        load_actor(tmp_path / "nothing")
    save_checkpoint(tmp_path / "critic-only", Checkpoint({"critic": {}}, {}))
    with pytest.raises(ParameterError, match="holds no actor"):
        load_actor(tmp_path / "critic-only")


def test_swimmer_tracks_with_the_actor_and_records_raw_outputs(tmp_path: FilePath) -> None:
    actor = Actor()
    actor.initialise(np.random.default_rng(3))
    save_checkpoint(tmp_path / "best", Checkpoint({"actor": actor.numpy_state()}, {}))
    result = track_checkpoint(
        tmp_path / "best",
        Path.line(length=50.0),
        SpeedSchedule.parse("0:1.0"),
        TrackingSettings("swimmer", max_seconds=1.0),
    )
    assert result.t.shape == (10,)
    assert result.raw_action is not None
    assert result.raw_action.shape == (10,)
    # float32 env action: tau = 4 tanh(a / 4) to single precision.
    np.testing.assert_allclose(result.torque, 4.0 * np.tanh(result.raw_action / 4.0), atol=1e-6)
    assert np.all(np.isfinite(result.u))


def test_a_five_input_policy_tracks_on_its_recorded_layout_and_disturbances(
    tmp_path: FilePath,
) -> None:
    layout = ("u", "omega", "theta_e", "u_t", "v")
    spec = EnvironmentSpec.sleigh(
        observations=layout, wrappers={"latency": 2, "noise": {"std": {"v": 0.01}}}
    )
    actor = Actor(5)
    actor.initialise(np.random.default_rng(4))
    state = {"policy": policy_record(spec)}
    save_checkpoint(tmp_path / "best", Checkpoint({"actor": actor.numpy_state()}, state))
    result = track_checkpoint(
        tmp_path / "best",
        Path.line(length=50.0),
        SpeedSchedule.parse("0:1.0"),
        TrackingSettings(max_seconds=3.0),
    )
    assert result.raw_action is not None
    assert result.raw_action.shape == (30,)
    # the torque applied at step t is the one the actor gave two steps earlier
    given = 4.0 * np.tanh(result.raw_action / 4.0)
    np.testing.assert_array_equal(result.torque[:2], [0.0, 0.0])
    np.testing.assert_allclose(result.torque[2:], given[:-2], atol=1e-6)
