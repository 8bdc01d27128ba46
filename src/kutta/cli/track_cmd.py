"""``kutta track``: pure-pursuit path tracking with a trained policy (the paper's Fig. 9)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from kutta import checks
from kutta.cli.app import CheckpointArgument, app, print_json, reports_errors

_PATH_HELP = (
    "line, sinusoid, circle (sized like the paper's Fig. 9), square, figure-eight (beyond "
    "the paper; docs/tracking.md) or a CSV file of x,y points in BL."
)
_HEADING_GAIN_HELP = (
    "Gain k_h [1/s] of the heading trim (beyond the paper, deviations 49): the policy is given "
    "theta_t + c, c integrating k_h (theta_t - theta) within +-0.5 rad; 0 (the default) is the "
    "paper's theta_t."
)
_WINDOW_HELP = (
    "Window in seconds over which the speed along the path (progress speed) is measured; "
    "at least two control steps."
)
_SPEEDS_HELP = (
    "Piecewise-constant reference speed TIME:SPEED,... in seconds and BL/s, e.g. "
    "'0:1.0,100:1.5' (default: the path's own, changing at 100 s)."
)


_SPEED_GAIN_HELP = (
    "Speed loop gain k in 1/s (beyond the paper; 0: the policy is given u_ref): the target "
    "speed becomes u_ref plus k times the distance the body lags behind u_ref along the path."
)


@app.command(short_help="Track a path with a trained policy and pure pursuit (Fig. 9).")
@reports_errors
def track(
    checkpoint: CheckpointArgument,
    out: Annotated[Path, typer.Option(help="Directory for trajectory, figure and metrics.")],
    path: Annotated[str, typer.Option("--path", help=_PATH_HELP)] = "line",
    speeds: Annotated[str | None, typer.Option(help=_SPEEDS_HELP)] = None,
    backend: Annotated[
        str | None,
        typer.Option(help="swimmer or sleigh [default: the policy's training environment]."),
    ] = None,
    sight_horizon: Annotated[
        float, typer.Option(help="Pure pursuit's sight horizon d in BL (the paper's 10).")
    ] = 10.0,
    max_seconds: Annotated[
        float, typer.Option(help="Longest run in seconds; it stops once the path's end is near.")
    ] = 200.0,
    sleigh_params: Annotated[
        str | None,
        typer.Option(help="Sleigh preset or .toml file [default: the policy's training one]."),
    ] = None,
    seed: Annotated[int, typer.Option(help="Seed of the environment's reset.")] = 0,
    progress_window: Annotated[float, typer.Option(help=_WINDOW_HELP)] = 10.0,
    speed_gain: Annotated[float, typer.Option(help=_SPEED_GAIN_HELP)] = 0.0,
    heading_gain: Annotated[float, typer.Option(help=_HEADING_GAIN_HELP)] = 0.0,
    json_output: Annotated[
        bool, typer.Option("--json", help="Print metrics.json on stdout.")
    ] = False,
) -> None:
    """Track a path: pure pursuit sets theta_target, the policy swims it at the set speeds.

    Writes trajectory.npz, trajectory.csv, path.csv, tracking.png (path, speed and torque
    panels) and metrics.json / metrics.csv: cross-track distance [BL] beside that of an
    ideal pursuer (a point at the reference speed turning instantly to pure pursuit's
    heading: what pure pursuit's geometry itself costs), the body-frame speed error and the
    progress-speed error (speed along the path) [BL/s], path completed, and d. With
    --speed-gain k > 0 the policy is given u_ref plus the integral of the progress it lags
    behind, with --heading-gain k_h > 0 a heading trimmed by the error it holds (both
    beyond the paper).
    """
    from kutta.experiments.policy_environment import describe_line
    from kutta.experiments.track_checkpoint import TrackingSettings, track_to_directory

    checks.output_directory("--out", out)
    settings = TrackingSettings(
        backend,
        sight_horizon,
        max_seconds,
        sleigh_params,
        seed,
        progress_window=progress_window,
        speed_gain=speed_gain,
        heading_gain=heading_gain,
    )
    report = track_to_directory(checkpoint, path, out, speeds, settings)
    typer.echo(f"kutta: tracking on {describe_line(report['environment'])}", err=True)
    if json_output:
        print_json(report)
        return
    typer.echo(summary_line(report, out))


def summary_line(report: dict[str, Any], out: Path) -> str:
    """The one-line summary ``kutta track`` prints without ``--json``."""
    metrics = report["metrics"]
    return (
        f"{report['path']} on {report['backend']} (d = {metrics['sight_horizon']:g} BL): "
        f"mean cross-track {metrics['mean_cross_track']:.2f} BL (max "
        f"{metrics['max_cross_track']:.2f}; ideal pursuer {metrics['ideal_mean_cross_track']:.2f}"
        f", max {metrics['ideal_max_cross_track']:.2f}), mean |u - u_ref| "
        f"{metrics['mean_speed_error']:.3f} BL/s, along the path "
        f"{metrics['mean_progress_speed_error']:.3f} BL/s "
        f"({metrics['progress_window']:g} s window), "
        f"{100 * metrics['fraction_completed']:.0f} % of the path in "
        f"{metrics['duration']:.1f} s; written to {out}"
    )
