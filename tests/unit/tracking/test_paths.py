"""Tests of kutta.tracking.paths: constructors, CSV files, distances against closed forms."""

from __future__ import annotations

import math
import pathlib
from collections.abc import Callable

import numpy as np
import pytest

from kutta.errors import ParameterError
from kutta.tracking import LEMNISCATE_PERIMETER, Path

#: Exact arithmetic up to rounding of a few operations on numbers of order 100 [BL].
ROUNDING = 1e-9


def signed_area(path: Path) -> float:
    """Shoelace area [BL^2] of a closed path: > 0 counter-clockwise."""
    x, y = path.points.T
    return float(0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))


def circle_sagitta(radius: float, path: Path) -> float:
    """Largest gap [BL] between a circle and the chords of its polyline."""
    chord = float(np.max(np.hypot(*np.diff(path.points, axis=0).T)))
    return radius - math.sqrt(radius**2 - (chord / 2.0) ** 2)


# ---------------------------------------------------------------- constructors


def test_line_has_equal_segments_no_longer_than_the_spacing() -> None:
    path = Path.line((1.0, 2.0), heading=0.0, length=1.0, spacing=0.3)
    steps = np.diff(path.points, axis=0)
    np.testing.assert_allclose(steps, np.tile([0.25, 0.0], (4, 1)), atol=ROUNDING)
    np.testing.assert_allclose(path.points[[0, -1]], [[1.0, 2.0], [2.0, 2.0]], atol=ROUNDING)
    assert path.length == pytest.approx(1.0, abs=ROUNDING)


def test_line_length_a_multiple_of_the_spacing_keeps_the_spacing() -> None:
    path = Path.line(length=10.0, spacing=0.5)
    assert path.point_count == 21
    np.testing.assert_allclose(np.diff(path.arc_length()), 0.5, atol=ROUNDING)


def test_line_heading_rotates_counter_clockwise() -> None:
    path = Path.line((0.0, 0.0), heading=math.pi / 2, length=7.0, spacing=1.0)
    np.testing.assert_allclose(path.points[-1], [0.0, 7.0], atol=ROUNDING)
    np.testing.assert_allclose(path.points[:, 0], 0.0, atol=ROUNDING)


def test_sinusoid_follows_its_formula() -> None:
    path = Path.sinusoid(amplitude=3.0, wavelength=20.0, length=40.0, spacing=0.5)
    x, y = path.points.T
    np.testing.assert_allclose(np.diff(x), 0.5, atol=ROUNDING)
    np.testing.assert_allclose(y, 3.0 * np.sin(2.0 * np.pi * x / 20.0), atol=ROUNDING)
    assert x[-1] == pytest.approx(40.0, abs=ROUNDING)
    assert y.max() == pytest.approx(3.0, abs=ROUNDING)


def test_sinusoid_heading_and_start_move_the_whole_curve() -> None:
    base = Path.sinusoid(amplitude=2.0, wavelength=10.0, length=30.0, spacing=1.0)
    moved = Path.sinusoid(2.0, 10.0, 30.0, 1.0, heading=math.pi / 2, start=(5.0, -1.0))
    expected = np.column_stack((5.0 - base.points[:, 1], -1.0 + base.points[:, 0]))
    np.testing.assert_allclose(moved.points, expected, atol=ROUNDING)


def test_circle_closes_and_lies_on_its_radius() -> None:
    path = Path.circle(radius=30.0, center=(4.0, -2.0), start_angle=0.3, turns=1.0, spacing=0.5)
    np.testing.assert_allclose(path.points[-1], path.points[0], atol=ROUNDING)
    radii = np.hypot(path.points[:, 0] - 4.0, path.points[:, 1] + 2.0)
    np.testing.assert_allclose(radii, 30.0, atol=ROUNDING)
    arcs = np.hypot(*np.diff(path.points, axis=0).T)
    assert arcs.max() <= 0.5
    segments = path.point_count - 1
    assert path.length == pytest.approx(2 * segments * 30.0 * math.sin(math.pi / segments))


@pytest.mark.parametrize(("counter_clockwise", "sign"), [(True, 1.0), (False, -1.0)])
def test_circle_direction(counter_clockwise: bool, sign: float) -> None:
    path = Path.circle(10.0, turns=1.0, spacing=1.0, counter_clockwise=counter_clockwise)
    x, y = path.points.T
    signed_area = 0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1])
    assert signed_area == pytest.approx(sign * path.length * 10.0 / 2.0, rel=1e-2)


