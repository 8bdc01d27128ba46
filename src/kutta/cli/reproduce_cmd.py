"""``kutta reproduce``: the whole paper from one command, resumable."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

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

if TYPE_CHECKING:
    from kutta.experiments.budgets import Budget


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
    improved: Annotated[
        bool | None,
        typer.Option(
            "--improved/--no-improved",
            help="Run the improved stage (kutta's improved controller, trained as the "
            "pipeline with the reward of deviations 45; beyond the paper). Default: on with "
            "--full, off with --quick.",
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
    from kutta.experiments.reproduce import reproduce as run_pipeline

    if quick and full:
        raise ParameterError("choose one of --quick and --full, not both")
    chosen = budget("full" if full else "quick")
    stages = _stages(chosen, stage, baselines, improved)
    checks.output_directory("--out", out)
    with open_executor(executor, workers, address) as runner:
        report = run_pipeline(out, chosen, runner, log=typer.echo, stages=stages, progress=progress)
    print_json({"report": str(report), "budget": chosen.name, "stages": list(stages)})


@app.command(
    "publish-policies",
    short_help="Copy a reproduction's trained policies into plain checkpoint folders.",
)
@reports_errors
def publish_policies(
    out: Annotated[Path, typer.Argument(help="A `kutta reproduce` folder.")],
    to: Annotated[Path, typer.Option(help="Folder to write (one checkpoint per run).")] = Path(
        "policies/full"
    ),
) -> None:
    """Copy the best actor and critic of every surrogate (pre-trained), swimmer and improved
    run of OUT into TO/<run>/, with TO/index.json and TO/README.md. Each folder is a
    checkpoint that `kutta evaluate`, `kutta track`, `kutta export` and `kutta grid-eval`
    accept."""
    from kutta.experiments.publish import publish_policies as publish

    if not out.is_dir():
        raise ParameterError(f"{str(out)!r} is not a folder (a `kutta reproduce` output)")
    checks.output_directory("--to", to)
    entries = publish(out, to)
    print_json({"to": str(to), "policies": [entry["name"] for entry in entries]})


def _stages(
    chosen: Budget, named: list[str] | None, baselines: bool | None, improved: bool | None
) -> tuple[str, ...]:
    """The stages to run: those ``named`` (checked), or the budget's defaults with the
    ``--baselines`` / ``--improved`` choices."""
    from kutta.experiments.reproduce import STAGES, default_stages

    if named and (baselines is not None or improved is not None):
        raise ParameterError(
            "--baselines/--no-baselines and --improved/--no-improved choose the default "
            "stages: not with --stage"
        )
    stages = tuple(named) if named else default_stages(chosen, baselines, improved)
    unknown = [name for name in stages if name not in STAGES]
    if unknown:
        raise ParameterError(f"unknown stage(s) {unknown}; allowed: {', '.join(STAGES)}")
    return stages
