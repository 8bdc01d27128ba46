"""Reference paths for path tracking: polylines in the world frame (the paper's Fig. 9).

A path is a sequence of N >= 2 points ``(X_i, Y_i)`` joined by straight segments, the
"sequential list of points" of the paper's pure pursuit paragraph. Lengths are in body
lengths [BL] for the swimmer and in the sleigh's own dimensionless length unit for the
sleigh; kutta does not convert between them. Angles are radians, counter-clockwise from the
world X axis.

Constructors give the paper's three test paths (a line, a sinusoid, a circle) and two beyond
the paper (a square, a figure-eight: corners, and turns of both signs); paths can be read
from and written to a two-column CSV file ``x,y``. Distance queries are vectorised over
points and work segment by segment, so they are exact for the polyline (not for the curve it
samples: a circle's chords lie inside it by at most the sagitta ``R (1 - cos(dphi / 2))``).
"""

from __future__ import annotations

import math
import os
import pathlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from kutta import checks, fileio
from kutta.errors import ParameterError

#: Default distance between consecutive points of a constructed path [BL].
DEFAULT_SPACING = 0.5

#: Consecutive points closer than this are refused as duplicates [BL].
MIN_SEGMENT_LENGTH = 1e-9

#: Largest coordinate accepted [BL]: far beyond any swim, far from float64 overflow.
MAX_COORDINATE = 1e9

#: Most point-segment pairs held in memory at once by the distance queries [-].
_PAIRS_PER_CHUNK = 1 << 20

#: Most segments a constructed path may have [-].
MAX_SEGMENTS = 10_000_000

#: Perimeter of the lemniscate of Bernoulli of half-width 1 (2 varpi, varpi the lemniscate
#: constant): Gamma(1/4)^2 / sqrt(2 pi) [-].
LEMNISCATE_PERIMETER = math.gamma(0.25) ** 2 / math.sqrt(2.0 * math.pi)

#: Header line accepted (and written) at the top of a path CSV file.
CSV_HEADER = "x,y"


def _first_duplicate(points: np.ndarray) -> int | None:
    """Index i of the first pair (i, i + 1) closer than :data:`MIN_SEGMENT_LENGTH`, if any."""
    lengths = np.hypot(*np.diff(points, axis=0).T)
    short = np.flatnonzero(lengths < MIN_SEGMENT_LENGTH)
    return int(short[0]) if short.size else None


def _point(name: str, value: Any) -> np.ndarray:
    """A (2,) float64 point from ``value``, refused unless finite."""
    return checks.finite_array(name, value, (2,))


def _rotate(local: np.ndarray, heading: float) -> np.ndarray:
    """Rotate (N, 2) points counter-clockwise by ``heading`` [rad]."""
    c, s = math.cos(heading), math.sin(heading)
    return np.column_stack((c * local[:, 0] - s * local[:, 1], s * local[:, 0] + c * local[:, 1]))


def _segment_count(name: str, extent: float, spacing: float) -> int:
    """Whole number of segments of at most ``spacing`` covering ``extent`` (at least one)."""
    count = math.ceil(extent / spacing - 1e-9)  # 1e-9 [-]: length = k * spacing gives k
    if count > MAX_SEGMENTS:
        raise ParameterError(
            f"{name}: {extent!r} / spacing {spacing!r} needs {count} segments; "
            f"allowed: at most {MAX_SEGMENTS:,} (increase spacing)"
        )
    return max(count, 1)


def _direction_sign(value: Any) -> float:
    """+1.0 for ``counter_clockwise`` True, -1.0 for False; anything else is refused."""
    if not isinstance(value, bool | np.bool_):
        raise ParameterError(f"counter_clockwise must be True or False, got {value!r}")
    return 1.0 if value else -1.0