def test_half_turn_ends_opposite_its_start() -> None:
    path = Path.circle(5.0, center=(0.0, 0.0), start_angle=0.0, turns=0.5, spacing=0.1)
    np.testing.assert_allclose(path.points[-1], [-5.0, 0.0], atol=ROUNDING)


def test_points_are_a_read_only_copy() -> None:
    source = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0]])
    path = Path(source)
    source[0, 0] = 99.0
    assert path.points[0, 0] == 0.0
    with pytest.raises(ValueError, match="read-only"):
        path.points[0, 0] = 5.0


@pytest.mark.parametrize(
    ("points", "pattern"),
    [
        ([[0.0, 0.0]], "at least 2 points, got 1"),
        ([[0.0, 0.0], [math.nan, 1.0]], "finite"),
        ([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]], r"shape \(N, 2\)"),
        ([[0.0, 0.0], [1.0, 1.0], [1.0, 1.0]], r"points\[1\] and points\[2\] coincide"),
    ],
)
def test_bad_points_are_refused(points: list[list[float]], pattern: str) -> None:
    with pytest.raises(ParameterError, match=pattern):
        Path(np.array(points))


# ---------------------------------------------------------------- the square


def test_square_closes_after_one_lap_with_its_corners_as_points() -> None:
    path = Path.square(side=60.0, start=(0.0, 0.0), heading=0.0, laps=1.0, spacing=0.5)
    np.testing.assert_allclose(path.points[-1], path.points[0], atol=ROUNDING)
    assert path.length == pytest.approx(240.0, abs=ROUNDING)
    for corner in ([30.0, 0.0], [30.0, 60.0], [-30.0, 60.0], [-30.0, 0.0]):
        assert np.min(np.hypot(*(path.points - corner).T)) < ROUNDING
    assert np.max(np.diff(path.arc_length())) <= 0.5 + ROUNDING
    assert signed_area(path) == pytest.approx(60.0**2, abs=1e-6)


@pytest.mark.parametrize("laps", [0.3, 1.25, 2.0, 3.7])
def test_square_length_is_four_sides_per_lap(laps: float) -> None:
    path = Path.square(side=7.0, start=(1.0, -2.0), heading=0.4, laps=laps, spacing=0.3)
    assert path.length == pytest.approx(4.0 * 7.0 * laps, abs=ROUNDING)


def test_square_heading_start_and_direction_move_the_whole_square() -> None:
    base = Path.square(side=10.0, laps=1.25, spacing=1.0)
    moved = Path.square(10.0, start=(5.0, -1.0), heading=math.pi / 2, laps=1.25, spacing=1.0)
    expected = np.column_stack((5.0 - base.points[:, 1], -1.0 + base.points[:, 0]))
    np.testing.assert_allclose(moved.points, expected, atol=ROUNDING)
    mirrored = Path.square(side=10.0, laps=1.25, spacing=1.0, counter_clockwise=False)
    np.testing.assert_allclose(mirrored.points, base.points * [1.0, -1.0], atol=ROUNDING)
    # 1.25 laps from the middle of the bottom side end in the middle of the right side.
    np.testing.assert_allclose(base.points[-1], [5.0, 5.0], atol=ROUNDING)


def test_cross_track_distance_to_a_square_is_exact() -> None:
    side = 60.0
    path = Path.square(side=side, laps=1.0, spacing=0.5)  # the square [-30, 30] x [0, 60]
    rng = np.random.default_rng(11)
    query = rng.uniform([-60.0, -30.0], [60.0, 90.0], size=(2000, 2))
    x, y = query.T
    outside_x = np.maximum.reduce([-30.0 - x, np.zeros_like(x), x - 30.0])
    outside_y = np.maximum.reduce([0.0 - y, np.zeros_like(y), y - side])
    inside = (outside_x == 0.0) & (outside_y == 0.0)
    to_edge = np.minimum.reduce([x + 30.0, 30.0 - x, y, side - y])
    expected = np.where(inside, to_edge, np.hypot(outside_x, outside_y))
    np.testing.assert_allclose(path.cross_track_distance(query), expected, atol=ROUNDING)


