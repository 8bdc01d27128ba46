"""Closed-loop path tracking: pure pursuit gives theta_target, a policy swims it.

At every control step the pursuer (sight horizon d) sets the target heading from the
body's position, the piecewise-constant schedule sets the target speed, and the policy
maps the observation ``(u, omega, theta_e, u_t)`` to an action (paper, Fig. 9).

Beside the body's own errors a run reports the pursuit-geometry floor (the ideal pursuer of
:mod:`kutta.tracking.ideal` on the same path, schedule, d and dt) and the speed as progress
along the path (:mod:`kutta.tracking.progress`), beside the body-frame speed error.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from kutta import checks
from kutta.envs.swimming_env import SwimmingEnv
from kutta.errors import ParameterError
from kutta.tracking import (
    PROGRESS_SPEED_WINDOW,
    PROGRESS_WINDOW,
    IdealPursuit,
    Path,
    ProgressSpeed,
    PurePursuit,
    ideal_pursuit,
    progress_along,
    progress_speed,
)

#: A policy: (4,) float32 observation -> (1,) action in [-1, 1].
Policy = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class SpeedSchedule:
    """A piecewise-constant reference speed: ``speeds[k]`` from ``times[k]`` on [s, BL/s].

    >>> SpeedSchedule.parse("0:1.0,150:1.5").at(200.0)
    1.5
    """

    times: tuple[float, ...]
    speeds: tuple[float, ...]

    def __post_init__(self) -> None:
        if not self.times or len(self.times) != len(self.speeds):
            raise ParameterError("a speed schedule needs as many start times as speeds, >= 1")
        if self.times[0] != 0.0:
            raise ParameterError(f"a speed schedule must start at time 0, got {self.times[0]}")
        if any(b <= a for a, b in zip(self.times, self.times[1:], strict=False)):
            raise ParameterError(f"speed schedule times must increase, got {list(self.times)}")
        for speed in self.speeds:
            checks.non_negative("speed", speed)

    @classmethod
    def parse(cls, spec: str) -> SpeedSchedule:
        """Parse ``"t0:u0,t1:u1,..."`` (times [s] from 0, increasing; speeds [BL/s] >= 0)."""
        times, speeds = [], []
        for item in spec.split(","):
            parts = item.split(":")
            if len(parts) != 2:
                raise ParameterError(
                    f"speed schedule item {item!r} must be TIME:SPEED, as in '0:1.0,150:1.5'"
                )
            times.append(checks.finite(f"time in {item!r}", parts[0]))
            speeds.append(checks.finite(f"speed in {item!r}", parts[1]))
        return cls(tuple(times), tuple(speeds))

    def at(self, time: float) -> float:
        """The reference speed at ``time`` [s]."""
        index = int(np.searchsorted(self.times, time, side="right")) - 1
        return self.speeds[max(index, 0)]


@dataclass(frozen=True)
class TrackingResult:
    """A tracked trajectory; arrays have one row per control step, (T,) or (T, 2).

    Row k is the state after control step k (time ``t[k] = (k + 1) dt``).

    Attributes:
        t: times [s]; position: (T, 2) world [BL]; theta: heading [rad]; u, omega:
        speed [BL/s] and yaw rate [rad/s]; torque: applied torque during step k;
        u_reference: the schedule's speed [BL/s]; theta_target: the pursuer's heading
        [rad]; cross_track: distance to the path [BL]; completed: fraction of the path's
        length reached; raw_action: (T,) the actor's raw output ``a`` of step k before the
        attenuation ``tau_m tanh(a / tau_m)`` (what the paper's Fig. 9 plots), or None
        when the policy is not an actor; torque_limit: ``tau_m`` of the environment, or
        None when not recorded; sight_horizon: pure pursuit's d [BL] (None: not recorded);
        progress: (T,) the body's closest arc length [BL], or None; progress_window: the
        progress speed's window [s]; ideal: the ideal pursuer's run on the same path,
        schedule, d and dt (the pursuit-geometry floor), or None.
    """

    t: np.ndarray
    position: np.ndarray
    theta: np.ndarray
    u: np.ndarray
    omega: np.ndarray
    torque: np.ndarray
    u_reference: np.ndarray
    theta_target: np.ndarray
    cross_track: np.ndarray
    completed: float
    raw_action: np.ndarray | None = None
    torque_limit: float | None = None
    sight_horizon: float | None = None
    progress: np.ndarray | None = None
    progress_window: float = PROGRESS_SPEED_WINDOW
    ideal: IdealPursuit | None = None

    def progress_speed(self) -> ProgressSpeed | None:
        """The progress speed and the window-averaged u_ref (None without ``progress``)."""
        if self.progress is None:
            return None
        return progress_speed(self.t, self.progress, self.u_reference, self.progress_window)

    def metrics(self) -> dict[str, float]:
        """The run's numbers (floats), by key:

        * ``mean_cross_track``, ``max_cross_track`` [BL]; ``mean_speed_error`` = mean
          abs(u - u_ref) and ``mean_speed_bias`` = mean (u - u_ref) [BL/s] (> 0 overshoots),
          u the body-frame speed; ``fraction_completed``; ``duration`` [s];
        * ``sight_horizon`` d [BL] when recorded;
        * with ``progress``: ``mean_progress_speed``, ``mean_progress_speed_error``,
          ``mean_progress_speed_bias`` [BL/s] and ``progress_window`` [s]
          (:class:`~kutta.tracking.ProgressSpeed`);
        * with ``ideal``: ``ideal_mean_cross_track``, ``ideal_max_cross_track`` [BL] and
          ``ideal_fraction_completed``, the pursuit-geometry floor.
        """
        metrics = {
            "mean_cross_track": float(np.mean(self.cross_track)),
            "max_cross_track": float(np.max(self.cross_track)),
            "mean_speed_error": float(np.mean(np.abs(self.u - self.u_reference))),
            "mean_speed_bias": float(np.mean(self.u - self.u_reference)),
            "fraction_completed": self.completed,
            "duration": float(self.t[-1]),
        }
        if self.sight_horizon is not None:
            metrics["sight_horizon"] = self.sight_horizon
        speed = self.progress_speed()
        if speed is not None:
            metrics.update(speed.metrics())
        if self.ideal is not None:
            metrics.update(self.ideal.metrics())
        return metrics


def track(
    env: SwimmingEnv,
    policy: Policy,
    path: Path,
    schedule: SpeedSchedule,
    sight_horizon: float,
    max_seconds: float,
    seed: int = 0,
    progress_window: float = PROGRESS_SPEED_WINDOW,
) -> TrackingResult:
    """Track ``path`` with ``policy`` in ``env`` until the path ends or ``max_seconds``.

    The body starts at rest on the path's first point, heading along its first segment.
    ``env`` must allow episodes of at least ``max_seconds`` (``episode_seconds``). The
    result holds the body's progress (speed measured over ``progress_window`` [s], at least
    two control steps) and the ideal pursuer's run on the same path, schedule, d and dt.
    """
    max_seconds = checks.positive("max_seconds", max_seconds)
    window = validate_progress_window(progress_window, env.config.dt)
    if env.config.episode_seconds + 1e-9 < max_seconds:
        raise ParameterError(
            f"the environment's episodes ({env.config.episode_seconds} s) are shorter than "
            f"max_seconds ({max_seconds} s)"
        )
    pursuer = PurePursuit(path, sight_horizon)
    start, heading = path.points[0], _initial_heading(path)
    observation, info = env.reset(
        seed=seed,
        options={
            "u_target": schedule.at(0.0),
            "theta_target": heading,
            "initial_state": [0.0, 0.0, start[0], start[1], heading],
        },
    )
    rows: list[list[float]] = []
    indices: list[int] = []
    steps = round(max_seconds / env.config.dt)
    for _ in range(steps):
        target = pursuer.target_heading(info["x"], info["y"])
        indices.append(pursuer.target_index)
        observation = env.set_targets(u_target=schedule.at(info["time"]), theta_target=target)
        action = np.asarray(policy(observation), dtype=np.float32).reshape(1)
        observation, _, _, truncated, info = env.step(np.clip(action, -1.0, 1.0))
        rows.append(
            [
                info["time"],
                info["x"],
                info["y"],
                info["theta"],
                info["u"],
                info["omega"],
                info["torque"],
                info["u_target"],
                target,
            ]
        )
        if pursuer.finished or truncated:
            break
    data = np.array(rows)
    position = data[:, 1:3]
    progress = progress_along(
        path, position, np.array(indices), PROGRESS_WINDOW * pursuer.sight_horizon
    )
    return TrackingResult(
        t=data[:, 0],
        position=position,
        theta=data[:, 3],
        u=data[:, 4],
        omega=data[:, 5],
        torque=data[:, 6],
        u_reference=data[:, 7],
        theta_target=data[:, 8],
        cross_track=path.cross_track_distance(position),
        completed=float(np.max(progress)) / path.length,
        sight_horizon=pursuer.sight_horizon,
        progress=progress,
        progress_window=window,
        ideal=ideal_pursuit(path, schedule.at, pursuer.sight_horizon, env.config.dt, max_seconds),
    )


def validate_progress_window(window: object, dt: float, name: str = "progress_window") -> float:
    """The progress speed's window [s]: finite, > 0 and at least two control steps ``dt``."""
    value = checks.positive(name, window)
    if value < 2.0 * dt:
        raise ParameterError(
            f"{name} must be at least two control steps ({2.0 * dt:g} s), got {value!r}"
        )
    return value


def _initial_heading(path: Path) -> float:
    first = path.points[1] - path.points[0]
    return math.atan2(first[1], first[0])
