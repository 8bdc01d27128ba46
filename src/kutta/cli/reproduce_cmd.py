"""``kutta reproduce``: the whole paper from one command, resumable."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from kutta import checks
from kutta.cli.app import (
    AddressOption,
    ExecutorOption,
    WorkersOption,
    app,
    open_executor,
    print_json,
    reports_errors,
)
from kutta.errors import ParameterError


@app.command(short_help="Run the whole pipeline, resumable, and write its report.md.")
@reports_errors
def reproduce(
    out: Annotated[Path, typer.Option(help="Directory of the reproduction.")] = Path(
        "runs/reproduce"
    ),
    quick: Annotated[
        bool, typer.Option("--quick", help="Reduced budgets (minutes); the default.")
    ] = False,
    full: Annotated[bool, typer.Option("--full", help="The paper's budgets (hours).")] = False,
    stage: Annotated[
        list[str] | None,
        typer.Option(help="Run only these stages (repeat); default: all, in order."),
    ] = None,
    progress: Annotated[
        bool, typer.Option("--progress/--no-progress", help="Progress bars inside the stages.")
    ] = True,
    baselines: Annotated[
        bool | None,
        typer.Option(
            "--baselines/--no-baselines",
            help="Run the baselines stage (tuned gait, SB3 TD3 / SAC on one evaluation grid; "
            "beyond the paper). Default: on with --full, off with --quick.",
        ),
    ] = None,
    executor: ExecutorOption = "auto",
    workers: WorkersOption = None,
    address: AddressOption = None,
) -> None:
    """Run the pipeline (Fig. 2, 3, 5-9) into OUT and write OUT/report.md.

    Stages finished earlier in OUT (with the same budget) are reused, and killed training
    runs resume from their last checkpoint, so an interrupted reproduction picks up where
    it stopped. Independent runs of a stage share the executor's workers.
    """
    from kutta.experiments.budgets import budget
    from kutta.experiments.reproduce import STAGES, default_stages
    from kutta.experiments.reproduce import reproduce as run_pipeline

    if quick and full:
        raise ParameterError("choose one of --quick and --full, not both")
    if stage and baselines is not None:
        raise ParameterError(
            "--baselines/--no-baselines choose the default stages: not with --stage"
        )
    chosen = budget("full" if full else "quick")
    stages = tuple(stage) if stage else default_stages(chosen, baselines)
    unknown = [name for name in stages if name not in STAGES]
    if unknown:
        raise ParameterError(f"unknown stage(s) {unknown}; allowed: {', '.join(STAGES)}")
    checks.output_directory("--out", out)
    with open_executor(executor, workers, address) as runner:
        report = run_pipeline(out, chosen, runner, log=typer.echo, stages=stages, progress=progress)
    print_json({"report": str(report), "budget": chosen.name, "stages": list(stages)})
