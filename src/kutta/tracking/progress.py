"""Progress along a path: the body's closest arc length, and its rate (the progress speed).

The body-frame speed u of a swimming body is not how fast it moves along the path: a body
that wiggles across the path, or cuts inside a curve, swims more (or less) than it
progresses. The progress speed is the rate of change of the arc length ``s`` of the body's
closest path point. It is measured over a window of W seconds centred on each row, so
that a stroke's wiggle averages out:

    v_p(t_k) = (s(t_hi) - s(t_lo)) / (t_hi - t_lo),   [t_lo, t_hi] ~ [t_k - W/2, t_k + W/2]

where t_lo and t_hi are the first and last sample times in the window. Within W/2 of the
run's start or end the window is shifted to lie inside the run, keeping its width W (a
window cut to half would double the stroke's ripple there); a run shorter than W has one
window, the whole run. The run's start (time 0, arc length 0) is a sample. The
reference speed is averaged over the same window, ``(R(t_hi) - R(t_lo)) / (t_hi - t_lo)``
with ``R`` the reference distance (the integral of u_ref over time), so that a body that
progresses at exactly u_ref has zero progress-speed error, even where u_ref steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kutta import checks
from kutta.errors import ParameterError
from kutta.tracking.paths import Path

#: Window behind the pursuer's target, in sight horizons, where the body's progress is sought.
PROGRESS_WINDOW = 5.0

#: Default window of the progress speed [s]: longer than a stroke of either body (the
#: sleigh's gait tau = A sin t has a period of 6.3 s).
PROGRESS_SPEED_WINDOW = 10.0


def progress_along(
    path: Path, position: np.ndarray, indices: np.ndarray, window: float
) -> np.ndarray:
    """(T,) arc length [BL] of the body's closest path point, sought near the pursuer's target.

    Each of the (T, 2) positions [BL] is projected onto the part of the path from ``window``
    [BL] behind its step's target point (index in the (T,) int ``indices``) up to that
    point, so a path that meets or overlaps itself (a closed circle, 1.5 laps) does not
    count the start as the end.
    """
    arc = path.arc_length()
    progress = np.empty(position.shape[0])
    for index in np.unique(indices):
        last = max(int(index), 1)
        first = min(int(np.searchsorted(arc, arc[index] - window, side="left")), last - 1)
        piece = Path(path.points[first : last + 1])
        rows = indices == index
        progress[rows] = arc[first] + piece.closest_arc_length(position[rows])
    return progress


@dataclass(frozen=True)
class ProgressSpeed:
    """The progress speed of a run and the reference speed averaged the same way.

    Attributes:
        speed: (T,) float64, v_p at each row [BL/s] (the module docstring's formula).
        reference: (T,) float64, u_ref averaged over the same window [BL/s].
        window: W [s].
    """

    speed: np.ndarray
    reference: np.ndarray
    window: float

    def metrics(self) -> dict[str, float]:
        """Mean v_p, mean abs(v_p - u_ref) and mean (v_p - u_ref) [BL/s], the window [s]."""
        error = self.speed - self.reference
        return {
            "mean_progress_speed": float(np.mean(self.speed)),
            "mean_progress_speed_error": float(np.mean(np.abs(error))),
            "mean_progress_speed_bias": float(np.mean(error)),
            "progress_window": self.window,
        }


def progress_speed(
    times: np.ndarray,
    progress: np.ndarray,
    u_reference: np.ndarray,
    window: float = PROGRESS_SPEED_WINDOW,
    start: tuple[float, float] = (0.0, 0.0),
) -> ProgressSpeed:
    """The progress speed over a window of ``window`` [s] about each row (module docstring).

    Args:
        times: (T,) float64, increasing time of each row [s] (after its step).
        progress: (T,) float64, the body's closest arc length at each row [BL].
        u_reference: (T,) float64, the reference speed in force during each row's step,
            from the previous row's time (or ``start``'s) to its own [BL/s].
        window: W [s], > 0, at least twice the longest step so that every window holds
            two samples.
        start: ``(time [s], arc length [BL])`` before the first row (the start of the run).
    """
    t = checks.finite_array("times", times, (None,))
    s = checks.finite_array("progress", progress, (t.size,))
    u = checks.finite_array("u_reference", u_reference, (t.size,))
    width = checks.positive("progress window", window)
    if t.size == 0:
        raise ParameterError("a progress speed needs at least one row; got none")
    t0, s0 = checks.finite("start time", start[0]), checks.finite("start arc", start[1])
    clock = np.concatenate(([t0], t))
    steps = np.diff(clock)
    if np.any(steps <= 0.0):
        raise ParameterError("times must increase (and follow the start time)")
    if width < 2.0 * float(np.max(steps)):
        raise ParameterError(
            f"progress window must be at least twice the step ({2.0 * np.max(steps):g} s) "
            f"so that each window holds two samples, got {width!r}"
        )
    arc = np.concatenate(([s0], s))
    covered = np.concatenate(([0.0], np.cumsum(u * steps)))  # the reference distance R
    margin = 1e-9 * width  # [s]: a sample on the window's edge belongs to it
    first, last = float(clock[0]), float(clock[-1])
    opens = np.clip(t - 0.5 * width, first, max(first, last - width))
    closes = np.minimum(opens + width, last)
    low = np.searchsorted(clock, opens - margin, side="left")
    high = np.searchsorted(clock, closes + margin, side="right") - 1
    span = clock[high] - clock[low]
    speed = (arc[high] - arc[low]) / span
    reference = (covered[high] - covered[low]) / span
    return ProgressSpeed(speed, reference, width)