# ---------------------------------------------------------------- the figure-eight


def lemniscate(half_width: float, t: np.ndarray) -> np.ndarray:
    """(K, 2) points of the lemniscate about its crossing, lobes along x [BL]."""
    scale = half_width / (1.0 + np.sin(t) ** 2)
    return np.column_stack((scale * np.cos(t), scale * np.sin(t) * np.cos(t)))


def test_figure_eight_closes_and_its_length_is_the_lemniscates() -> None:
    half_width, spacing = 60.0, 0.5
    path = Path.figure_eight(half_width=half_width, spacing=spacing)
    np.testing.assert_allclose(path.points[-1], path.points[0], atol=ROUNDING)
    exact = LEMNISCATE_PERIMETER * half_width
    two_varpi = 5.244115108584239  # twice the lemniscate constant, 2.622057554292119...
    assert pytest.approx(two_varpi, abs=1e-12) == LEMNISCATE_PERIMETER
    # Chords of an arc of length h and curvature <= kappa are shorter than it by at most
    # kappa^2 h^3 / 24: the polyline is shorter than the curve by at most L kappa^2 h^2 / 24.
    chord = float(np.max(np.diff(path.arc_length())))
    kappa = 3.0 / half_width  # the tips' curvature, the largest
    shortfall = exact * kappa**2 * chord**2 / 24.0
    assert chord <= spacing
    assert exact - shortfall - ROUNDING <= path.length <= exact


def test_figure_eight_stands_on_its_start_and_crosses_itself_at_right_angles() -> None:
    path = Path.figure_eight(half_width=20.0, spacing=0.25)
    # Heading 0, counter-clockwise: the crossing is 20 BL left of the start, the far tip 40.
    for point in ([0.0, 0.0], [0.0, 20.0], [0.0, 40.0]):
        assert np.min(np.hypot(*(path.points - point).T)) < ROUNDING
    assert path.points[1, 1] > 0.0  # the first turn is to the left
    crossing = np.flatnonzero(np.hypot(*(path.points - [0.0, 20.0]).T) < ROUNDING)
    assert crossing.size == 2  # passed twice
    first, second = (path.points[i + 1] - path.points[i - 1] for i in crossing)
    assert float(np.dot(first, second)) == pytest.approx(0.0, abs=1e-3 * 0.25**2)
    clockwise = Path.figure_eight(half_width=20.0, spacing=0.25, counter_clockwise=False)
    np.testing.assert_allclose(clockwise.points, path.points * [1.0, -1.0], atol=ROUNDING)


