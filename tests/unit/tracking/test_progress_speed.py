"""Tests of kutta.tracking.progress: the progress speed against exactly known motions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kutta.errors import ParameterError
from kutta.tracking import Path, progress_speed

#: Rounding of sums of a few thousand numbers of order 100 [BL or BL/s].
ROUNDING = 1e-9

#: Control interval of the synthetic runs [s].
DT = 0.1


def wiggling_circle_run(
    radius: float, speed: float, wiggle: float, period: float, seconds: float
) -> tuple[Path, np.ndarray, np.ndarray]:
    """A point going round a circle at arc speed ``speed`` [BL/s] while its radius swings by
    ``wiggle`` [BL] with ``period`` [s]: (path, (T,) times, (T, 2) positions)."""
    path = Path.circle(radius, center=(0.0, 0.0), start_angle=0.0, turns=0.95, spacing=0.02)
    t = DT * np.arange(1, round(seconds / DT) + 1)
    angle = speed * t / radius
    r = radius + wiggle * np.sin(2.0 * math.pi * t / period)
    return path, t, np.column_stack((r * np.cos(angle), r * np.sin(angle)))


def test_progress_speed_of_a_wiggling_point_on_a_circle_is_its_arc_speed() -> None:
    radius, speed, wiggle, period = 30.0, 1.2, 1.5, 2.0
    path, t, position = wiggling_circle_run(radius, speed, wiggle, period, 140.0)
    arc = path.closest_arc_length(position)  # < 1 lap: no overlap to guard against
    result = progress_speed(t, arc, np.full(t.size, speed), window=10.0)
    # The closest point of a radial wiggle is at the same polar angle, so the progress is
    # R * angle on the circle; on the polyline of chords c it is shorter by the factor
    # (chord / arc) = sin(x) / x, x = c / 2R, and it ripples within a segment by at most c.
    segments = path.point_count - 1
    half = math.pi * 0.95 / segments
    chord_factor = math.sin(half) / half
    ripple = 2.0 * float(np.max(np.diff(path.arc_length()))) / 10.0  # two ends of a window
    tolerance = speed * (1.0 - chord_factor) + ripple
    np.testing.assert_allclose(result.speed, speed, atol=tolerance)
    body_speed = np.hypot(*(np.diff(position, axis=0) / DT).T)
    # The wiggle adds a radial velocity (amplitude 2 pi wiggle / period = 4.7 BL/s): the body
    # swims much faster than it progresses (measured mean 3.30 BL/s).
    assert np.mean(body_speed) > 2.0 * speed
    metrics = result.metrics()
    assert metrics["mean_progress_speed_error"] <= tolerance
    assert metrics["progress_window"] == 10.0


def test_a_body_progressing_at_the_reference_has_no_error_even_where_it_steps() -> None:
    t = DT * np.arange(1, 2001)
    u_reference = np.where(t - DT < 100.0 - 1e-9, 1.0, 1.5)  # the step at 100 s
    progress = np.cumsum(u_reference * DT)
    result = progress_speed(t, progress, u_reference, window=10.0)
    np.testing.assert_allclose(result.speed, result.reference, atol=ROUNDING)
    assert result.metrics()["mean_progress_speed_error"] < ROUNDING
    # The averaged reference blends the step over one window, and only there.
    assert result.reference[t < 95.0 - 1e-9] == pytest.approx(1.0, abs=ROUNDING)
    assert result.reference[t > 105.0 + 1e-9] == pytest.approx(1.5, abs=ROUNDING)
    middle = np.argmin(np.abs(t - 100.0))
    assert result.reference[middle] == pytest.approx(1.25, abs=ROUNDING)


def test_the_window_keeps_its_width_at_the_ends_of_the_run() -> None:
    t = DT * np.arange(1, 301)  # 30 s
    progress = 0.5 * t**2  # constant acceleration 1: the mean speed over a window is its midpoint
    result = progress_speed(t, progress, np.zeros(t.size), window=4.0)
    middle = (t > 2.0 + 1e-9) & (t < 28.0 - 1e-9)
    np.testing.assert_allclose(result.speed[middle], t[middle], atol=1e-6)
    np.testing.assert_allclose(result.speed[t <= 2.0], 2.0, atol=1e-6)  # the window [0, 4]
    np.testing.assert_allclose(result.speed[t >= 28.0], 28.0, atol=1e-6)  # [26, 30]
    # A run shorter than the window is measured as a whole, from the start at (0, 0).
    short = progress_speed(t[:20], progress[:20], np.zeros(20), window=10.0)
    np.testing.assert_allclose(short.speed, progress[19] / t[19], atol=ROUNDING)


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"window": 0.1}, "at least twice the step"),
        ({"window": 0.0}, "progress window must be > 0"),
        ({"window": math.nan}, "progress window must be finite"),
        ({"times": np.array([0.1, 0.1, 0.3])}, "times must increase"),
        ({"times": np.array([0.1, 0.2])}, r"progress must have shape \(2\)"),
        ({"u_reference": np.array([1.0, math.inf, 1.0])}, "u_reference must be finite"),
    ],
)
def test_bad_inputs_are_refused(arguments: dict[str, object], message: str) -> None:
    values: dict[str, object] = {
        "times": np.array([0.1, 0.2, 0.3]),
        "progress": np.array([0.1, 0.2, 0.3]),
        "u_reference": np.ones(3),
        "window": 1.0,
    }
    values.update(arguments)
    with pytest.raises(ParameterError, match=message):
        progress_speed(**values)  # type: ignore[arg-type]


def test_no_rows_is_refused() -> None:
    with pytest.raises(ParameterError, match="at least one row"):
        progress_speed(np.empty(0), np.empty(0), np.empty(0))
