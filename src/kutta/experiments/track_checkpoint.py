"""Path tracking with a trained actor: the paper's Fig. 9 from a checkpoint.

:func:`track_checkpoint` loads a checkpoint's actor and tracks a path with it under pure
pursuit (:func:`kutta.experiments.tracking_run.track`), recording the actor's raw output
before the attenuation; :func:`write_tracking` writes the trajectory (npz and csv), the
reference path, the Fig. 9 panels and ``metrics.json``; :func:`track_to_directory` does both
from the command line's arguments (what ``kutta track`` and ``kutta reproduce`` call).

The built-in paths are sized like the paper's Fig. 9 (its axes are not printed: kutta's
choice, ``docs/tracking.md``): the paper's line, sinusoid and circle (:data:`BUILTIN_PATHS`,
what ``kutta reproduce`` tracks) and, beyond the paper, a square and a figure-eight
(:data:`EXTRA_PATHS`). Each starts at the origin heading along +x, and each has a default
piecewise-constant speed schedule that changes midway (the paper's "either increase or
decrease midway during the simulation time").
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path as FilePath
from typing import Any

import numpy as np

from kutta import checks
from kutta.agents.checkpoint import load_checkpoint
from kutta.agents.networks import StateDict, raw_to_env_action
from kutta.envs.task import validate_target_speed
from kutta.errors import ParameterError
from kutta.experiments.policy_environment import ChosenEnvironment, choose_environment
from kutta.experiments.tracking_run import (
    SpeedSchedule,
    TrackingResult,
    track,
    validate_progress_window,
)
from kutta.fileio import save_npz, write_json, write_text
from kutta.policy import Policy
from kutta.tracking import DEFAULT_SIGHT_HORIZON, PROGRESS_SPEED_WINDOW, Path

#: Backends ``kutta track`` runs on.
TRACKING_BACKENDS = ("swimmer", "sleigh")
#: Default length of a tracking run [s] (the speed changes at its middle).
DEFAULT_MAX_SECONDS = 200.0


@dataclass(frozen=True)
class TrackingSettings:
    """How a checkpoint tracks a path: the body, the guidance and the run's length.

    Validated on construction; the messages name the flags of ``kutta track``, which sets
    these fields.

    Attributes:
        backend: ``"swimmer"`` or ``"sleigh"`` (:data:`TRACKING_BACKENDS`); None: the one
            the policy was trained on (the swimmer if its checkpoint does not say).
        sight_horizon: pure pursuit's d [BL] (the paper's 10), > 0.
        max_seconds: longest run [s], > 0; it stops earlier once the path's end is in sight.
        sleigh_params: sleigh preset or .toml file (sleigh backend); None: the policy's
            training parameters (on the sleigh it was trained on), else the low-speed preset.
        seed: seed of the environment's reset.
        swimmer_options: extra keyword arguments of :class:`SwimmerEnv`.
        progress_window: window of the progress speed [s], > 0 (and at least two control
            steps: checked by the run, which knows dt).
        speed_gain: the speed loop's gain k [1/s], >= 0
            (:mod:`kutta.experiments.tracking_run`; 0: the paper's u_t = u_ref).
        heading_gain: the heading trim's gain k_h [1/s], >= 0 (the same module; 0: the
            paper's theta_t, the pursuer's heading).
    """

    backend: str | None = None
    sight_horizon: float = DEFAULT_SIGHT_HORIZON
    max_seconds: float = DEFAULT_MAX_SECONDS
    sleigh_params: str | None = None
    seed: int = 0
    swimmer_options: Mapping[str, Any] = field(default_factory=dict)
    progress_window: float = PROGRESS_SPEED_WINDOW
    speed_gain: float = 0.0
    heading_gain: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "sight_horizon", checks.positive("--sight-horizon", self.sight_horizon)
        )
        object.__setattr__(self, "max_seconds", checks.positive("--max-seconds", self.max_seconds))
        object.__setattr__(
            self, "progress_window", checks.positive("--progress-window", self.progress_window)
        )
        object.__setattr__(self, "speed_gain", checks.non_negative("--speed-gain", self.speed_gain))
        object.__setattr__(
            self, "heading_gain", checks.non_negative("--heading-gain", self.heading_gain)
        )
        if self.backend is not None and self.backend not in TRACKING_BACKENDS:
            raise ParameterError(
                f"--backend must be one of {', '.join(TRACKING_BACKENDS)}, got {self.backend!r}"
            )


#: The paper's Fig. 9 paths [BL] (what ``kutta reproduce`` tracks): a 300 BL line; a
#: sinusoid of amplitude 10 BL and wavelength 100 BL over 300 BL; a circle of radius 30 BL,
#: 1.5 laps (283 BL), counter-clockwise.
BUILTIN_PATHS: dict[str, Callable[[], Path]] = {
    "line": lambda: Path.line(length=300.0),
    "sinusoid": lambda: Path.sinusoid(amplitude=10.0, wavelength=100.0, length=300.0),
    "circle": lambda: Path.circle(
        radius=30.0, center=(0.0, 30.0), start_angle=-math.pi / 2, turns=1.5
    ),
}
#: Built-in paths beyond the paper [BL]: a square of side 60 BL (the circle's diameter),
#: 1.25 laps (300 BL) counter-clockwise from the middle of its bottom side; a figure-eight
#: (lemniscate of Bernoulli) of half-width 60 BL, one lap (315 BL) from the tip of its lower
#: lobe, that lobe counter-clockwise.
EXTRA_PATHS: dict[str, Callable[[], Path]] = {
    "square": lambda: Path.square(side=60.0, laps=1.25),
    "figure-eight": lambda: Path.figure_eight(half_width=60.0),
}
#: Every path ``kutta track --path`` knows by name.
TRACKING_PATHS: dict[str, Callable[[], Path]] = {**BUILTIN_PATHS, **EXTRA_PATHS}
#: Default speed schedules of the named paths (and of CSV paths: the line's) [s:BL/s].
DEFAULT_SPEEDS = {
    "line": "0:1.0,100:1.5",
    "sinusoid": "0:1.5,100:1.0",
    "circle": "0:1.0,100:1.5",
    "square": "0:1.0,100:1.5",
    "figure-eight": "0:1.5,100:1.0",
}

#: Columns of ``trajectory.csv`` (units: s, BL, BL, rad, BL/s, rad/s, -, -, BL/s, BL/s, rad,
#: BL, BL, BL/s, BL/s): ``u_target`` is the speed the policy was given (u_ref plus the speed
#: loop's boost); the last three are the closest arc length, the progress speed and u_ref
#: averaged over the same window (:func:`kutta.tracking.progress_speed`).
TRAJECTORY_COLUMNS = (
    "t",
    "x",
    "y",
    "theta",
    "u",
    "omega",
    "raw_action",
    "torque",
    "u_reference",
    "u_target",
    "theta_target",
    "cross_track",
    "progress",
    "progress_speed",
    "progress_reference",
)
#: Columns of the ideal pursuer in ``trajectory.npz``, each saved as ``ideal_<column>``
#: (units: s, BL, BL, rad, BL/s, BL).
IDEAL_COLUMNS = ("t", "x", "y", "theta_target", "u_reference", "cross_track")


def resolve_path(name: str) -> tuple[str, Path]:
    """``(label, path)`` of a named path (:data:`TRACKING_PATHS`) or a CSV file of points
    ``x,y`` [BL]."""
    if name in TRACKING_PATHS:
        return name, TRACKING_PATHS[name]()
    file = FilePath(name)
    if file.suffix.lower() != ".csv" and not file.is_file():
        raise ParameterError(
            f"--path {name!r} is neither a built-in path nor a file; allowed: "
            f"{', '.join(TRACKING_PATHS)} or a .csv file of x,y points"
        )
    return file.stem, Path.from_csv(file)


def parse_speeds(spec: str) -> SpeedSchedule:
    """The :class:`SpeedSchedule` of ``"t0:u0,t1:u1,..."``, each speed a valid u_t."""
    try:
        schedule = SpeedSchedule.parse(spec)
        for speed in schedule.speeds:
            validate_target_speed(speed)
    except ParameterError as error:
        raise ParameterError(f"--speeds {spec!r}: {error}") from None
    return schedule


def load_actor(checkpoint: str | os.PathLike[str]) -> StateDict:
    """The actor's weights in a checkpoint directory (refused if missing)."""
    directory = FilePath(checkpoint)
    if not directory.is_dir():
        raise ParameterError(f"checkpoint {directory} does not exist (or is not a directory)")
    networks = load_checkpoint(directory).networks
    if "actor" not in networks:
        raise ParameterError(f"checkpoint {directory} holds no actor (roles: {sorted(networks)})")
    return networks["actor"]


