"""The pursuit-geometry floor: what pure pursuit itself costs, whatever body swims it.

The ideal pursuer is a point that moves at the reference speed and turns instantly to pure
pursuit's heading: during each control step k it moves ``u_ref(t_k) dt`` along
theta_target, the heading pure pursuit gives from where it is at the start of the step.
It starts on the path's first point and stops, as a tracking run does, once the last point
is within the sight horizon d, or after the run's time. Its cross-track distance is not
zero: chasing a point d ahead cuts inside every curve (on a circle of radius R it settles
about ``R - sqrt(R^2 - d^2)`` inside) and every corner (on a square's 90-degree corner it
strays up to about 0.49 d from the path, integral 0.64 d^2 per corner [BL^2]). A
controller's cross-track distance is measured against this floor.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from kutta import checks
from kutta.tracking.paths import Path
from kutta.tracking.progress import PROGRESS_WINDOW, progress_along
from kutta.tracking.pursuit import PurePursuit

#: A reference speed law: time [s] -> u_ref [BL/s] >= 0.
SpeedLaw = Callable[[float], float]


@dataclass(frozen=True)
class IdealPursuit:
    """The ideal pursuer's run; arrays have one row per control step, (T,) or (T, 2).

    Row k is the point after step k (time ``t[k] = (k + 1) dt``).

    Attributes:
        t: times [s]; position: (T, 2) world [BL]; heading: theta_target flown during step
        k [rad]; u_reference: speed during step k [BL/s]; cross_track: distance to the path
        [BL]; progress: closest arc length [BL] (sought near the target, as for a body);
        sight_horizon: d [BL]; completed: fraction of the path's length reached.
    """

    t: np.ndarray
    position: np.ndarray
    heading: np.ndarray
    u_reference: np.ndarray
    cross_track: np.ndarray
    progress: np.ndarray
    sight_horizon: float
    completed: float

    def metrics(self) -> dict[str, float]:
        """``ideal_mean_cross_track``, ``ideal_max_cross_track`` [BL] and
        ``ideal_fraction_completed``: the floor, reported beside a controller's."""
        return {
            "ideal_mean_cross_track": float(np.mean(self.cross_track)),
            "ideal_max_cross_track": float(np.max(self.cross_track)),
            "ideal_fraction_completed": self.completed,
        }


def ideal_pursuit(
    path: Path,
    speed: SpeedLaw,
    sight_horizon: float,
    dt: float,
    max_seconds: float,
) -> IdealPursuit:
    """Run the ideal pursuer on ``path`` (module docstring).

    Args:
        path: the reference path (world frame [BL]).
        speed: u_ref at the start time of each step [s] -> [BL/s], finite and >= 0.
        sight_horizon: d [BL], > 0.
        dt: control step [s], > 0.
        max_seconds: longest run [s], > 0 (``round(max_seconds / dt)`` steps, at least 1).
    """
    step = checks.positive("dt", dt)
    seconds = checks.positive("max_seconds", max_seconds)
    pursuer = PurePursuit(path, sight_horizon)
    x, y = (float(v) for v in path.points[0])
    rows: list[tuple[float, float, float, float, float]] = []
    indices: list[int] = []
    for k in range(max(round(seconds / step), 1)):
        heading = pursuer.target_heading(x, y)
        indices.append(pursuer.target_index)
        u = checks.non_negative("reference speed", speed(k * step))
        x, y = x + u * step * math.cos(heading), y + u * step * math.sin(heading)
        rows.append(((k + 1) * step, x, y, heading, u))
        if pursuer.finished:
            break
    data = np.array(rows)
    position = data[:, 1:3]
    d = pursuer.sight_horizon
    progress = progress_along(path, position, np.array(indices), PROGRESS_WINDOW * d)
    return IdealPursuit(
        t=data[:, 0],
        position=position,
        heading=data[:, 3],
        u_reference=data[:, 4],
        cross_track=path.cross_track_distance(position),
        progress=progress,
        sight_horizon=d,
        completed=float(np.max(progress)) / path.length,
    )
