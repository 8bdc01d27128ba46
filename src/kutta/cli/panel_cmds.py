"""``kutta validate`` (the panel method's validation cases) and ``kutta swim`` (Fig. 2b)."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from kutta import checks
from kutta.cli.app import app, print_json, reports_errors
from kutta.errors import ParameterError, SimulationError
from kutta.fileio import save_npz, write_json


@app.command()
@reports_errors
def validate(
    out: Annotated[Path | None, typer.Option(help="Directory for one PNG per case.")] = None,
    quick: Annotated[bool, typer.Option(help="Cheaper version of every case.")] = False,
    json: Annotated[bool, typer.Option("--json", help="Print the table as JSON.")] = False,
) -> None:
    """Run the panel method's validation cases; exit non-zero if one fails."""
    from kutta.validation.cases import CASES

    results = []
    for case in CASES:
        started = time.perf_counter()
        result = case(quick)
        results.append((result, time.perf_counter() - started))
    if out is not None:
        from kutta.plotting.common import save_png
        from kutta.plotting.validation import case_figure

        for result, _ in results:
            slug = result.name.replace(" ", "-").replace(",", "")
            save_png(case_figure(result), out / f"{slug}.png")
    if json:
        print_json([{**r.row(), "seconds": s} for r, s in results])
    else:
        typer.echo(
            f"{'case':<22} {'kutta':>12} {'reference':>12} {'error':>11} {'tolerance':>10}  ok"
        )
        for r, _ in results:
            typer.echo(
                f"{r.name:<22} {r.value:>12.6g} {r.reference:>12.6g} {r.error:>11.3e} "
                f"{r.tolerance:>10.1e}  {'yes' if r.passed else 'NO'}"
            )
    failed = [r.name for r, _ in results if not r.passed]
    if failed:
        raise SimulationError(f"validation failed: {', '.join(failed)}")


@app.command()
@reports_errors
def swim(
    out: Annotated[Path, typer.Option(help="Directory for trajectory, wake and figure.")],
    amplitude: Annotated[float, typer.Option(help="Torque amplitude A in tau = A sin t.")] = 1.0,
    duration: Annotated[float, typer.Option(help="Simulated time [s].")] = 100.0,
    dt: Annotated[float, typer.Option(help="Control interval [s].")] = 0.1,
    substeps: Annotated[int, typer.Option(help="Solver steps per control interval.")] = 1,
    panels: Annotated[int, typer.Option(help="Panels on the foil.")] = 100,
    foil: Annotated[str, typer.Option(help="naca0018 or joukowski.")] = "naca0018",
    snapshots: Annotated[int, typer.Option(help="Wake snapshots to keep.")] = 10,
    window: Annotated[float, typer.Option(help="Limit-cycle window at the end [s].")] = 40.0,
    json: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> None:
    """Swim from rest under tau = A sin t; write trajectory and wake (npz) and Fig. 2b."""
    from kutta.panel.swimmer import SwimmerParams, default_geometry, simulate_forced
    from kutta.sleigh.limit_cycle import analyse

    amplitude = checks.finite("--amplitude", amplitude)
    duration = checks.positive("--duration", duration)
    dt = checks.positive("--dt", dt)
    window = checks.positive("--window", window)
    if window > duration:
        raise ParameterError(f"--window must be <= --duration ({duration}), got {window}")
    snapshots = checks.positive_int("--snapshots", snapshots)
    geometry = default_geometry(foil, checks.positive_int("--panels", panels))
    params = SwimmerParams()
    steps = round(duration / dt)
    started = time.perf_counter()
    run = simulate_forced(
        params,
        amplitude,
        duration,
        dt,
        substeps,
        geometry,
        snapshot_every=max(1, steps // snapshots),
        progress=not json,
    )
    wall = time.perf_counter() - started
    cycle = analyse(run.t, run.u, run.omega, window)
    save_npz(
        out / "trajectory.npz",
        t=run.t,
        x=run.x,
        y=run.y,
        theta=run.theta,
        u=run.u,
        v=run.v,
        omega=run.omega,
        tau=run.tau,
        forces=run.force,
        moment=run.moment,
        bound_circulation=run.bound_circulation,
    )
    save_npz(
        out / "wake.npz",
        times=run.snapshot_times,
        sizes=run.snapshot_sizes,
        positions=run.snapshot_positions,
        circulations=run.snapshot_circulations,
        final_positions=run.wake_positions,
        final_circulations=run.wake_circulations,
    )
    from kutta.plotting.common import save_png
    from kutta.plotting.swimmer import swimmer_figure

    start = int(np.searchsorted(run.t, run.t[-1] - window))
    figure = swimmer_figure(
        run.x,
        run.y,
        run.u,
        run.omega,
        run.wake_positions,
        run.wake_circulations,
        window_start=start,
    )
    figure.suptitle(f"Free swimmer ({foil}, {panels} panels), tau = {amplitude:g} sin t")
    save_png(figure, out / "swimmer.png")
    summary = {
        **cycle.as_dict(),
        "amplitude": amplitude,
        "steps": run.steps,
        "dt": dt,
        "substeps": substeps,
        "panels": panels,
        "foil": foil,
        "wall_seconds": wall,
        "newton_iterations_per_step": run.iterations / max(run.steps * substeps, 1),
        "wake_vortices": int(run.wake_circulations.size),
        "params": {
            k: getattr(params, k)
            for k in (
                "mass",
                "inertia",
                "damping_u",
                "damping_v",
                "damping_omega",
                "density",
                "core_radius",
            )
        },
    }
    write_json(out / "summary.json", summary)
    if json:
        print_json(summary)
    else:
        typer.echo(
            f"mean u {cycle.mean_u:.4f} BL/s, u amplitude {cycle.u_amplitude:.4f}, "
            f"omega amplitude {cycle.omega_amplitude:.4f} rad/s, period "
            f"{cycle.period:.3f} s ({run.steps} steps, {wall:.2f} s)"
        )
    if not math.isfinite(cycle.mean_u):
        raise SimulationError("the trajectory's mean speed is not finite")