class ActorPolicy:
    """The deterministic actor as a tracking policy; keeps every raw output ``a``.

    A thin recorder around :class:`kutta.Policy` (one forward pass, the rollouts').

    Args:
        actor: the actor's state dict (``load_actor``), or a checkpoint's :class:`Policy`.
        torque_limit: ``tau_m``; the env action is ``tanh(a / tau_m)`` (ignored for a Policy).
    """

    def __init__(self, actor: StateDict | Policy, torque_limit: float | None = None) -> None:
        if isinstance(actor, Policy):
            self.policy = actor
        else:
            limit = checks.positive("torque_limit", torque_limit)
            self.policy = Policy.from_actor(actor, torque_limit=limit)
        self.raw_outputs: list[float] = []

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        """(n,) float32 observation -> (1,) float64 env action in [-1, 1]."""
        raw = float(self.policy.raw(observation)[0])
        self.raw_outputs.append(raw)
        return np.asarray(raw_to_env_action(np.array([raw]), self.policy.torque_limit))


def tracking_environment(
    checkpoint: str | os.PathLike[str], settings: TrackingSettings
) -> tuple[Policy, ChosenEnvironment]:
    """The checkpoint's policy and the environment it tracks on: by default the one it was
    trained on (:func:`~kutta.experiments.policy_environment.choose_environment`)."""
    load_actor(checkpoint)  # the checkpoint-directory messages of ``kutta track``
    policy = Policy.load(checkpoint)
    chosen = choose_environment(
        policy,
        settings.max_seconds,
        settings.backend,
        settings.sleigh_params,
        settings.swimmer_options,
        default_backend="swimmer",
    )
    return policy, chosen


