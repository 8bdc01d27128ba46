"""``kutta station``: hold a point and a heading with a trained policy (beyond the paper)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from kutta import checks
from kutta.cli.app import CheckpointArgument, app, print_json, reports_errors

_POINT_HELP = "Station point X,Y in BL (world frame; the body starts at rest at 0,0 along +x)."
_SPEED_HELP = "Largest reference speed u_max in BL/s: u_ref = min(u_max, k * distance)."
_NEAR_HELP = "Within this distance in BL the station heading replaces the bearing of the point."


@app.command(short_help="Hold a point and a heading with a trained policy.")
@reports_errors
def station(
    checkpoint: CheckpointArgument,
    out: Annotated[Path, typer.Option(help="Directory for trajectory, figure and metrics.")],
    point: Annotated[str, typer.Option(help=_POINT_HELP)] = "20,0",
    heading: Annotated[
        float, typer.Option(help="Heading to hold at the point, degrees counter-clockwise.")
    ] = 0.0,
    gain: Annotated[float, typer.Option(help="Gain k of the speed law in 1/s.")] = 0.1,
    max_speed: Annotated[float, typer.Option(help=_SPEED_HELP)] = 1.0,
    near_radius: Annotated[float, typer.Option(help=_NEAR_HELP)] = 5.0,
    transient: Annotated[
        float, typer.Option(help="Seconds left out of the metrics (the approach).")
    ] = 60.0,
    max_seconds: Annotated[float, typer.Option(help="Length of the run in seconds.")] = 200.0,
    backend: Annotated[
        str | None,
        typer.Option(help="swimmer or sleigh [default: the policy's training environment]."),
    ] = None,
    sleigh_params: Annotated[
        str | None,
        typer.Option(help="Sleigh preset or .toml file [default: the policy's training one]."),
    ] = None,
    seed: Annotated[int, typer.Option(help="Seed of the environment's reset.")] = 0,
    json_output: Annotated[
        bool, typer.Option("--json", help="Print metrics.json on stdout.")
    ] = False,
) -> None:
    """Station keeping: swim to a point and hold it and a heading against the gait.

    Far from the point the policy is given the bearing of the point and u_ref = min(u_max,
    k * distance); within the near radius, the station heading and u_ref = min(u_max,
    k * distance still to go along it), zero once the point is abeam or behind. Writes
    trajectory.npz, trajectory.csv, station.png and metrics.json / metrics.csv: mean and
    max distance from the point [BL] and mean |heading error| [rad] after the transient,
    beside those of an ideal keeper (a point obeying the guidance exactly).
    """
    from kutta.experiments.policy_environment import describe_line
    from kutta.experiments.station_checkpoint import station_params, station_to_directory
    from kutta.experiments.track_checkpoint import TrackingSettings

    checks.output_directory("--out", out)
    params = station_params(point, heading, gain, max_speed, near_radius)
    settings = TrackingSettings(
        backend, max_seconds=max_seconds, sleigh_params=sleigh_params, seed=seed
    )
    report = station_to_directory(checkpoint, out, params, transient, settings)
    typer.echo(f"kutta: station keeping on {describe_line(report['environment'])}", err=True)
    if json_output:
        print_json(report)
        return
    typer.echo(summary_line(report, out))


def summary_line(report: dict[str, Any], out: Path) -> str:
    """The one-line summary ``kutta station`` prints without ``--json``."""
    metrics = report["metrics"]
    return (
        f"station on {report['backend']} after {metrics['transient']:g} s: mean distance "
        f"{metrics['mean_distance']:.2f} BL (max {metrics['max_distance']:.2f}; ideal keeper "
        f"{metrics['ideal_mean_distance']:.2f}), mean |heading error| "
        f"{metrics['mean_abs_heading_error']:.3f} rad, "
        f"{100 * metrics['fraction_near']:.0f} % of the time within the near radius; "
        f"written to {out}"
    )