def test_cross_track_distance_to_a_figure_eight() -> None:
    half_width = 30.0
    path = Path.figure_eight(half_width=half_width, heading=0.5 * math.pi, spacing=0.2)
    # Heading pi/2, counter-clockwise: the lobes lie along x, the start (0, 0) is the right
    # tip and the crossing is at (-30, 0).
    crossing = np.array([-half_width, 0.0])
    chord = float(np.max(np.diff(path.arc_length())))
    sagitta = (3.0 / half_width) * chord**2 / 8.0  # the gap between a chord and its arc
    # Outward from either tip along the axis: exactly the distance to the tip (a vertex).
    offsets = np.array([0.5, 3.0, 17.0])
    beyond = np.concatenate(
        (
            np.column_stack((half_width + offsets, np.zeros(3))),
            np.column_stack((-half_width - offsets, np.zeros(3))),
        )
    )
    np.testing.assert_allclose(
        path.cross_track_distance(beyond + crossing), np.tile(offsets, 2), atol=ROUNDING
    )
    assert path.cross_track_distance(crossing[None, :])[0] < ROUNDING
    # Points of the curve itself lie within the sagitta of the polyline.
    on_curve = lemniscate(half_width, np.linspace(0.0, 2.0 * math.pi, 357)) + crossing
    assert np.max(path.cross_track_distance(on_curve)) <= sagitta + ROUNDING
    # Above the top of a lobe (y is largest where sin^2 t = 1/3), along the vertical normal:
    # the distance is the height above it, to within the sagitta.
    top_t = math.asin(math.sqrt(1.0 / 3.0))
    top = lemniscate(half_width, np.array([top_t]))[0]
    above = np.array([top + np.array([0.0, h]) for h in (0.5, 2.0, 6.0)]) + crossing
    np.testing.assert_allclose(
        path.cross_track_distance(above), [0.5, 2.0, 6.0], atol=sagitta + ROUNDING
    )


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: Path.square(side=0.0), "side"),
        (lambda: Path.square(laps=-1.0), "laps"),
        (lambda: Path.square(heading=math.nan), "heading"),
        (lambda: Path.square(start=(1.0, 2.0, 3.0)), "start"),
        (lambda: Path.square(spacing=0.0), "spacing"),
        (lambda: Path.square(counter_clockwise=1), "counter_clockwise"),  # type: ignore[arg-type]
        (lambda: Path.square(side=1e-3, laps=1e7), "laps"),
        (lambda: Path.figure_eight(half_width=-2.0), "half_width"),
        (lambda: Path.figure_eight(laps=0.0), "laps"),
        (lambda: Path.figure_eight(heading=math.inf), "heading"),
        (lambda: Path.figure_eight(start=(math.nan, 0.0)), "start"),
        (lambda: Path.figure_eight(spacing=-0.5), "spacing"),
        (lambda: Path.figure_eight(counter_clockwise=None), "counter_clockwise"),  # type: ignore[arg-type]
        (lambda: Path.figure_eight(half_width=1e6, spacing=1e-3), "laps"),
    ],
)
def test_bad_square_and_figure_eight_arguments_are_refused_by_name(
    build: Callable[[], Path], field: str
) -> None:
    with pytest.raises(ParameterError, match=field):
        build()


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: Path.line(length=0.0), "length"),
        (lambda: Path.line(spacing=-1.0), "spacing"),
        (lambda: Path.line(heading=math.inf), "heading"),
        (lambda: Path.line(start=(0.0,)), "start"),
        (lambda: Path.sinusoid(wavelength=0.0), "wavelength"),
        (lambda: Path.sinusoid(amplitude=math.nan), "amplitude"),
        (lambda: Path.circle(radius=-3.0), "radius"),
        (lambda: Path.circle(turns=0.0), "turns"),
        (lambda: Path.circle(center=(0.0, math.nan)), "center"),
        (lambda: Path.circle(counter_clockwise="yes"), "counter_clockwise"),  # type: ignore[arg-type]
        (lambda: Path.line(length=1e9, spacing=1e-3), "length"),
    ],
)
def test_bad_constructor_arguments_are_refused_by_name(
    build: Callable[[], Path], field: str
) -> None:
    with pytest.raises(ParameterError, match=field):
        build()


# ---------------------------------------------------------------- CSV files


def test_csv_round_trip_is_exact(tmp_path: pathlib.Path) -> None:
    path = Path.sinusoid(amplitude=math.pi, wavelength=math.e, length=10.0, spacing=0.37)
    file = tmp_path / "sub" / "path.csv"
    path.to_csv(file)
    assert file.read_text().splitlines()[0] == "x,y"
    np.testing.assert_array_equal(Path.from_csv(file).points, path.points)
    assert [p.name for p in file.parent.iterdir()] == ["path.csv"]  # no temporary left


def test_csv_without_header_with_comments_and_blank_lines(tmp_path: pathlib.Path) -> None:
    file = tmp_path / "path.csv"
    file.write_text("# a comment\n\n0, 0\n 1.5 ,2\n\n3e0,-4\n")
    np.testing.assert_array_equal(Path.from_csv(file).points, [[0.0, 0.0], [1.5, 2.0], [3.0, -4.0]])


@pytest.mark.parametrize(
    ("text", "pieces"),
    [
        ("x,y\n0,0\n1,abc\n", ["line 3", "column 2", "(y)", "'abc'", "allowed: finite"]),
        ("x,y\n0,0\n1,2,3\n", ["line 3", "3 column(s)", "allowed: exactly 2 columns"]),
        ("0,0\n1\n", ["line 2", "1 column(s)"]),
        ("x,y\n0,0\n", ["holds 1 point(s)", "allowed: at least 2"]),
        ("x,y\n", ["holds 0 point(s)"]),
        ("x,y\n0,0\nnan,1\n", ["line 3", "column 1", "(x)", "nan", "allowed: finite"]),
        ("0,0\n1,1\ninf,1\n", ["line 3", "column 1", "inf"]),
        ("0,0\n1,1\n1,1\n", ["lines 2 and 3 coincide"]),
        ("0,0\nx,y\n", ["line 2", "column 1", "'x'"]),
        ("0,0\n1e300,1\n", ["line 2", "too far out", "within +-1e+09 BL"]),
    ],
)
def test_malformed_csv_is_refused_with_line_and_column(
    tmp_path: pathlib.Path, text: str, pieces: list[str]
) -> None:
    file = tmp_path / "bad.csv"
    file.write_text(text)
    with pytest.raises(ParameterError) as caught:
        Path.from_csv(file)
    message = str(caught.value)
    assert str(file) in message
    for piece in pieces:
        assert piece in message


