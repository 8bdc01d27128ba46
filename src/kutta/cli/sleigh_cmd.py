"""``kutta sleigh``: a periodically forced sleigh, its limit cycle and the paper's Fig. 2a."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from kutta import checks
from kutta.cli.app import app, print_json, reports_errors
from kutta.sleigh import DEFAULT_SUBSTEPS, SleighParams


@app.command(short_help="Simulate the forced sleigh from rest (Fig. 2a).")
@reports_errors
def sleigh(
    out: Annotated[Path, typer.Option(help="Directory for the trajectory, figure and summary.")],
    preset: Annotated[
        str, typer.Option(help="Parameter preset: low-speed or high-speed.")
    ] = "low-speed",
    params: Annotated[
        Path | None, typer.Option(help="TOML file with a [sleigh] table; overrides --preset.")
    ] = None,
    amplitude: Annotated[float, typer.Option(help="Torque amplitude A in tau = A sin(f t).")] = 1.0,
    frequency: Annotated[float, typer.Option(help="Angular frequency f of the torque.")] = 1.0,
    duration: Annotated[float, typer.Option(help="Simulated time.")] = 100.0,
    dt: Annotated[float, typer.Option(help="Output (control) interval.")] = 0.1,
    substeps: Annotated[int, typer.Option(help="RK4 steps per interval.")] = DEFAULT_SUBSTEPS,
    window: Annotated[
        float | None,
        typer.Option(help="Limit-cycle analysis window at the end [default: half the duration]."),
    ] = None,
    hold: Annotated[
        bool, typer.Option(help="Hold the torque over each interval instead of following sin.")
    ] = False,
    json: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> None:
    """Simulate tau = A sin(f t) from rest; write trajectory (npz, csv), Fig. 2a and summary."""
    from kutta.experiments.forced import Forcing, run_sleigh

    checks.output_directory("--out", out)
    if params is not None:
        checks.input_file("--params", params)
    parameters = SleighParams.from_toml(params) if params else SleighParams.preset(preset)
    duration = checks.positive("--duration", duration)
    window = duration / 2.0 if window is None else checks.positive("--window", window)
    checks.analysis_window(
        "--window", window, duration, 2.0 * math.pi / checks.positive("--frequency", frequency)
    )
    forcing = Forcing(
        checks.finite("--amplitude", amplitude),
        checks.positive("--frequency", frequency),
        duration,
        checks.positive("--dt", dt),
        checks.positive_int("--substeps", substeps),
        window,
    )
    source = (preset, "") if params is None else ("", str(params))
    summary, cycle = run_sleigh(out, parameters, forcing, hold, source)
    if json:
        print_json(summary)
    else:
        typer.echo(
            f"u0 = {cycle.mean_u:.4f}, u amplitude = {cycle.u_amplitude:.4f}, omega amplitude = "
            f"{cycle.omega_amplitude:.4f}, period = {cycle.period:.4f}; wrote {out}"
        )
