"""Closed-loop station keeping: hold a point and a heading with a tracking policy.

At every control step the guidance of :mod:`kutta.tracking.station` turns the body's
position into the targets ``(u_ref, theta_target)``, and the policy maps the observation
``(u, omega, theta_e, u_t)`` to an action, as in path tracking. Beyond the paper
(``docs/tracking.md``, "Station keeping").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kutta import checks
from kutta.envs.swimming_env import SwimmingEnv
from kutta.errors import ParameterError
from kutta.experiments.tracking_run import Policy
from kutta.frames import wrap_angle
from kutta.tracking import StationKeeping, StationParams, ideal_station, station_metrics

#: Default length of a station-keeping run [s].
DEFAULT_STATION_SECONDS = 200.0
#: Default transient left out of the metrics [s]: the approach from 20 BL at 1 BL/s and
#: the slow-down of the speed law (time constant 1 / k = 10 s) take about 40 s.
DEFAULT_TRANSIENT = 60.0


@dataclass(frozen=True)
class StationResult:
    """A station-keeping run; arrays have one row per control step, (T,) or (T, 2).

    Row k is the state after control step k (time ``t[k] = (k + 1) dt``).

    Attributes:
        t: times [s]; position: (T, 2) world [BL]; theta: heading [rad]; u, omega: speed
        [BL/s] and yaw rate [rad/s]; torque: applied during step k; u_reference,
        theta_target: the guidance's targets during step k [BL/s, rad]; params: the
        station; transient: [s] left out of the metrics; raw_action: the actor's raw
        outputs, or None; torque_limit: ``tau_m``, or None; ideal_t, ideal_position,
        ideal_heading: the ideal station keeper (:func:`kutta.tracking.ideal_station`) from
        the same start, same dt and length.
    """

    t: np.ndarray
    position: np.ndarray
    theta: np.ndarray
    u: np.ndarray
    omega: np.ndarray
    torque: np.ndarray
    u_reference: np.ndarray
    theta_target: np.ndarray
    params: StationParams
    transient: float
    ideal_t: np.ndarray
    ideal_position: np.ndarray
    ideal_heading: np.ndarray
    raw_action: np.ndarray | None = None
    torque_limit: float | None = None

    @property
    def distance(self) -> np.ndarray:
        """(T,) distance of the body's centre from the station point [BL]."""
        return np.asarray(np.hypot(*(self.position - np.array(self.params.point)).T))

    @property
    def heading_error(self) -> np.ndarray:
        """(T,) wrap(psi - theta) [rad] in (-pi, pi], psi the station heading."""
        return np.asarray(wrap_angle(self.params.heading - self.theta))

    def metrics(self) -> dict[str, float]:
        """:func:`~kutta.tracking.station_metrics` of the body, the same of the ideal keeper
        prefixed ``ideal_`` (without its transient and duration), and ``mean_speed`` [BL/s]
        and ``mean_abs_yaw_rate`` [rad/s] after the transient (the body's own motion)."""
        metrics = station_metrics(self.t, self.position, self.theta, self.params, self.transient)
        late = self.t >= self.transient
        metrics["mean_speed"] = float(np.mean(np.abs(self.u[late])))
        metrics["mean_abs_yaw_rate"] = float(np.mean(np.abs(self.omega[late])))
        ideal = station_metrics(
            self.ideal_t, self.ideal_position, self.ideal_heading, self.params, self.transient
        )
        for key in ("mean_distance", "max_distance", "mean_abs_heading_error", "fraction_near"):
            metrics[f"ideal_{key}"] = ideal[key]
        return metrics


#: The info entries recorded every step, in the order of the result's first columns.
_RECORDED = ("time", "x", "y", "theta", "u", "omega", "torque")


def validate_transient(transient: object, max_seconds: float, name: str = "transient") -> float:
    """The transient [s]: finite, >= 0 and shorter than the run's ``max_seconds`` [s]."""
    value = checks.non_negative(name, transient)
    if value >= max_seconds:
        raise ParameterError(
            f"{name} ({value!r} s) must be shorter than the run ({max_seconds!r} s)"
        )
    return value


def keep_station(
    env: SwimmingEnv,
    policy: Policy,
    params: StationParams,
    max_seconds: float = DEFAULT_STATION_SECONDS,
    transient: float = DEFAULT_TRANSIENT,
    seed: int = 0,
    start: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> StationResult:
    """Hold ``params``' point and heading with ``policy`` in ``env`` for ``max_seconds``.

    The body starts at rest at ``start`` = (x [BL], y [BL], heading [rad]). ``env`` must
    allow episodes of at least ``max_seconds`` (``episode_seconds``); ``transient`` [s] is
    left out of the metrics.
    """
    seconds = checks.positive("max_seconds", max_seconds)
    if env.config.episode_seconds + 1e-9 < seconds:
        raise ParameterError(
            f"the environment's episodes ({env.config.episode_seconds} s) are shorter than "
            f"max_seconds ({seconds} s)"
        )
    wait = validate_transient(transient, seconds)
    origin = checks.finite_array("start (x, y, heading)", start, (3,))
    guidance = StationKeeping(params)
    u_target, theta_target = guidance.targets(float(origin[0]), float(origin[1]))
    observation, info = env.reset(
        seed=seed,
        options={
            "u_target": u_target,
            "theta_target": theta_target,
            "initial_state": [0.0, 0.0, *origin.tolist()],
        },
    )
    rows: list[list[float]] = []
    for _ in range(round(seconds / env.config.dt)):
        u_target, theta_target = guidance.targets(info["x"], info["y"])
        observation = env.set_targets(u_target=u_target, theta_target=theta_target)
        action = np.asarray(policy(observation), dtype=np.float32).reshape(1)
        observation, _, _, truncated, info = env.step(np.clip(action, -1.0, 1.0))
        rows.append([*(info[name] for name in _RECORDED), u_target, theta_target])
        if truncated:
            break
    data = np.array(rows)
    ideal_t, ideal_position, ideal_heading = ideal_station(
        params, (float(origin[0]), float(origin[1])), env.config.dt, seconds
    )
    return StationResult(
        t=data[:, 0],
        position=data[:, 1:3],
        theta=data[:, 3],
        u=data[:, 4],
        omega=data[:, 5],
        torque=data[:, 6],
        u_reference=data[:, 7],
        theta_target=data[:, 8],
        params=params,
        transient=wait,
        ideal_t=ideal_t,
        ideal_position=ideal_position,
        ideal_heading=ideal_heading,
    )