def test_missing_csv_is_refused(tmp_path: pathlib.Path) -> None:
    with pytest.raises(ParameterError, match="does not exist"):
        Path.from_csv(tmp_path / "none.csv")


# ---------------------------------------------------------------- distances


def test_cross_track_distance_to_a_line_is_the_perpendicular_distance() -> None:
    heading = 0.7
    path = Path.line((1.0, -2.0), heading=heading, length=200.0, spacing=0.1)
    rng = np.random.default_rng(5)
    along = rng.uniform(0.0, 200.0, 1000)  # 1000 x 2000 pairs: the query runs in 2 chunks
    across = rng.uniform(-20.0, 20.0, 1000)
    direction = np.array([math.cos(heading), math.sin(heading)])
    normal = np.array([-direction[1], direction[0]])
    query = np.array([1.0, -2.0]) + along[:, None] * direction + across[:, None] * normal
    np.testing.assert_allclose(path.cross_track_distance(query), np.abs(across), atol=ROUNDING)
    np.testing.assert_allclose(path.closest_arc_length(query), along, atol=ROUNDING)
    np.testing.assert_allclose(path.fraction_completed(query), along / 200.0, atol=ROUNDING)


def test_beyond_the_ends_the_distance_is_to_the_end_points() -> None:
    path = Path.line((0.0, 0.0), heading=0.0, length=10.0, spacing=1.0)
    query = np.array([[-3.0, 4.0], [13.0, -4.0]])
    np.testing.assert_allclose(path.cross_track_distance(query), [5.0, 5.0], atol=ROUNDING)
    np.testing.assert_allclose(path.fraction_completed(query), [0.0, 1.0], atol=ROUNDING)


def test_cross_track_distance_to_a_circle_is_radius_difference() -> None:
    radius = 30.0
    path = Path.circle(radius, center=(2.0, 3.0), turns=1.0, spacing=0.5)
    rng = np.random.default_rng(7)
    distance_from_center = rng.uniform(0.0, 60.0, 500)
    angle = rng.uniform(-math.pi, math.pi, 500)
    query = np.array([2.0, 3.0]) + distance_from_center[:, None] * np.column_stack(
        (np.cos(angle), np.sin(angle))
    )
    # The polyline's chords lie inside the circle by at most the sagitta.
    tolerance = circle_sagitta(radius, path) + ROUNDING
    np.testing.assert_allclose(
        path.cross_track_distance(query), np.abs(distance_from_center - radius), atol=tolerance
    )


def test_closest_arc_length_on_a_circle_is_radius_times_angle() -> None:
    radius = 10.0
    path = Path.circle(radius, start_angle=0.0, turns=1.0, spacing=0.05)
    angle = np.linspace(0.1, 2 * math.pi - 0.1, 50)
    query = 12.0 * np.column_stack((np.cos(angle), np.sin(angle)))
    # Outside a convex polygon, a point projects onto a vertex over its whole exterior angle,
    # so the closest arc length is off by at most half a segment (here < 0.05 [BL]).
    segment = float(np.max(np.diff(path.arc_length())))
    np.testing.assert_allclose(path.closest_arc_length(query), radius * angle, atol=segment)


def test_distance_queries_refuse_bad_points_and_accept_none() -> None:
    path = Path.line(length=5.0)
    assert path.cross_track_distance(np.empty((0, 2))).shape == (0,)
    with pytest.raises(ParameterError, match="points"):
        path.cross_track_distance(np.array([[0.0, math.nan]]))
    with pytest.raises(ParameterError, match="shape"):
        path.cross_track_distance(np.array([0.0, 1.0]))
