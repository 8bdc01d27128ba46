"""Closed-loop path tracking: pure pursuit gives theta_target, a policy swims it.

At every control step the pursuer (sight horizon d) sets the target heading from the
body's position, the piecewise-constant schedule sets the target speed, and the policy
maps the observation ``(u, omega, theta_e, u_t)`` to an action (paper, Fig. 9).

Beside the body's own errors a run reports the pursuit-geometry floor (the ideal pursuer of
:mod:`kutta.tracking.ideal` on the same path, schedule, d and dt) and the speed as progress
along the path (:mod:`kutta.tracking.progress`), beside the body-frame speed error.

**Speed loop (beyond the paper).** The paper gives the policy u_t = u_ref. A swimmer's
progress along a path falls short of its body-frame speed (its velocity swings about the
heading with every stroke, and a policy trained on eq. 13 undershoots u_t), so with
``speed_gain`` k > 0 [1/s] the policy is given u_t = u_ref + b instead, b integrating the
progress the body lags behind the reference: b += k (u_ref dt - (s_k - s_(k-1))), s the
body's closest arc length, b kept within [-u_ref / 2, u_ref] (and u_t within the
environment's range). k = 0 (the default) is the paper's loop.

**Heading trim (beyond the paper).** A trained policy can hold a steady heading bias: at a
constant theta_t its mean heading is theta_t - beta for some small beta (0.01-0.06 rad
measured). Pure pursuit turns that into a lateral offset of about d beta on a line. With
``heading_gain`` k_h > 0 [1/s] the policy is given theta_t + c instead, c integrating the
heading error the body holds against the pursuer's own target: c += k_h wrap(theta_t -
theta) dt, kept within +-:data:`~kutta.experiments.speed_loop.HEADING_TRIM_LIMIT`. In
steady state c = beta and the body's mean heading is the pursuer's. k_h = 0 (the default)
is the paper's loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from kutta import checks
from kutta.envs.swimming_env import SwimmingEnv
from kutta.errors import ParameterError
from kutta.experiments.speed_loop import heading_trim, speed_loop_boost, speed_loop_target
from kutta.frames import wrap_angle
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
        schedule, d and dt (the pursuit-geometry floor), or None; u_target: (T,) the
        target speed the policy was given during step k (u_ref plus the speed loop's
        boost), or None: u_ref; speed_gain: the speed loop's k [1/s] (0: none, the paper's);
        heading_trim: (T,) the heading trim c added to theta_target during step k [rad], or
        None: none; heading_gain: the heading trim's k_h [1/s] (0: none, the paper's).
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
    u_target: np.ndarray | None = None
    speed_gain: float = 0.0
    heading_trim: np.ndarray | None = None
    heading_gain: float = 0.0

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
        * ``sight_horizon`` d [BL] when recorded; ``speed_gain`` k [1/s] and, with the
          speed loop's targets, ``mean_speed_boost`` = mean (u_t - u_ref) [BL/s];
          ``heading_gain`` k_h [1/s] and, with a recorded trim, ``mean_heading_trim``
          [rad];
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
        metrics["speed_gain"] = self.speed_gain
        if self.u_target is not None:
            metrics["mean_speed_boost"] = float(np.mean(self.u_target - self.u_reference))
        metrics["heading_gain"] = self.heading_gain
        if self.heading_trim is not None:
            metrics["mean_heading_trim"] = float(np.mean(self.heading_trim))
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
    speed_gain: float = 0.0,
    heading_gain: float = 0.0,
) -> TrackingResult:
    """Track ``path`` with ``policy`` in ``env`` until the path ends or ``max_seconds``.

    The body starts at rest on the path's first point, heading along its first segment.
    ``env`` must allow episodes of at least ``max_seconds`` (``episode_seconds``). The
    result holds the body's progress (speed measured over ``progress_window`` [s], at least
    two control steps) and the ideal pursuer's run on the same path, schedule, d and dt.
    ``speed_gain`` > 0 closes the speed loop of the module docstring, ``heading_gain`` > 0
    its heading trim.
    """
    max_seconds = checks.positive("max_seconds", max_seconds)
    window = validate_progress_window(progress_window, env.config.dt)
    gain = checks.non_negative("speed_gain", speed_gain)
    trim_gain = checks.non_negative("heading_gain", heading_gain)
    dt = env.config.dt
    if env.config.episode_seconds + 1e-9 < max_seconds:
        raise ParameterError(
            f"the environment's episodes ({env.config.episode_seconds} s) are shorter than "
            f"max_seconds ({max_seconds} s)"
        )
    pursuer = PurePursuit(path, sight_horizon)
    look_back = PROGRESS_WINDOW * pursuer.sight_horizon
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
    steps = round(max_seconds / dt)
    boost, arc, trim = 0.0, 0.0, 0.0
    trims: list[float] = []
    for _ in range(steps):
        target = pursuer.target_heading(info["x"], info["y"])
        indices.append(pursuer.target_index)
        reference = schedule.at(info["time"])
        commanded = float(speed_loop_target(reference, boost))
        heading = wrap_angle(target + trim) if trim_gain > 0.0 else target
        observation = env.set_targets(u_target=commanded, theta_target=heading)
        action = np.asarray(policy(observation), dtype=np.float32).reshape(1)
        trims.append(trim)
        observation, _, _, truncated, info = env.step(np.clip(action, -1.0, 1.0))
        if trim_gain > 0.0:
            trim = heading_trim(trim, trim_gain, wrap_angle(target - info["theta"]), dt)
        if gain > 0.0:
            here = np.array([[info["x"], info["y"]]])
            now = progress_along(path, here, np.array([pursuer.target_index]), look_back)
            lag = reference * dt - (float(now[0]) - arc)
            boost = float(speed_loop_boost(boost, gain, lag, reference))
            arc = float(now[0])
        rows.append(
            [
                info["time"],
                info["x"],
                info["y"],
                info["theta"],
                info["u"],
                info["omega"],
                info["torque"],
                reference,
                target,
                info["u_target"],
            ]
        )
        if pursuer.finished or truncated:
            break
    data = np.array(rows)
    position = data[:, 1:3]
    progress = progress_along(path, position, np.array(indices), look_back)
    return TrackingResult(
        t=data[:, 0],
        position=position,
        theta=data[:, 3],
        u=data[:, 4],
        omega=data[:, 5],
        torque=data[:, 6],
        u_reference=data[:, 7],
        theta_target=data[:, 8],
        u_target=data[:, 9],
        speed_gain=gain,
        heading_trim=np.array(trims) if trim_gain > 0.0 else None,
        heading_gain=trim_gain,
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
