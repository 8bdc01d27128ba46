"""``kutta sleigh``: a periodically forced sleigh, its limit cycle and the paper's Fig. 2a."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Annotated

import numpy as np
import tomli_w
import typer

from kutta import __version__, checks
from kutta.cli.app import app, print_json, reports_errors
from kutta.errors import ParameterError
from kutta.fileio import save_npz, write_json, write_text
from kutta.sleigh import DEFAULT_SUBSTEPS, STATE_FIELDS, SleighParams, analyse, simulate


@app.command()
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
    parameters = SleighParams.from_toml(params) if params else SleighParams.preset(preset)
    amplitude = checks.finite("--amplitude", amplitude)
    frequency = checks.positive("--frequency", frequency)
    duration = checks.positive("--duration", duration)
    dt = checks.positive("--dt", dt)
    substeps = checks.positive_int("--substeps", substeps)
    window = duration / 2.0 if window is None else checks.positive("--window", window)
    if window > duration:
        raise ParameterError(f"--window must be <= --duration ({duration}), got {window}")

    started = time.perf_counter()
    t, states, torques = simulate(
        parameters,
        lambda times: amplitude * np.sin(frequency * times),
        duration,
        dt,
        substeps,
        hold=hold,
    )
    wall = time.perf_counter() - started
    cycle = analyse(t, states[:, 0], states[:, 1], window)

    from kutta.plotting.common import save_png
    from kutta.plotting.sleigh import serpentine_and_limit_cycle

    figure = serpentine_and_limit_cycle(
        t,
        states,
        cycle,
        2.0 * math.pi / frequency,
        title=f"Chaplygin sleigh ({params or preset}), tau = {amplitude:g} sin({frequency:g} t)",
    )
    summary = {
        **cycle.as_dict(),
        "amplitude": amplitude,
        "frequency": frequency,
        "steps": len(torques),
        "wall_seconds": wall,
        "params": parameters.as_dict(),
    }
    config = {
        "command": "sleigh",
        "kutta_version": __version__,
        "preset": preset if params is None else "",
        "params_file": str(params) if params else "",
        "sleigh": parameters.as_dict(),
        "forcing": {"amplitude": amplitude, "frequency": frequency, "hold": hold},
        "integration": {"duration": duration, "dt": dt, "substeps": substeps, "window": window},
    }
    torque_column = np.append(torques, np.nan)  # no torque acts after the last sample
    save_npz(
        out / "trajectory.npz",
        t=t,
        states=states,
        torque=torques,
        state_fields=np.array(STATE_FIELDS),
    )
    header = ",".join(["t", *STATE_FIELDS, "torque"])
    rows = np.column_stack([t, states, torque_column])
    lines = [header] + [",".join(f"{v:.10g}" for v in row) for row in rows]
    write_text(out / "trajectory.csv", "\n".join(lines) + "\n")
    write_text(out / "config.toml", tomli_w.dumps(config))
    write_json(out / "summary.json", summary)
    save_png(figure, out / "fig2a.png")
    if json:
        print_json(summary)
    else:
        typer.echo(
            f"u0 = {cycle.mean_u:.4f}, u amplitude = {cycle.u_amplitude:.4f}, omega amplitude = "
            f"{cycle.omega_amplitude:.4f}, period = {cycle.period:.4f}; wrote {out}"
        )
