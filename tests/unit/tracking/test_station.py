"""Tests of kutta.tracking.station: the guidance law, the metrics, the ideal keeper."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kutta.errors import ParameterError
from kutta.tracking import StationKeeping, StationParams, ideal_station, station_metrics

#: Rounding of a few thousand operations on numbers of order 10 [BL, rad].
ROUNDING = 1e-9

#: Control interval [s].
DT = 0.1


# ---------------------------------------------------------------- settings


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"point": (0.0, math.nan)}, "point must be finite"),
        ({"point": (1.0,)}, r"point must have shape \(2\)"),
        ({"heading": math.inf}, "heading must be finite"),
        ({"gain": 0.0}, "gain must be > 0"),
        ({"max_speed": -1.0}, "max_speed must be > 0"),
        ({"max_speed": 10.5}, "max_speed must be at most 10.0 BL/s"),
        ({"near_radius": -0.1}, "near_radius must be >= 0"),
    ],
)
def test_bad_settings_are_refused_by_name(arguments: dict[str, object], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        StationParams(**arguments)  # type: ignore[arg-type]


def test_the_heading_is_kept_wrapped() -> None:
    assert StationParams(heading=3.0 * math.pi / 2).heading == pytest.approx(-math.pi / 2)


# ---------------------------------------------------------------- the guidance law


def test_far_from_the_point_it_chases_its_bearing_at_a_capped_speed() -> None:
    guidance = StationKeeping(StationParams(point=(10.0, 10.0), gain=0.1, max_speed=1.0))
    u, theta = guidance.targets(0.0, 0.0)
    assert (u, theta) == (pytest.approx(1.0), pytest.approx(math.pi / 4))  # 0.1 * 14.1 > 1
    u, theta = guidance.targets(4.0, 10.0)  # 6 BL away, still beyond the 5 BL radius
    assert (u, theta) == (pytest.approx(0.6), pytest.approx(0.0))


def test_near_the_point_it_holds_the_heading_and_slows_to_a_stop() -> None:
    params = StationParams(point=(0.0, 0.0), heading=math.pi / 2, gain=0.2, near_radius=5.0)
    guidance = StationKeeping(params)
    # 3 BL short of the point along psi (+y), 1 BL to the side: u = k * 3.
    u, theta = guidance.targets(1.0, -3.0)
    assert (u, theta) == (pytest.approx(0.6), pytest.approx(math.pi / 2))
    # Past the point along psi: the body cannot swim backwards, so it is asked to stop.
    assert guidance.targets(1.0, 2.0) == (0.0, pytest.approx(math.pi / 2))
    assert guidance.targets(0.0, 0.0) == (0.0, pytest.approx(math.pi / 2))


def test_targets_refuse_non_finite_positions() -> None:
    with pytest.raises(ParameterError, match="x must be finite"):
        StationKeeping().targets(math.nan, 0.0)


# ---------------------------------------------------------------- metrics


def test_metrics_of_a_body_swinging_about_the_point() -> None:
    """x = P + A cos(w t) along the heading, theta = psi + B sin(w t): the mean distance is
    2A / pi, the largest A, the mean abs heading error 2B / pi, the largest B."""
    amplitude, swing, period = 2.0, 0.3, 5.0
    params = StationParams(point=(4.0, -1.0), heading=0.7, near_radius=1.5)
    t = np.arange(100_000) * (20.0 * period / 100_000)  # 20 whole periods
    direction = np.array([math.cos(0.7), math.sin(0.7)])
    offset = amplitude * np.cos(2.0 * math.pi * t / period)
    position = np.array(params.point) + offset[:, None] * direction
    theta = 0.7 + swing * np.sin(2.0 * math.pi * t / period) + 4.0 * math.pi  # any turn count
    metrics = station_metrics(t, position, theta, params, transient=0.0)
    # Sampling 5000 points a period: the means are off by far less than 1e-5.
    assert metrics["mean_distance"] == pytest.approx(2.0 * amplitude / math.pi, abs=1e-5)
    assert metrics["max_distance"] == pytest.approx(amplitude, abs=1e-9)
    assert metrics["mean_abs_heading_error"] == pytest.approx(2.0 * swing / math.pi, abs=1e-5)
    assert metrics["max_abs_heading_error"] == pytest.approx(swing, abs=1e-6)
    # Within 1.5 of P while |cos| <= 0.75: a share 1 - 2 acos(0.75) / pi of the time, to
    # one sample at each of the 4 crossings of the radius a period.
    near = 1.0 - 2.0 * math.acos(0.75) / math.pi
    assert metrics["fraction_near"] == pytest.approx(near, abs=4 * 20 / t.size)


def test_metrics_leave_out_the_transient() -> None:
    params = StationParams(point=(0.0, 0.0))
    t = DT * np.arange(1, 1001)
    position = np.zeros((t.size, 2))
    position[t < 30.0] = [50.0, 0.0]  # far away during the approach
    metrics = station_metrics(t, position, np.zeros(t.size), params, transient=30.0)
    assert metrics["mean_distance"] == 0.0
    assert metrics["max_distance"] == 0.0
    assert metrics["fraction_near"] == 1.0
    assert (metrics["transient"], metrics["duration"]) == (30.0, pytest.approx(100.0))
    with pytest.raises(ParameterError, match="leaves no row to measure"):
        station_metrics(t, position, np.zeros(t.size), params, transient=100.5)
    with pytest.raises(ParameterError, match="transient must be >= 0"):
        station_metrics(t, position, np.zeros(t.size), params, transient=-1.0)
    with pytest.raises(ParameterError, match=r"position must have shape \(1000, 2\)"):
        station_metrics(t, position[:5], np.zeros(t.size), params, transient=0.0)


# ---------------------------------------------------------------- the ideal keeper


def test_the_ideal_keeper_approaches_at_u_max_then_exponentially() -> None:
    """From 20 BL with u = min(1, 0.1 r): 10 s at 1 BL/s to r = 10, then r shrinks by
    (1 - k dt) a step; the station heading is the bearing, so the path is a straight line."""
    params = StationParams(point=(20.0, 0.0), heading=0.0, gain=0.1, max_speed=1.0)
    t, position, heading = ideal_station(params, (0.0, 0.0), DT, 100.0)
    distance = np.hypot(*(position - [20.0, 0.0]).T)
    first = t <= 10.0 + 1e-9
    np.testing.assert_allclose(distance[first], 20.0 - t[first], atol=ROUNDING)
    steps = np.arange(1, int(np.sum(~first)) + 1)
    np.testing.assert_allclose(distance[~first], 10.0 * (1.0 - 0.1 * DT) ** steps, rtol=1e-9)
    np.testing.assert_allclose(position[:, 1], 0.0, atol=ROUNDING)
    np.testing.assert_allclose(heading, 0.0, atol=ROUNDING)
    metrics = station_metrics(t, position, heading, params, transient=60.0)
    late = 10.0 * (1.0 - 0.1 * DT) ** np.arange(500, 901)  # the rows from t = 60 s
    assert metrics["mean_distance"] == pytest.approx(float(np.mean(late)), rel=1e-9)
    assert metrics["mean_abs_heading_error"] == pytest.approx(0.0, abs=ROUNDING)


def test_the_ideal_keeper_refuses_bad_arguments() -> None:
    with pytest.raises(ParameterError, match="dt must be > 0"):
        ideal_station(StationParams(), (0.0, 0.0), 0.0, 10.0)
    with pytest.raises(ParameterError, match="start must be finite"):
        ideal_station(StationParams(), (math.inf, 0.0), DT, 10.0)
