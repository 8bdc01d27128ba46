"""Station keeping with a trained actor: what ``kutta station`` runs (beyond the paper).

:func:`station_checkpoint` loads a checkpoint's actor and holds a station with it
(:func:`kutta.experiments.station_run.keep_station`) on the environment it was trained on
(or the one the flags choose, as for ``kutta track``); :func:`write_station` writes the
trajectory (npz and csv), ``station.png``, ``metrics.json`` and ``metrics.csv``;
:func:`station_to_directory` does both from the command line's arguments.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from pathlib import Path as FilePath
from typing import Any

import numpy as np

from kutta import checks
from kutta.errors import ParameterError
from kutta.experiments.station_run import StationResult, keep_station, validate_transient
from kutta.experiments.track_checkpoint import ActorPolicy, TrackingSettings, tracking_environment
from kutta.fileio import save_npz, write_json, write_text
from kutta.tracking import StationParams
from kutta.tracking.station import MAX_SPEED_LIMIT

#: Columns of ``trajectory.csv`` (units: s, BL, BL, rad, BL/s, rad/s, -, -, BL/s, rad, BL,
#: rad): the last two are the distance from the point and wrap(psi - theta).
STATION_COLUMNS = (
    "t",
    "x",
    "y",
    "theta",
    "u",
    "omega",
    "raw_action",
    "torque",
    "u_reference",
    "theta_target",
    "distance",
    "heading_error",
)


def parse_point(text: str, name: str = "--point") -> tuple[float, float]:
    """``"X,Y"`` [BL] -> ``(x, y)``, refused unless two finite numbers."""
    parts = text.split(",")
    if len(parts) != 2:
        raise ParameterError(f"{name} {text!r} must be two numbers X,Y in BL, as in '20,0'")
    return checks.finite(f"{name} x", parts[0]), checks.finite(f"{name} y", parts[1])


def station_params(
    point: str, heading_degrees: float, gain: float, max_speed: float, near_radius: float
) -> StationParams:
    """The :class:`StationParams` of ``kutta station``'s flags (heading in degrees);
    messages name the flags."""
    speed = checks.positive("--max-speed", max_speed)
    if speed > MAX_SPEED_LIMIT:
        raise ParameterError(
            f"--max-speed must be at most {MAX_SPEED_LIMIT} BL/s (the task's largest target "
            f"speed), got {speed!r}"
        )
    return StationParams(
        parse_point(point),
        math.radians(checks.finite("--heading", heading_degrees)),
        checks.positive("--gain", gain),
        speed,
        checks.non_negative("--near-radius", near_radius),
    )


def station_checkpoint(
    checkpoint: str | os.PathLike[str],
    params: StationParams,
    transient: float,
    settings: TrackingSettings | None = None,
) -> StationResult:
    """Hold the station ``params`` with the checkpoint's actor for ``settings.max_seconds``.

    The body starts at rest at the origin heading along +x; ``transient`` [s] is left out
    of the metrics; ``settings`` chooses the body, the run's length and the seed (its
    ``sight_horizon`` and ``progress_window`` are not used).
    """
    settings = settings if settings is not None else TrackingSettings()
    validate_transient(transient, settings.max_seconds, "--transient")
    loaded, chosen = tracking_environment(checkpoint, settings)
    env = chosen.spec.make_env()  # the policy's layout and training disturbances
    policy = ActorPolicy(loaded)
    result = keep_station(env, policy, params, settings.max_seconds, transient, settings.seed)
    env.close()
    raw = np.array(policy.raw_outputs[: result.t.size], dtype=np.float64)
    return dataclasses.replace(result, raw_action=raw, torque_limit=env.config.torque_limit)


def write_station(
    result: StationResult,
    out: str | os.PathLike[str],
    details: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Write a station-keeping run into ``out``; return what ``metrics.json`` holds.

    Files: ``trajectory.npz`` (:data:`STATION_COLUMNS` and the ideal keeper's ``ideal_t``,
    ``ideal_x``, ``ideal_y``, ``ideal_heading``), ``trajectory.csv``, ``station.png``
    (:func:`kutta.plotting.tracking.station_figure`), ``metrics.json``
    (:meth:`StationResult.metrics`, the station and ``details``) and ``metrics.csv``.
    """
    from kutta.plotting.common import save_png
    from kutta.plotting.tracking import StationTrace, station_figure

    directory = FilePath(out)
    directory.mkdir(parents=True, exist_ok=True)
    raw = result.raw_action if result.raw_action is not None else np.full(result.t.size, np.nan)
    columns = np.column_stack(
        (
            result.t,
            result.position,
            result.theta,
            result.u,
            result.omega,
            raw,
            result.torque,
            result.u_reference,
            result.theta_target,
            result.distance,
            result.heading_error,
        )
    )
    save_npz(
        directory / "trajectory.npz",
        **{name: columns[:, k] for k, name in enumerate(STATION_COLUMNS)},
        ideal_t=result.ideal_t,
        ideal_x=result.ideal_position[:, 0],
        ideal_y=result.ideal_position[:, 1],
        ideal_heading=result.ideal_heading,
    )
    lines = [",".join(STATION_COLUMNS)] + [",".join(repr(float(v)) for v in r) for r in columns]
    write_text(directory / "trajectory.csv", "\n".join(lines) + "\n")
    label = str((details or {}).get("backend", "policy"))
    trace = StationTrace(
        label, result.t, result.position, result.distance, result.heading_error, result.torque
    )
    figure = station_figure(
        trace,
        result.params.point,
        result.params.heading,
        result.params.near_radius,
        result.transient,
        result.ideal_position,
    )
    save_png(figure, directory / "station.png")
    metrics = result.metrics()
    report = {"station": result.params.to_dict(), **dict(details or {}), "metrics": metrics}
    write_json(directory / "metrics.json", report)
    header, values = ",".join(metrics), ",".join(repr(float(v)) for v in metrics.values())
    write_text(directory / "metrics.csv", f"{header}\n{values}\n")
    return report


def station_to_directory(
    checkpoint: str | os.PathLike[str],
    out: str | os.PathLike[str],
    params: StationParams,
    transient: float,
    settings: TrackingSettings | None = None,
) -> dict[str, Any]:
    """``kutta station`` as a function: validate, hold the station, write into ``out``.

    Bad input raises :class:`~kutta.errors.ParameterError` before anything is written.
    Returns the content of ``metrics.json``.
    """
    settings = settings if settings is not None else TrackingSettings()
    validate_transient(transient, settings.max_seconds, "--transient")
    _, chosen = tracking_environment(checkpoint, settings)  # refuse a bad one before the run
    result = station_checkpoint(checkpoint, params, transient, settings)
    details = {
        "checkpoint": str(checkpoint),
        "backend": chosen.spec.backend,
        "environment": chosen.describe(),
        "max_seconds": settings.max_seconds,
        "seed": settings.seed,
        **({"sleigh_params": settings.sleigh_params} if settings.sleigh_params else {}),
    }
    return write_station(result, out, details)
