"""Closed-loop path tracking with a hand-made gait on the sleigh."""

from __future__ import annotations

import numpy as np
import pytest

from kutta.envs import SleighEnv
from kutta.errors import ParameterError
from kutta.experiments.tracking_run import SpeedSchedule, TrackingResult, track
from kutta.tracking import Path


def _sinusoidal_gait(amplitude: float, gain: float, torque_limit: float = 4.0):  # type: ignore[no-untyped-def]
    """tau = A sin t + K theta_e as an observation -> action policy with its own clock."""
    clock = {"t": 0.0}

    def policy(observation: np.ndarray) -> np.ndarray:
        tau = amplitude * np.sin(clock["t"]) + gain * float(observation[2])
        clock["t"] += 0.1
        return np.array([np.clip(tau / torque_limit, -1.0, 1.0)])

    return policy


def test_schedule_parsing_and_lookup() -> None:
    schedule = SpeedSchedule.parse("0:1.0,150:1.5")
    assert [schedule.at(t) for t in (0.0, 149.9, 150.0, 400.0)] == [1.0, 1.0, 1.5, 1.5]


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("1.0", "must be TIME:SPEED"),
        ("5:1.0", "must start at time 0"),
        ("0:1,0:2", "must increase"),
        ("0:fast", "speed in '0:fast' must be a real number"),
        ("0:-1", "speed must be >= 0"),
    ],
)
def test_bad_schedules_are_refused(spec: str, message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        SpeedSchedule.parse(spec)


def _track_line(heading: float):  # type: ignore[no-untyped-def]
    env = SleighEnv(params="high-speed", episode_seconds=200.0)
    path = Path.line(start=(0.0, 0.0), heading=heading, length=300.0)
    return track(
        env,
        _sinusoidal_gait(1.2, 0.05),
        path,
        SpeedSchedule.parse("0:1.8"),
        sight_horizon=10.0,
        max_seconds=200.0,
    )


def test_sleigh_gait_tracks_a_line_and_reports_metrics() -> None:
    result = _track_line(0.0)
    late = result.t > 100.0
    # The serpentine gait swings about the line once the start-up turn is over:
    # measured mean 1.39 BL, max 2.79 BL over t = 100-200 s.
    assert np.mean(result.cross_track[late]) < 2.0
    assert np.max(result.cross_track[late]) < 4.0
    metrics = result.metrics()
    assert metrics["fraction_completed"] > 0.6  # measured 0.737 of 300 BL in 200 s
    assert result.u_reference[0] == 1.8
    assert metrics["mean_speed_error"] == pytest.approx(np.mean(np.abs(result.u - 1.8)))


def test_results_carry_d_progress_and_the_pursuit_floor() -> None:
    result = _track_line(0.0)
    metrics = result.metrics()
    assert metrics["sight_horizon"] == 10.0
    # On a straight line the ideal pursuer stays on it: the floor is zero.
    assert metrics["ideal_mean_cross_track"] < 1e-9
    # At 1.8 BL/s it sees the end of the 300 BL line (d = 10) once past 290 BL and stops
    # after that step: within two steps (0.36 BL) past 290 BL.
    assert result.ideal is not None
    assert 290.0 < 1.8 * result.ideal.t[-1] <= 290.0 + 2 * 1.8 * 0.1 + 1e-9
    reached = metrics["ideal_fraction_completed"] * 300.0
    assert reached == pytest.approx(1.8 * result.ideal.t[-1], abs=1e-9)
    speed = result.progress_speed()
    assert speed is not None
    assert speed.speed.shape == result.t.shape
    assert metrics["mean_progress_speed"] == pytest.approx(float(np.mean(speed.speed)))
    assert metrics["progress_window"] == 10.0
    # A serpentine gait swims more than it progresses along the line.
    assert metrics["mean_progress_speed"] < float(np.mean(result.u))


def test_a_progress_window_shorter_than_two_steps_is_refused() -> None:
    with pytest.raises(ParameterError, match="progress_window must be at least two control"):
        track(
            SleighEnv(episode_seconds=10.0),
            _sinusoidal_gait(1.0, 0.1),
            Path.line(),
            SpeedSchedule.parse("0:1"),
            10.0,
            max_seconds=5.0,
            progress_window=0.15,
        )


def test_tracking_metrics_do_not_depend_on_the_paths_orientation() -> None:
    """Frame invariance: rotating path and start together changes no metric."""
    straight, rotated = _track_line(0.0).metrics(), _track_line(0.3).metrics()
    for key, value in straight.items():
        assert rotated[key] == pytest.approx(value, rel=1e-9, abs=1e-9), key


def test_episode_shorter_than_the_run_is_refused() -> None:
    with pytest.raises(ParameterError, match="shorter than max_seconds"):
        track(
            SleighEnv(episode_seconds=10.0),
            _sinusoidal_gait(1.0, 0.1),
            Path.line(),
            SpeedSchedule.parse("0:1"),
            10.0,
            max_seconds=20.0,
        )


def _speed_scaled_gait(scale: float):  # type: ignore[no-untyped-def]
    """tau = min(scale u_t, 4) sin t + 0.05 theta_e: slower than u_t at scale 0.6."""
    clock = {"t": 0.0}

    def policy(observation: np.ndarray) -> np.ndarray:
        amplitude = min(scale * float(observation[3]), 4.0)
        tau = amplitude * np.sin(clock["t"]) + 0.05 * float(observation[2])
        clock["t"] += 0.1
        return np.array([np.clip(tau / 4.0, -1.0, 1.0)])

    return policy


def _track_a_long_line(policy, length: float, speeds: str, **gains: float) -> TrackingResult:  # type: ignore[no-untyped-def]
    """300 s along a line of ``length`` BL on the high-speed sleigh, d = 10 BL."""
    env = SleighEnv(params="high-speed", episode_seconds=300.0)
    return track(
        env,
        policy,
        Path.line(length=length),
        SpeedSchedule.parse(speeds),
        sight_horizon=10.0,
        max_seconds=300.0,
        **gains,
    )


def _late_progress_bias(gain: float) -> tuple[float, np.ndarray, np.ndarray]:
    result = _track_a_long_line(_speed_scaled_gait(0.6), 400.0, "0:1.0", speed_gain=gain)
    speed = result.progress_speed()
    assert speed is not None
    assert result.u_target is not None
    late = result.t > 150.0
    bias = float(np.mean(speed.speed[late] - speed.reference[late]))
    return bias, result.u_target - result.u_reference, result.u_reference


def test_the_speed_loop_brings_the_progress_speed_to_u_ref() -> None:
    # Without the loop the gait swims its own speed: measured 0.53 BL/s of progress short.
    open_bias, open_boost, _ = _late_progress_bias(0.0)
    assert open_bias < -0.4
    np.testing.assert_array_equal(open_boost, 0.0)  # the paper's loop: u_t = u_ref
    # With k = 0.1 / s it asks for more (measured u_t 1.67, body u 1.38) and the progress
    # over the second half is on u_ref (measured +0.006 BL/s).
    closed_bias, boost, reference = _late_progress_bias(0.1)
    assert abs(closed_bias) < 0.03
    assert np.mean(boost) > 0.3
    assert np.all(boost <= reference + 1e-12)
    assert np.all(boost >= -0.5 * reference - 1e-12)


def test_a_negative_speed_gain_is_refused() -> None:
    with pytest.raises(ParameterError, match="speed_gain must be >= 0"):
        _late_progress_bias(-0.1)


def _biased_gait(bias: float):  # type: ignore[no-untyped-def]
    """tau = 1.2 sin t + 0.2 (theta_e - bias): holds theta_e near ``bias`` at constant heading."""
    clock = {"t": 0.0}

    def policy(observation: np.ndarray) -> np.ndarray:
        tau = 1.2 * np.sin(clock["t"]) + 0.2 * (float(observation[2]) - bias)
        clock["t"] += 0.1
        return np.array([np.clip(tau / 4.0, -1.0, 1.0)])

    return policy


def _late_line_offset(heading_gain: float) -> tuple[float, TrackingResult]:
    result = _track_a_long_line(_biased_gait(0.08), 1000.0, "0:1.8", heading_gain=heading_gain)
    late = result.t > 150.0
    return float(np.mean(result.position[late, 1])), result


def test_the_heading_trim_removes_a_steady_heading_bias_on_a_line() -> None:
    # Without the trim pure pursuit turns the gait's 0.08 rad bias into an offset of about
    # d * 0.08 = 0.8 BL (measured -0.81); with k_h = 0.05 / s the trim takes the bias
    # (measured 0.080 rad) and the offset goes (measured -0.01 BL, as without the bias).
    offset, plain = _late_line_offset(0.0)
    assert abs(offset) > 0.5
    assert plain.heading_trim is None
    assert plain.metrics()["heading_gain"] == 0.0
    trimmed_offset, trimmed = _late_line_offset(0.05)
    assert abs(trimmed_offset) < 0.1 * abs(offset)
    assert trimmed.heading_trim is not None
    late = trimmed.t > 150.0
    assert abs(float(np.mean(trimmed.heading_trim[late])) - 0.08) < 0.02
    assert trimmed.metrics()["heading_gain"] == 0.05


def test_a_negative_heading_gain_is_refused() -> None:
    with pytest.raises(ParameterError, match="heading_gain must be >= 0"):
        _late_line_offset(-0.1)
