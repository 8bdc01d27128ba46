"""Station keeping: hold a point and a heading (beyond the paper; ``docs/tracking.md``).

The guidance turns the task into the targets ``(u_ref, theta_target)`` a tracking policy
already takes. With ``r`` the distance from the body's centre to the station point P:

* **far** (``r > near_radius``): pure pursuit of the single point P, theta_target = the
  bearing of P, and ``u_ref = min(u_max, k r)``;
* **near** (``r <= near_radius``): theta_target = the station heading psi, and
  ``u_ref = min(u_max, k max(0, ahead))`` with ``ahead = (P - x) . (cos psi, sin psi)`` the
  distance still to go along psi: the body cannot swim backwards, so once P is abeam or
  behind it the law asks it to stop (u_ref = 0), not to swim on away from P.

The speed goes to zero at the point; what is left is the body's own oscillation (a
swimmer's tail beat, a sleigh's gait) and its drift. Metrics (:func:`station_metrics`) are
taken after a transient: the mean and maximum distance from P [BL], the mean and maximum
abs(wrap(psi - theta)) [rad] (against the station heading, whatever the guidance asked),
and the share of the time spent within ``near_radius``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kutta import checks
from kutta.errors import ParameterError
from kutta.frames import wrap_angle

#: Default station point [BL]: 20 BL ahead of a body starting at the origin along +x.
DEFAULT_POINT = (20.0, 0.0)
#: Default gain k of the speed law [1/s]: u_ref = 1 BL/s at 10 BL from the point.
DEFAULT_GAIN = 0.1
#: Default largest reference speed u_max [BL/s].
DEFAULT_MAX_SPEED = 1.0
#: Default radius within which the station heading replaces the bearing [BL].
DEFAULT_NEAR_RADIUS = 5.0
#: Largest u_max accepted [BL/s] (the task's largest target speed, kutta.envs.task).
MAX_SPEED_LIMIT = 10.0


@dataclass(frozen=True)
class StationParams:
    """Validated settings of the station-keeping guidance (module docstring).

    Attributes:
        point: (x, y) of the station P in the world frame [BL], finite.
        heading: psi, the heading to hold at P [rad], finite (stored wrapped to (-pi, pi]).
        gain: k [1/s], > 0.
        max_speed: u_max [BL/s], in (0, :data:`MAX_SPEED_LIMIT`].
        near_radius: [BL], >= 0 (0: the bearing is chased until the body is on P).
    """

    point: tuple[float, float] = DEFAULT_POINT
    heading: float = 0.0
    gain: float = DEFAULT_GAIN
    max_speed: float = DEFAULT_MAX_SPEED
    near_radius: float = DEFAULT_NEAR_RADIUS

    def __post_init__(self) -> None:
        point = checks.finite_array("point", self.point, (2,))
        object.__setattr__(self, "point", (float(point[0]), float(point[1])))
        object.__setattr__(self, "heading", wrap_angle(checks.finite("heading", self.heading)))
        object.__setattr__(self, "gain", checks.positive("gain", self.gain))
        speed = checks.positive("max_speed", self.max_speed)
        if speed > MAX_SPEED_LIMIT:
            raise ParameterError(
                f"max_speed must be at most {MAX_SPEED_LIMIT} BL/s (the task's largest "
                f"target speed), got {speed!r}"
            )
        object.__setattr__(self, "max_speed", speed)
        object.__setattr__(
            self, "near_radius", checks.non_negative("near_radius", self.near_radius)
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready settings (the heading in radians)."""
        return {
            "point": list(self.point),
            "heading": self.heading,
            "gain": self.gain,
            "max_speed": self.max_speed,
            "near_radius": self.near_radius,
        }


class StationKeeping:
    """The guidance law: the targets ``(u_ref, theta_target)`` for a body at ``(x, y)``.

    >>> StationKeeping(StationParams(point=(20.0, 0.0))).targets(0.0, 0.0)
    (1.0, 0.0)
    """

    def __init__(self, params: StationParams | None = None) -> None:
        self.params = params if params is not None else StationParams()

    def targets(self, x: float, y: float) -> tuple[float, float]:
        """``(u_ref [BL/s], theta_target [rad])`` for a body centred at world ``(x, y)`` [BL]."""
        p = self.params
        dx, dy = p.point[0] - checks.finite("x", x), p.point[1] - checks.finite("y", y)
        distance = math.hypot(dx, dy)
        if distance > p.near_radius:
            return min(p.max_speed, p.gain * distance), math.atan2(dy, dx)
        ahead = dx * math.cos(p.heading) + dy * math.sin(p.heading)
        return min(p.max_speed, p.gain * max(0.0, ahead)), p.heading


def station_metrics(
    times: np.ndarray,
    position: np.ndarray,
    theta: np.ndarray,
    params: StationParams,
    transient: float,
) -> dict[str, float]:
    """Station-keeping metrics over the rows after ``transient`` [s].

    Args:
        times: (T,) float64, time of each row [s].
        position: (T, 2) float64, world position of the body's centre [BL].
        theta: (T,) float64, heading [rad], any value.
        params: the station (point, heading, near radius).
        transient: [s], >= 0; rows with ``times >= transient`` count, and there must be one.

    Returns:
        ``mean_distance``, ``max_distance`` [BL], ``mean_abs_heading_error``,
        ``max_abs_heading_error`` [rad] (against psi), ``fraction_near`` (share of the
        counted rows within ``near_radius``), ``transient`` and ``duration`` [s].
    """
    t = checks.finite_array("times", times, (None,))
    where = checks.finite_array("position", position, (t.size, 2))
    heading = checks.finite_array("theta", theta, (t.size,))
    start = checks.non_negative("transient", transient)
    counted = t >= start
    if not np.any(counted):
        last = float(t[-1]) if t.size else 0.0
        raise ParameterError(
            f"transient {start!r} s leaves no row to measure (the run ends at {last!r} s); "
            "allowed: a transient shorter than the run"
        )
    distance = np.hypot(*(where[counted] - np.array(params.point)).T)
    error = np.abs(wrap_angle(params.heading - heading[counted]))
    return {
        "mean_distance": float(np.mean(distance)),
        "max_distance": float(np.max(distance)),
        "mean_abs_heading_error": float(np.mean(error)),
        "max_abs_heading_error": float(np.max(error)),
        "fraction_near": float(np.mean(distance <= params.near_radius)),
        "transient": start,
        "duration": float(t[-1]),
    }


def ideal_station(
    params: StationParams,
    start: tuple[float, float],
    dt: float,
    seconds: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ideal station keeper: a point moving at u_ref along theta_target, turning instantly.

    The floor of :func:`station_metrics`, as the ideal pursuer is of path tracking. Its
    heading is theta_target (the station heading once within ``near_radius``).

    Args:
        params: the station.
        start: (x, y) world start [BL].
        dt: control step [s], > 0.
        seconds: run time [s], > 0 (``round(seconds / dt)`` steps, at least 1).

    Returns:
        ``(times (T,) [s], position (T, 2) [BL], heading (T,) [rad])``, row k after step k.
    """
    step = checks.positive("dt", dt)
    total = checks.positive("seconds", seconds)
    origin = checks.finite_array("start", start, (2,))
    guidance = StationKeeping(params)
    x, y = float(origin[0]), float(origin[1])
    rows = []
    for k in range(max(round(total / step), 1)):
        u, heading = guidance.targets(x, y)
        x, y = x + u * step * math.cos(heading), y + u * step * math.sin(heading)
        rows.append(((k + 1) * step, x, y, heading))
    data = np.array(rows)
    return data[:, 0], data[:, 1:3], data[:, 3]
