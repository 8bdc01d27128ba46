"""``kutta validate`` (the panel method's validation cases) and ``kutta swim`` (Fig. 2b)."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Annotated, Any

import typer

from kutta import checks
from kutta.analysis import LIMIT_CYCLE_DURATION, LIMIT_CYCLE_WINDOW
from kutta.cli.app import app, print_json, reports_errors
from kutta.errors import ParameterError, SimulationError
from kutta.fileio import write_json, write_text
from kutta.panel import DEFAULT_PANELS


@app.command(short_help="Run the panel method's validation cases against their references.")
@reports_errors
def validate(
    out: Annotated[
        Path | None,
        typer.Option(help="Directory for table.md, table.json and one PNG per case."),
    ] = None,
    quick: Annotated[bool, typer.Option(help="Cheaper version of every case.")] = False,
    json: Annotated[bool, typer.Option("--json", help="Print the table as JSON.")] = False,
) -> None:
    """Run the panel method's validation cases; exit non-zero if one fails."""
    from kutta.validation.reference_cases import ALL_CASES

    if out is not None:
        checks.output_directory("--out", out)
    results = []
    for case in ALL_CASES:
        started = time.perf_counter()
        result = case(quick)
        results.append((result, time.perf_counter() - started))
    rows = [{**r.row(), "seconds": s} for r, s in results]
    if out is not None:
        from kutta.plotting.common import save_png
        from kutta.plotting.validation_extra import any_case_figure

        for result, _ in results:
            slug = result.name.replace(" ", "-").replace(",", "")
            save_png(any_case_figure(result), out / f"{slug}.png")
        write_text(out / "table.md", _markdown_table(rows))
        write_json(out / "table.json", [_json_row(row) for row in rows])
    if json:
        print_json(rows)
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


def _json_row(row: dict[str, Any]) -> dict[str, Any]:
    """A table row for table.json: a non-finite number (a broken case) becomes null."""
    return {
        key: None if isinstance(value, float) and not math.isfinite(value) else value
        for key, value in row.items()
    }


def _markdown_table(rows: list[dict[str, Any]]) -> str:
    """The validation table as Markdown (what ``kutta validate --out`` writes to table.md)."""
    lines = [
        "| case | kutta | reference | error | tolerance | ok | seconds |",
        "|---|---:|---:|---:|---:|---|---:|",
    ]
    lines += [
        f"| {row['case']} | {row['kutta']:.6g} | {row['reference']:.6g} | {row['error']:.3e} "
        f"| {row['tolerance']:.1e} | {'yes' if row['ok'] else 'NO'} | {row['seconds']:.2f} |"
        for row in rows
    ]
    return "\n".join(lines) + "\n"


@app.command(short_help="Swim the free swimmer from rest under tau = A sin t (Fig. 2b).")
@reports_errors
def swim(
    out: Annotated[Path, typer.Option(help="Directory for trajectory, wake and figure.")],
    amplitude: Annotated[float, typer.Option(help="Torque amplitude A in tau = A sin t.")] = 1.0,
    duration: Annotated[
        float, typer.Option(help="Simulated time [s]; the default ends on the limit cycle.")
    ] = LIMIT_CYCLE_DURATION,
    dt: Annotated[float, typer.Option(help="Control interval [s].")] = 0.1,
    substeps: Annotated[int, typer.Option(help="Solver steps per control interval.")] = 1,
    panels: Annotated[int, typer.Option(help="Panels on the foil.")] = DEFAULT_PANELS,
    foil: Annotated[str, typer.Option(help="naca0018 or joukowski.")] = "naca0018",
    snapshots: Annotated[int, typer.Option(help="Wake snapshots to keep.")] = 10,
    window: Annotated[
        float, typer.Option(help="Limit-cycle window at the end [s].")
    ] = LIMIT_CYCLE_WINDOW,
    json: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> None:
    """Swim from rest under tau = A sin t; write trajectory (npz, csv), wake, Fig. 2b, summary."""
    from kutta.experiments.forced import Forcing, run_swimmer
    from kutta.panel.swimmer import FOILS

    checks.output_directory("--out", out)
    duration = checks.positive("--duration", duration)
    window = checks.analysis_window("--window", window, duration, 2.0 * math.pi)
    if foil not in FOILS:
        raise ParameterError(f"--foil must be one of {', '.join(FOILS)}, got {foil!r}")
    forcing = Forcing(
        checks.finite("--amplitude", amplitude),
        1.0,
        duration,
        checks.positive("--dt", dt),
        substeps,
        window,
    )
    panels = checks.positive_int("--panels", panels)
    snapshots = checks.positive_int("--snapshots", snapshots)
    summary, cycle, run = run_swimmer(out, forcing, foil, panels, snapshots, progress=not json)
    if json:
        print_json(summary)
    else:
        typer.echo(
            f"mean u {cycle.mean_u:.4f} BL/s, u amplitude {cycle.u_amplitude:.4f}, "
            f"omega amplitude {cycle.omega_amplitude:.4f} rad/s, period "
            f"{cycle.period:.3f} s ({run.steps} steps, {run.wall_seconds:.2f} s)"
        )
    if not math.isfinite(cycle.mean_u):
        raise SimulationError("the trajectory's mean speed is not finite")