def track_checkpoint(
    checkpoint: str | os.PathLike[str],
    path: Path,
    schedule: SpeedSchedule,
    settings: TrackingSettings | None = None,
) -> TrackingResult:
    """Track ``path`` with the checkpoint's actor (paper, Fig. 9).

    Args:
        checkpoint: checkpoint directory (e.g. ``RUN/checkpoints/best``).
        path: the reference path (world frame [BL]).
        schedule: the reference speed over time.
        settings: backend, sight horizon, longest run, seed (the defaults if omitted).

    Returns:
        The trajectory, with the actor's raw outputs in ``raw_action``.
    """
    for speed in schedule.speeds:
        validate_target_speed(speed)
    settings = settings if settings is not None else TrackingSettings()
    loaded, chosen = tracking_environment(checkpoint, settings)
    validate_progress_window(settings.progress_window, chosen.spec.task.dt, "--progress-window")
    env = chosen.spec.make_env()  # the policy's layout and training disturbances
    policy = ActorPolicy(loaded)
    horizon, seconds, window = (
        settings.sight_horizon,
        settings.max_seconds,
        settings.progress_window,
    )
    result = track(
        env,
        policy,
        path,
        schedule,
        horizon,
        seconds,
        settings.seed,
        window,
        settings.speed_gain,
        settings.heading_gain,
    )
    env.close()
    raw = np.array(policy.raw_outputs[: result.t.size], dtype=np.float64)
    return dataclasses.replace(result, raw_action=raw, torque_limit=env.config.torque_limit)


