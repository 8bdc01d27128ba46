"""Tests of kutta.tracking.ideal: the ideal pursuer against closed forms of pure pursuit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kutta.errors import ParameterError
from kutta.tracking import Path, ideal_pursuit, progress_speed

#: Rounding of a few thousand steps of order 0.1 on numbers of order 100 [BL].
ROUNDING = 1e-9

#: Control interval [s], as in the paper's environments.
DT = 0.1


def constant(speed: float):  # type: ignore[no-untyped-def]
    return lambda time: speed


def test_on_a_line_the_ideal_pursuer_stays_on_it_and_stops_within_d_of_the_end() -> None:
    path = Path.line((0.0, 0.0), heading=0.0, length=100.0, spacing=0.5)
    run = ideal_pursuit(path, constant(1.0), sight_horizon=10.0, dt=DT, max_seconds=500.0)
    assert np.max(run.cross_track) < ROUNDING
    np.testing.assert_allclose(run.position[:, 0], DT * np.arange(1, run.t.size + 1), atol=1e-9)
    # It stops at the step on which the last point came within d: x just past 90 BL.
    assert 90.0 <= run.position[-1, 0] < 90.0 + 2 * DT
    assert run.completed == pytest.approx(run.position[-1, 0] / 100.0, abs=ROUNDING)
    metrics = run.metrics()
    assert metrics["ideal_mean_cross_track"] < ROUNDING
    assert metrics["ideal_fraction_completed"] == run.completed


def test_the_speed_law_is_read_at_the_start_of_each_step() -> None:
    path = Path.line(length=500.0)
    times: list[float] = []

    def speed(time: float) -> float:
        times.append(time)
        return 1.0 if time < 5.0 - 1e-9 else 2.0

    run = ideal_pursuit(path, speed, sight_horizon=10.0, dt=DT, max_seconds=10.0)
    np.testing.assert_allclose(times, DT * np.arange(100), atol=ROUNDING)
    np.testing.assert_allclose(run.t, DT * np.arange(1, 101), atol=ROUNDING)
    assert run.position[-1, 0] == pytest.approx(5.0 * 1.0 + 5.0 * 2.0, abs=1e-9)
    np.testing.assert_array_equal(np.unique(run.u_reference), [1.0, 2.0])


def test_on_a_circle_the_ideal_pursuer_settles_inside_by_the_chasing_geometry() -> None:
    """Chasing a point at distance D on a circle of radius R, a point moving tangentially
    to its own circle of radius r has r^2 + D^2 = R^2; pure pursuit's target is the first
    path point at least d away, so d <= D < d + spacing."""
    radius, d, spacing = 30.0, 10.0, 0.5
    path = Path.circle(radius, center=(0.0, radius), start_angle=-0.5 * math.pi, turns=2.0)
    run = ideal_pursuit(path, constant(1.0), sight_horizon=d, dt=DT, max_seconds=120.0)
    settled = run.cross_track[run.t > 40.0]
    low = radius - math.sqrt(radius**2 - d**2)  # 1.716 BL
    high = radius - math.sqrt(radius**2 - (d + spacing) ** 2)  # 1.898 BL
    assert low <= settled.min()  # measured 1.743
    assert settled.max() <= high  # measured 1.782


def test_a_squares_corner_costs_the_same_on_any_square_larger_than_d() -> None:
    """Cutting a corner is local: the largest excursion does not depend on the side (here
    60 and 100 BL, both much longer than 2 d), nor on the speed."""
    maxima = [
        ideal_pursuit(
            Path.square(side=side, laps=1.0), constant(speed), 10.0, DT, 70.0
        ).cross_track.max()  # 70 s: the first corner, half a side ahead, and its exit
        for side, speed in ((60.0, 1.0), (100.0, 1.0), (60.0, 1.5))
    ]
    # Measured 4.87, 4.86, 4.87 BL (0.49 d): the index steps by 0.5 BL and the point by
    # u dt, so the corners are met at slightly different phases.
    np.testing.assert_allclose(maxima, maxima[0], atol=0.05)
    assert 0.4 * 10.0 < maxima[0] < 0.5 * 10.0


def test_the_ideal_pursuer_gets_further_along_a_corner_than_its_own_distance() -> None:
    """A square's corners are cut: the closest arc length grows faster than u t."""
    path = Path.square(side=60.0, laps=1.25)
    run = ideal_pursuit(path, constant(1.0), sight_horizon=10.0, dt=DT, max_seconds=200.0)
    assert run.completed * path.length > 200.0 + 4 * 2.0  # four corners passed
    assert np.all(np.diff(run.progress) > -ROUNDING)  # progress never goes back


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"dt": 0.0}, "dt must be > 0"),
        ({"max_seconds": -1.0}, "max_seconds must be > 0"),
        ({"sight_horizon": math.nan}, "sight_horizon must be finite"),
        ({"speed": constant(-1.0)}, "reference speed must be >= 0"),
        ({"speed": constant(math.inf)}, "reference speed must be finite"),
    ],
)
def test_bad_arguments_are_refused(arguments: dict[str, object], message: str) -> None:
    values: dict[str, object] = {
        "path": Path.line(length=50.0),
        "speed": constant(1.0),
        "sight_horizon": 10.0,
        "dt": DT,
        "max_seconds": 5.0,
    }
    values.update(arguments)
    with pytest.raises(ParameterError, match=message):
        ideal_pursuit(**values)  # type: ignore[arg-type]


def test_inside_a_circle_the_ideal_pursuer_progresses_faster_than_it_moves() -> None:
    """Going round at radius r < R at speed u, the closest point of the circle moves at
    u R / r: the progress speed exceeds the body's speed by the factor R / r."""
    radius = 30.0
    path = Path.circle(radius, center=(0.0, radius), start_angle=-0.5 * math.pi, turns=2.0)
    run = ideal_pursuit(path, constant(1.0), sight_horizon=10.0, dt=DT, max_seconds=120.0)
    speed = progress_speed(run.t, run.progress, run.u_reference, window=10.0)
    settled = run.t > 40.0
    inner = radius - run.cross_track[settled]  # r, measured 28.22 .. 28.26 BL
    # On the polyline, a point inside projects onto a chord more slowly than R / r and
    # jumps ahead by about segment (R - r) / R where the closest chord changes; a window of
    # W seconds holds one jump more or less at either end (measured: within 2.1e-3 BL/s).
    segment = float(np.max(np.diff(path.arc_length())))
    jumps = 2.0 * segment * float(np.max(radius - inner)) / radius / 10.0
    np.testing.assert_allclose(speed.speed[settled], radius / inner, atol=jumps)
    assert speed.metrics()["mean_progress_speed_bias"] > 0.05  # measured 0.057 BL/s
