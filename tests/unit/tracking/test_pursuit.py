"""Tests of kutta.tracking.pursuit: the paper's index rule, theta_e, and closed loops."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kutta.errors import ParameterError
from kutta.frames import wrap_angle
from kutta.sleigh import SleighParams, advance
from kutta.tracking import Path, PurePursuit, PursuitParams

#: Rounding of a few operations on angles of order pi [rad].
ROUNDING = 1e-12

#: Control interval of the closed loops [s], as in the paper's environments.
CONTROL_INTERVAL = 0.1

#: Euler substeps of the unicycle inside one control interval [-].
UNICYCLE_SUBSTEPS = 10


def unit_line() -> Path:
    """Points (0, 0), (1, 0), ..., (50, 0) [BL]."""
    return Path.line((0.0, 0.0), heading=0.0, length=50.0, spacing=1.0)


def walk_along(pursuer: PurePursuit, end: float) -> None:
    """Call the pursuer at x = 0, 1, ..., end on y = 0, as a pursuer driving along the line."""
    for x in range(int(end) + 1):
        pursuer.target_heading(float(x), 0.0)


# ---------------------------------------------------------------- settings


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, "ten"])
def test_bad_sight_horizon_is_refused_by_name(value: object) -> None:
    with pytest.raises(ParameterError, match="sight_horizon"):
        PurePursuit(unit_line(), sight_horizon=value)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="sight_horizon"):
        PursuitParams(value)  # type: ignore[arg-type]


def test_default_sight_horizon_is_the_papers() -> None:
    assert PurePursuit(unit_line()).sight_horizon == 10.0


# ---------------------------------------------------------------- the index rule


def test_index_starts_at_zero_and_stays_while_the_first_point_is_out_of_sight() -> None:
    pursuer = PurePursuit(unit_line(), sight_horizon=10.0)
    assert pursuer.target_index == 0
    heading = pursuer.target_heading(-20.0, -20.0)
    assert pursuer.target_index == 0
    assert heading == pytest.approx(math.pi / 4, abs=ROUNDING)
    # Even from the middle of the path: point 0 is out of sight, so it is still the target.
    assert pursuer.target_heading(25.0, 0.0) == pytest.approx(math.pi, abs=ROUNDING)
    assert pursuer.target_index == 0


def test_index_skips_exactly_the_points_inside_the_horizon() -> None:
    pursuer = PurePursuit(unit_line(), sight_horizon=10.0)
    # Points 0..9 are nearer than 10; point 10 is at exactly 10, which is not < d.
    assert pursuer.target_heading(0.0, 0.0) == 0.0
    assert pursuer.target_index == 10
    pursuer.target_heading(0.5, 0.0)  # point 10 now at 9.5 < d, point 11 at 10.5
    assert pursuer.target_index == 11


def test_index_never_decreases_and_reset_restarts_it() -> None:
    pursuer = PurePursuit(unit_line(), sight_horizon=10.0)
    walk_along(pursuer, 20.0)
    assert pursuer.target_index == 30
    heading = pursuer.target_heading(0.0, 0.0)  # back at the start: the target stays 30
    assert pursuer.target_index == 30
    assert heading == 0.0
    pursuer.reset()
    assert pursuer.target_index == 0
    assert not pursuer.finished


def test_index_stops_at_the_last_point_and_finishes() -> None:
    pursuer = PurePursuit(unit_line(), sight_horizon=10.0)
    walk_along(pursuer, 35.0)
    assert pursuer.target_index == 45
    assert not pursuer.finished
    heading = pursuer.target_heading(45.0, 1.0)
    assert pursuer.target_index == 50
    assert pursuer.finished
    assert heading == pytest.approx(math.atan2(-1.0, 5.0), abs=ROUNDING)
    pursuer.target_heading(80.0, 0.0)  # out of sight again: finished stays set
    assert pursuer.target_index == 50
    assert pursuer.finished


def test_last_point_in_view_but_beyond_the_horizon_is_not_finished() -> None:
    pursuer = PurePursuit(unit_line(), sight_horizon=10.0)
    walk_along(pursuer, 39.0)
    pursuer.target_heading(39.5, 0.0)
    assert pursuer.target_index == 50
    assert not pursuer.finished


def test_fraction_completed_follows_the_target_index() -> None:
    pursuer = PurePursuit(unit_line(), sight_horizon=10.0)
    assert pursuer.fraction_completed == 0.0
    walk_along(pursuer, 15.0)
    assert pursuer.fraction_completed == pytest.approx(25.0 / 50.0, abs=ROUNDING)


@settings(max_examples=60, deadline=None)
@given(
    horizon=st.floats(0.5, 20.0),
    steps=st.lists(st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0)), min_size=1, max_size=60),
)
def test_index_invariants_on_random_walks(horizon: float, steps: list[tuple[float, float]]) -> None:
    path = Path.sinusoid(amplitude=5.0, wavelength=30.0, length=60.0, spacing=1.0)
    pursuer = PurePursuit(path, sight_horizon=horizon)
    position = np.zeros(2)
    last = path.point_count - 1
    for step in steps:
        position += step
        before = pursuer.target_index
        heading = pursuer.target_heading(float(position[0]), float(position[1]))
        after = pursuer.target_index
        distances = np.hypot(*(path.points - position).T)
        assert after >= before
        assert np.all(distances[before:after] < horizon)  # only points inside d are skipped
        assert after == last or distances[after] >= horizon  # it stops at the first in view
        target = path.points[after] - position
        assert heading == pytest.approx(math.atan2(target[1], target[0]), abs=ROUNDING)


def test_non_finite_positions_are_refused() -> None:
    pursuer = PurePursuit(unit_line())
    with pytest.raises(ParameterError, match="x"):
        pursuer.target_heading(math.nan, 0.0)
    with pytest.raises(ParameterError, match="theta"):
        pursuer.heading_error(0.0, 0.0, math.inf)


# ---------------------------------------------------------------- theta_e


def test_heading_error_sign_follows_the_paper() -> None:
    # theta_e = theta_target - theta (docs/deviations.md item 1): left of a line along +x,
    # facing +x, the target is to the right, so theta_e < 0.
    pursuer = PurePursuit(unit_line(), sight_horizon=10.0)
    error = pursuer.heading_error(0.0, 6.0, 0.0)
    assert error == pytest.approx(math.atan2(-6.0, 8.0), abs=ROUNDING)


def test_heading_error_wraps_across_pi() -> None:
    pursuer = PurePursuit(Path(np.array([[-10.0, 1.0], [-20.0, 1.0]])), sight_horizon=1.0)
    target = math.atan2(1.0, -10.0)  # just below pi
    theta = -math.pi + 0.05
    error = pursuer.heading_error(0.0, 0.0, theta)
    # theta_target - theta = 2 pi - 0.15 unwrapped: a small turn clockwise, not most of a turn.
    assert error == pytest.approx(target - theta - 2 * math.pi, abs=ROUNDING)
    assert -0.2 < error < 0.0


@settings(max_examples=100, deadline=None)
@given(
    x=st.floats(-100.0, 100.0),
    y=st.floats(-100.0, 100.0),
    theta=st.floats(-1e3, 1e3),
)
def test_heading_error_lies_in_the_half_open_interval(x: float, y: float, theta: float) -> None:
    pursuer = PurePursuit(Path.circle(30.0, spacing=2.0))
    error = pursuer.heading_error(x, y, theta)
    target = math.atan2(*(pursuer.path.points[pursuer.target_index] - (x, y))[::-1])
    assert -math.pi < error <= math.pi
    # theta_e differs from theta_target - theta by a whole number of turns.
    turns = (target - theta - error) / (2 * math.pi)
    assert abs(turns - round(turns)) < 1e-9  # rounding of theta up to 1e3 [rad]


# ---------------------------------------------------------------- closed loops


def run_unicycle(path: Path, start: tuple[float, float], theta: float, steps: int) -> np.ndarray:
    """(T, 2) positions [BL] of a unicycle x' = V cos theta, y' = V sin theta,
    theta' = k wrap(theta_target - theta), V = 1 [BL/s], k = 1 [1/s], theta_target held
    over each control interval; stops when the pursuer finishes."""
    pursuer = PurePursuit(path, sight_horizon=10.0)
    x, y = start
    positions = [(x, y)]
    h = CONTROL_INTERVAL / UNICYCLE_SUBSTEPS
    for _ in range(steps):
        target = theta + pursuer.heading_error(x, y, theta)
        for _ in range(UNICYCLE_SUBSTEPS):
            x, y = x + h * math.cos(theta), y + h * math.sin(theta)
            theta += h * wrap_angle(target - theta)
        positions.append((x, y))
        if pursuer.finished:
            break
    return np.array(positions)


def test_unicycle_converges_onto_a_line_from_an_offset() -> None:
    path = Path.line((0.0, 0.0), heading=0.0, length=120.0)
    positions = run_unicycle(path, start=(0.0, 3.0), theta=0.0, steps=1500)
    distance = path.cross_track_distance(positions)
    assert positions[-1, 0] > 105.0  # it reached the end (within d = 10 of it)
    # Measured: max 4.4e-3 beyond x = 60 (the offset decays over about 9 BL).
    assert distance[positions[:, 0] >= 60.0].max() < 1e-2
    assert distance[positions[:, 0] >= 100.0].max() < 1e-3  # measured 5.2e-5


def test_unicycle_follows_a_circle_of_radius_thirty() -> None:
    radius = 30.0
    path = Path.circle(radius, start_angle=-math.pi / 2, turns=2.0)
    positions = run_unicycle(path, start=(0.0, -radius), theta=0.0, steps=4000)
    distance = path.cross_track_distance(positions)
    travelled = np.hypot(*np.diff(positions, axis=0).T).sum()
    assert travelled > 3.5 * math.pi * radius  # close to the two laps (4 pi R) it was given
    # Measured: max 1.42 [BL]; chasing a point 10 BL ahead cuts inside the circle.
    assert distance.max() < 2.0
    assert np.hypot(*positions.T).max() <= radius + 1e-6


def run_sleigh(gain: float, steps: int) -> tuple[Path, np.ndarray]:
    """(T, 2) positions of the high-speed sleigh under tau = 1.2 sin t + gain theta_e,
    started at rest 3 units left of a line along +x."""
    params = SleighParams.preset("high-speed")
    path = Path.line((0.0, 0.0), heading=0.0, length=600.0)
    pursuer = PurePursuit(path, sight_horizon=10.0)
    state = np.array([[0.0, 0.0, 0.0, 3.0, 0.0]])  # u, omega, x, y, theta
    positions = np.empty((steps, 2))
    for k in range(steps):
        error = pursuer.heading_error(state[0, 2], state[0, 3], state[0, 4])
        torque = 1.2 * math.sin(k * CONTROL_INTERVAL) + gain * error
        state = advance(params, state, np.array([torque]), CONTROL_INTERVAL)
        positions[k] = state[0, 2:4]
    return path, positions


def test_sleigh_with_stabilising_heading_feedback_tracks_a_line() -> None:
    # tau = A sin t + K theta_e with K > 0, the stabilising sign (docs/deviations.md item 1).
    path, positions = run_sleigh(gain=0.05, steps=2000)
    distance = path.cross_track_distance(positions)
    late = slice(1000, None)  # t = 100 .. 200
    assert positions[-1, 0] > 200.0  # measured 221
    # Measured: mean 1.39, max 2.86 [-]; the serpentine gait swings about the line.
    assert distance[late].mean() < 2.0
    assert distance[late].max() < 4.0
    assert abs(positions[late, 1].mean()) < 0.5  # no bias: measured -0.02 .. 0.08


def test_sleigh_with_the_papers_printed_sign_loses_the_line() -> None:
    # Eq. (12)'s sign, tau = A sin t - K theta_e, turns the sleigh away (measured: mean
    # distance 72 over t = 50 .. 100, and it ends behind its start).
    path, positions = run_sleigh(gain=-0.05, steps=1000)
    assert path.cross_track_distance(positions[500:]).mean() > 20.0