def write_tracking(
    result: TrackingResult,
    path: Path,
    out: str | os.PathLike[str],
    name: str = "path",
    details: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Write a tracking run into ``out``; return what ``metrics.json`` holds.

    Files: ``trajectory.npz`` and ``trajectory.csv`` (:data:`TRAJECTORY_COLUMNS`; the npz
    adds ``reference_path`` and the ideal pursuer's :data:`IDEAL_COLUMNS` as
    ``ideal_<column>``), ``path.csv`` (the reference), ``tracking.png`` (Fig. 9 panels, the
    ideal pursuer and the progress speed dotted, d in the title), ``metrics.json``
    (:meth:`TrackingResult.metrics` plus ``details``: backend, schedule, ...) and
    ``metrics.csv`` (the path's name and the metrics, one header line and one row).
    """
    from kutta.plotting.common import save_png
    from kutta.plotting.tracking import TrackingCase, TrackingTrace, tracking_figure

    directory = FilePath(out)
    directory.mkdir(parents=True, exist_ok=True)
    columns = _trajectory_columns(result)
    ideal = {}
    if result.ideal is not None:
        flown = result.ideal
        values = (flown.t, *flown.position.T, flown.heading, flown.u_reference, flown.cross_track)
        ideal = {f"ideal_{k}": v for k, v in zip(IDEAL_COLUMNS, values, strict=True)}
    save_npz(
        directory / "trajectory.npz",
        reference_path=path.points,
        **{name: columns[:, k] for k, name in enumerate(TRAJECTORY_COLUMNS)},
        **ideal,
    )
    write_text(directory / "trajectory.csv", _csv_text(TRAJECTORY_COLUMNS, columns))
    path.to_csv(directory / "path.csv")
    trace = TrackingTrace(
        str((details or {}).get("backend", "policy")),
        result.t,
        result.position,
        result.u,
        result.u_reference,
        result.torque,
        result.raw_action,
        result.torque_limit,
        columns[:, TRAJECTORY_COLUMNS.index("progress_speed")]
        if result.progress is not None
        else None,
    )
    case = TrackingCase(
        name,
        path.points,
        [trace],
        result.sight_horizon,
        result.ideal.position if result.ideal is not None else None,
    )
    save_png(tracking_figure([case]), directory / "tracking.png")
    metrics = result.metrics()
    report = {"path": name, "path_length": path.length, **dict(details or {}), "metrics": metrics}
    write_json(directory / "metrics.json", report)
    row = np.array([[float(v) for v in metrics.values()]])
    write_text(directory / "metrics.csv", _csv_text(("path", *metrics), row, prefix=name))
    return report


def _trajectory_columns(result: TrackingResult) -> np.ndarray:
    """(T, len(TRAJECTORY_COLUMNS)) float64: the run's rows (NaN where not recorded)."""
    missing = np.full(result.t.size, np.nan)
    raw = result.raw_action if result.raw_action is not None else missing
    speed = result.progress_speed()
    return np.column_stack(
        (
            result.t,
            result.position,
            result.theta,
            result.u,
            result.omega,
            raw,
            result.torque,
            result.u_reference,
            result.u_target if result.u_target is not None else result.u_reference,
            result.theta_target,
            result.cross_track,
            result.progress if result.progress is not None else missing,
            speed.speed if speed is not None else missing,
            speed.reference if speed is not None else missing,
        )
    )


def _csv_text(header: tuple[str, ...], rows: np.ndarray, prefix: str | None = None) -> str:
    """CSV of a header and (K, C) rows written with ``repr`` (exact round trip); ``prefix``
    is a first text cell of every row."""
    lead = f"{prefix}," if prefix is not None else ""
    lines = [",".join(header)] + [lead + ",".join(repr(float(v)) for v in row) for row in rows]
    return "\n".join(lines) + "\n"


def track_to_directory(
    checkpoint: str | os.PathLike[str],
    path_name: str,
    out: str | os.PathLike[str],
    speeds: str | None = None,
    settings: TrackingSettings | None = None,
) -> dict[str, Any]:
    """``kutta track`` as a function: validate everything, track, then write into ``out``.

    ``path_name`` is a named path (:data:`TRACKING_PATHS`) or a CSV file; ``speeds``
    defaults to the path's :data:`DEFAULT_SPEEDS`. Bad input raises
    :class:`~kutta.errors.ParameterError` before anything is written. Returns the
    content of ``metrics.json``.
    """
    settings = settings if settings is not None else TrackingSettings()
    name, path = resolve_path(path_name)
    spec = speeds if speeds is not None else DEFAULT_SPEEDS.get(name, DEFAULT_SPEEDS["line"])
    schedule = parse_speeds(spec)
    _, chosen = tracking_environment(checkpoint, settings)  # refuse a bad one before the run
    result = track_checkpoint(checkpoint, path, schedule, settings)
    backend = chosen.spec.backend
    details = {
        "checkpoint": str(checkpoint),
        "backend": backend,
        "environment": chosen.describe(),
        "speeds": spec,
        "sight_horizon": settings.sight_horizon,
        "progress_window": settings.progress_window,
        "speed_gain": settings.speed_gain,
        "heading_gain": settings.heading_gain,
        "max_seconds": settings.max_seconds,
        "seed": settings.seed,
        **({"sleigh_params": settings.sleigh_params} if settings.sleigh_params else {}),
    }
    return write_tracking(result, path, out, name, details)