def _legs(corners: np.ndarray, spacing: float) -> np.ndarray:
    """Points of the straight legs between consecutive rows of (M, 2) ``corners`` [BL], each
    leg cut into equal segments no longer than ``spacing`` [BL]; every corner is a point."""
    steps = np.diff(corners, axis=0)
    lengths = np.hypot(*steps.T)
    # 1e-9 [-] as in _segment_count: a leg of k * spacing gets k segments.
    counts = np.maximum(np.ceil(lengths / spacing - 1e-9), 1).astype(np.int64)
    leg = np.repeat(np.arange(counts.size), counts)
    ends = np.cumsum(counts)
    within = np.arange(int(ends[-1])) - np.repeat(ends - counts, counts) + 1
    points = corners[leg] + (within / counts[leg])[:, None] * steps[leg]
    points[ends - 1] = corners[1:]  # the corners themselves, free of rounding
    return np.vstack((corners[:1], points))


@dataclass(frozen=True, eq=False)
class Path:
    """A reference path: an immutable polyline in the world frame.

    Attributes:
        points: (N, 2) float64, vertices ``(X_i, Y_i)`` in the world frame [BL], N >= 2,
            finite, no two consecutive points closer than :data:`MIN_SEGMENT_LENGTH`.
            The array is a read-only copy of what was passed in.

    >>> Path.line((0.0, 0.0), heading=0.0, length=10.0, spacing=2.5).points[:, 0].tolist()
    [0.0, 2.5, 5.0, 7.5, 10.0]
    """

    points: np.ndarray

    def __post_init__(self) -> None:
        points = np.array(checks.finite_array("points", self.points, (None, 2)))
        if points.size and np.max(np.abs(points)) > MAX_COORDINATE:
            index = int(np.argmax(np.max(np.abs(points), axis=1)))
            raise ParameterError(
                f"points[{index}] = {points[index].tolist()} lies too far out; allowed: "
                f"coordinates within +-{MAX_COORDINATE:g} BL"
            )
        if points.shape[0] < 2:
            raise ParameterError(
                f"points must hold at least 2 points, got {points.shape[0]}; allowed: N >= 2"
            )
        duplicate = _first_duplicate(points)
        if duplicate is not None:
            raise ParameterError(
                f"points[{duplicate}] and points[{duplicate + 1}] coincide "
                f"({points[duplicate].tolist()}); allowed: consecutive points at least "
                f"{MIN_SEGMENT_LENGTH} apart"
            )
        points.setflags(write=False)
        object.__setattr__(self, "points", points)

    # ---------------------------------------------------------------- constructors

    @classmethod
    def line(
        cls,
        start: Any = (0.0, 0.0),
        heading: float = 0.0,
        length: float = 100.0,
        spacing: float = DEFAULT_SPACING,
    ) -> Path:
        """A straight line from ``start`` [BL], (2,), in direction ``heading`` [rad].

        The ``length`` [BL] is divided into equal segments no longer than ``spacing`` [BL].
        """
        origin = _point("start", start)
        angle = checks.finite("heading", heading)
        extent = checks.positive("length", length)
        count = _segment_count("length", extent, checks.positive("spacing", spacing))
        along = np.linspace(0.0, extent, count + 1)
        return cls(origin + _rotate(np.column_stack((along, np.zeros_like(along))), angle))

    @classmethod
    def sinusoid(
        cls,
        amplitude: float = 10.0,
        wavelength: float = 100.0,
        length: float = 200.0,
        spacing: float = DEFAULT_SPACING,
        heading: float = 0.0,
        start: Any = (0.0, 0.0),
    ) -> Path:
        """The curve ``eta = amplitude sin(2 pi xi / wavelength)``, ``0 <= xi <= length``.

        ``xi`` runs along the axis of direction ``heading`` [rad] from ``start`` [BL], (2,),
        and ``eta`` across it (counter-clockwise positive); ``amplitude``, ``wavelength`` and
        ``length`` are in [BL], and ``spacing`` [BL] is the largest step in ``xi`` (points are
        further apart where the curve is steep).
        """
        origin = _point("start", start)
        height = checks.finite("amplitude", amplitude)
        period = checks.positive("wavelength", wavelength)
        extent = checks.positive("length", length)
        angle = checks.finite("heading", heading)
        count = _segment_count("length", extent, checks.positive("spacing", spacing))
        along = np.linspace(0.0, extent, count + 1)
        across = height * np.sin(2.0 * np.pi * along / period)
        return cls(origin + _rotate(np.column_stack((along, across)), angle))

    @classmethod
    def circle(
        cls,
        radius: float = 30.0,
        center: Any = (0.0, 0.0),
        start_angle: float = 0.0,
        turns: float = 1.0,
        spacing: float = DEFAULT_SPACING,
        counter_clockwise: bool = True,
    ) -> Path:
        """A circle (or an arc, or several laps) of ``radius`` [BL] about ``center`` [BL], (2,).

        The path starts at polar angle ``start_angle`` [rad] about the centre and runs
        ``turns`` laps [-] (1.0 closes the circle: its last point is its first), in equal arcs
        no longer than ``spacing`` [BL] and at least three of them.
        """
        middle = _point("center", center)
        size = checks.positive("radius", radius)
        phase = checks.finite("start_angle", start_angle)
        laps = checks.positive("turns", turns)
        sign = _direction_sign(counter_clockwise)
        sweep = 2.0 * np.pi * laps
        count = max(
            _segment_count("arc length", sweep * size, checks.positive("spacing", spacing)), 3
        )
        angles = phase + sign * np.linspace(0.0, sweep, count + 1)
        return cls(middle + size * np.column_stack((np.cos(angles), np.sin(angles))))

    @classmethod
    def square(
        cls,
        side: float = 60.0,
        start: Any = (0.0, 0.0),
        heading: float = 0.0,
        laps: float = 1.0,
        spacing: float = DEFAULT_SPACING,
        counter_clockwise: bool = True,
    ) -> Path:
        """A square of ``side`` [BL] run ``laps`` times [-], from the middle of one side.

        The path starts at ``start`` [BL], (2,), heading along ``heading`` [rad], and turns
        by +90 degrees (``counter_clockwise``) or -90 degrees at each corner; its length is
        ``4 side laps`` exactly, and 1.0 lap closes it (its last point is its first). Every
        corner is a point of the polyline; each side is cut into equal segments no longer
        than ``spacing`` [BL].

        >>> Path.square(side=2.0, spacing=1.0).points[:4].tolist()
        [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 2.0]]
        """
        origin = _point("start", start)
        size = checks.positive("side", side)
        angle = checks.finite("heading", heading)
        count = checks.positive("laps", laps)
        step = checks.positive("spacing", spacing)
        sign = _direction_sign(counter_clockwise)
        total = 4.0 * size * count
        # Every leg is at least one segment, and there are about total / side of them.
        _segment_count("laps", total, min(step, size))
        # Arc length of each corner from the start: side / 2, then every side.
        corner_arcs = np.arange(0.5 * size, total - 1e-9 * size, size)  # 1e-9: no stub leg
        half = 0.5 * size
        cycle = np.array([[half, 0.0], [half, size], [-half, size], [-half, 0.0]])
        corners = cycle[np.arange(corner_arcs.size) % 4]
        end = _square_point(4.0 * size * (count - math.floor(count)), size)
        local = np.vstack(([0.0, 0.0], corners, end))
        local[:, 1] *= sign
        return cls(origin + _rotate(_legs(local, step), angle))

    @classmethod
    def figure_eight(
        cls,
        half_width: float = 60.0,
        start: Any = (0.0, 0.0),
        heading: float = 0.0,
        laps: float = 1.0,
        spacing: float = DEFAULT_SPACING,
        counter_clockwise: bool = True,
    ) -> Path:
        """A lemniscate of Bernoulli run ``laps`` times [-], from the tip of one lobe.

        ``half_width`` a [BL] is the distance from the crossing to either tip: about the
        crossing the curve is ``a (cos t, sin t cos t) / (1 + sin^2 t)``, a lap is
        ``LEMNISCATE_PERIMETER * a = 5.2441 a`` long, its curvature runs from 0 at the
        crossing to ``3 / a`` at the tips, and its branches cross at 90 degrees. The path
        starts at the tip at ``start`` [BL], (2,), heading along ``heading`` [rad]; it turns
        its first lobe counter-clockwise (``counter_clockwise``, the crossing ``a`` to the
        left of the start) or clockwise (to the right), the second lobe the other way, and
        1.0 lap closes it. Points are equally spaced in ``t`` with chords no longer than
        ``spacing`` [BL] (closer near the crossing, where ``ds/dt = a / sqrt(2)``); the
        tips and the crossing are points of the polyline.
        """
        origin = _point("start", start)
        size = checks.positive("half_width", half_width)
        angle = checks.finite("heading", heading)
        count = checks.positive("laps", laps)
        step = checks.positive("spacing", spacing)
        sign = _direction_sign(counter_clockwise)
        _segment_count("laps", 2.0 * math.pi * size * count, step)
        # ds/dt = a / sqrt(1 + sin^2 t) <= a: a step dt = 2 pi / n keeps chords <= spacing.
        per_lap = 4 * math.ceil(2.0 * math.pi * size / (4.0 * step) - 1e-9)  # quarters kept
        end = 2.0 * math.pi * count
        whole = math.floor(count * per_lap + 1e-9)
        t = 2.0 * math.pi * np.arange(whole + 1) / per_lap
        if end - t[-1] > 1e-6 * (2.0 * math.pi / per_lap):  # [-]: no stub segment at the end
            t = np.append(t, end)
        else:
            t[-1] = end
        scale = size / (1.0 + np.sin(t) ** 2)
        local = np.column_stack((scale * np.cos(t) - size, sign * scale * np.sin(t) * np.cos(t)))
        return cls(origin + _rotate(local, angle - sign * 0.5 * math.pi))

    @classmethod
    def from_csv(cls, path: str | os.PathLike[str]) -> Path:
        """Read a path from a CSV file of two columns ``x,y`` [BL], one point a line.

        An optional first line ``x,y`` is a header; blank lines and lines starting with ``#``
        are skipped. A malformed file is refused with its line and column numbers.
        """
        file = pathlib.Path(path)
        try:
            text = file.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ParameterError(f"path file {file} does not exist") from None
        except (UnicodeDecodeError, IsADirectoryError) as error:
            raise ParameterError(f"{file}: not a readable UTF-8 text file ({error})") from None
        rows, line_numbers = _parse_csv(text, str(file))
        if len(rows) < 2:
            raise ParameterError(
                f"{file}: holds {len(rows)} point(s); allowed: at least 2 points (rows x,y)"
            )
        points = np.array(rows, dtype=np.float64)
        far = np.flatnonzero(np.max(np.abs(points), axis=1) > MAX_COORDINATE)
        if far.size:
            raise ParameterError(
                f"{file}: the point on line {line_numbers[far[0]]} ({rows[far[0]]}) lies too "
                f"far out; allowed: coordinates within +-{MAX_COORDINATE:g} BL"
            )
        duplicate = _first_duplicate(points)
        if duplicate is not None:
            raise ParameterError(
                f"{file}: the points on lines {line_numbers[duplicate]} and "
                f"{line_numbers[duplicate + 1]} coincide ({rows[duplicate]}); allowed: "
                f"consecutive points at least {MIN_SEGMENT_LENGTH} apart"
            )
        return cls(points)

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """Write the points atomically as CSV with a header ``x,y``; exact round trip."""
        lines = [CSV_HEADER] + [f"{float(x)!r},{float(y)!r}" for x, y in self.points]
        fileio.write_text(path, "\n".join(lines) + "\n")

    # ---------------------------------------------------------------- geometry

    @property
    def point_count(self) -> int:
        """Number of vertices N."""
        return int(self.points.shape[0])

    @property
    def length(self) -> float:
        """Total length of the polyline [BL]."""
        return float(self.arc_length()[-1])

    def arc_length(self) -> np.ndarray:
        """(N,) float64, arc length [BL] from the first point to each vertex (starts at 0)."""
        segments = np.hypot(*np.diff(self.points, axis=0).T)
        return np.concatenate(([0.0], np.cumsum(segments)))

    def cross_track_distance(self, points: Any) -> np.ndarray:
        """(K,) float64, distance [BL] from each of (K, 2) world-frame points [BL] to the path.

        The distance is unsigned: the shortest distance to any segment of the polyline.
        """
        return self._project(points)[0]

    def closest_arc_length(self, points: Any) -> np.ndarray:
        """(K,) float64, arc length [BL] of the path point closest to each of (K, 2) points.

        Ties (a point equally far from two parts of the path) go to the earlier part.
        """
        return self._project(points)[1]

    def fraction_completed(self, points: Any) -> np.ndarray:
        """(K,) float64 in [0, 1], :meth:`closest_arc_length` over :attr:`length`."""
        return self.closest_arc_length(points) / self.length

    def _project(self, points: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(distance, arc_length)`` of the closest path point, each (K,), chunked over K."""
        query = checks.finite_array("points", points, (None, 2))
        start = self.points[:-1]
        step = np.diff(self.points, axis=0)
        step_squared = np.einsum("ij,ij->i", step, step)
        cumulative = self.arc_length()
        distance = np.empty(query.shape[0])
        arc = np.empty(query.shape[0])
        chunk = max(1, _PAIRS_PER_CHUNK // start.shape[0])
        for first in range(0, query.shape[0], chunk):
            block = query[first : first + chunk, None, :] - start[None, :, :]
            fraction = np.clip(np.einsum("kij,ij->ki", block, step) / step_squared, 0.0, 1.0)
            offset = block - fraction[:, :, None] * step[None, :, :]
            squared = np.einsum("kij,kij->ki", offset, offset)
            nearest = np.argmin(squared, axis=1)
            rows = np.arange(nearest.size)
            distance[first : first + chunk] = np.sqrt(squared[rows, nearest])
            arc[first : first + chunk] = cumulative[nearest] + fraction[rows, nearest] * np.sqrt(
                step_squared[nearest]
            )
        return distance, arc


def _square_point(arc: float, side: float) -> np.ndarray:
    """(2,) point [BL] at ``arc`` [BL] along a counter-clockwise square of ``side`` [BL] that
    starts at the origin, in the middle of its bottom side, heading along +x."""
    half = 0.5 * side
    along = arc % (4.0 * side)
    if along < half:
        return np.array([along, 0.0])
    if along < half + side:
        return np.array([half, along - half])
    if along < half + 2.0 * side:
        return np.array([half - (along - half - side), side])
    if along < half + 3.0 * side:
        return np.array([-half, side - (along - half - 2.0 * side)])
    return np.array([-half + (along - half - 3.0 * side), 0.0])


def _parse_csv(text: str, source: str) -> tuple[list[list[float]], list[int]]:
    """Rows ``[x, y]`` of a path CSV and the 1-based line number of each."""
    rows: list[list[float]] = []
    line_numbers: list[int] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if not rows and line.replace(" ", "").lower() == CSV_HEADER:
            continue
        cells = line.split(",")
        if len(cells) != 2:
            raise ParameterError(
                f"{source}: line {number} has {len(cells)} column(s) ({line!r}); "
                "allowed: exactly 2 columns x,y"
            )
        row = []
        for column, (cell, name) in enumerate(zip(cells, ("x", "y"), strict=True), start=1):
            try:
                value = float(cell)
            except ValueError:
                raise ParameterError(
                    f"{source}: line {number}, column {column} ({name}) is {cell.strip()!r}, "
                    "not a number; allowed: finite decimal numbers"
                ) from None
            if not math.isfinite(value):
                raise ParameterError(
                    f"{source}: line {number}, column {column} ({name}) is {value!r}; "
                    "allowed: finite numbers"
                )
            row.append(value)
        rows.append(row)
        line_numbers.append(number)
    return rows, line_numbers
