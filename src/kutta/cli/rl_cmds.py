"""``kutta train`` and ``kutta evaluate``: the curriculum's stages and their figures."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from kutta import checks
from kutta.cli.app import (
    AddressOption,
    CheckpointArgument,
    ExecutorOption,
    WorkersOption,
    app,
    open_executor,
    print_json,
    reports_errors,
)
from kutta.errors import ParameterError

_STAGE_HELP = (
    "Stage: pretrain, surrogate-dpg, surrogate-dpg-random-init, transfer or direct-swimmer."
)


@app.command(short_help="Train one stage of the curriculum.")
@reports_errors
def train(
    stage: Annotated[str, typer.Argument(help=_STAGE_HELP)],
    out: Annotated[Path, typer.Option(help="Run directory (config, metrics, checkpoints).")],
    config: Annotated[
        Path | None, typer.Option(help="TOML config [default: the stage's paper settings].")
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="Override a setting, key=value (dotted keys, TOML values)."),
    ] = None,
    resume: Annotated[
        bool, typer.Option(help="Continue the run in --out from its checkpoint.")
    ] = False,
    seed: Annotated[
        int | None, typer.Option(help="Seed of the run (same as --set seed=N).")
    ] = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
    executor: ExecutorOption = "auto",
    workers: WorkersOption = None,
    address: AddressOption = None,
) -> None:
    """Train one stage of the curriculum (pre-training, DPG, transfer, baselines).

    The episodes of an iteration run on the chosen executor; the result is the same on
    every executor and worker count.
    """
    from kutta.agents.config import check_resolved, load_config
    from kutta.agents.trainer import train as run_training

    checks.output_directory("--out", out)
    if config is not None:
        checks.input_file("--config", config)
    if resume and config is None and (out / "config.toml").is_file():
        config = out / "config.toml"
    resolved = load_config(stage, config, list(set_ or []))
    if seed is not None:
        resolved = dataclasses.replace(resolved, seed=seed)
    if not progress:
        resolved = dataclasses.replace(resolved, progress_bar=False)
    check_resolved(resolved)  # before any worker starts or any file is written
    with open_executor(executor, workers, address) as runner:
        result = run_training(resolved, out, resume=resume, executor=runner)
    print_json(
        {
            "run_dir": str(result.run_dir),
            "iterations": result.iterations,
            "best_reward": result.best_reward if result.iterations else None,
            "best_iteration": result.best_iteration,
            "pretrain": result.pretrain,
        }
    )


@app.command(short_help="Run a checkpoint's deterministic policy from rest and plot it.")
@reports_errors
def evaluate(
    checkpoint: CheckpointArgument,
    out: Annotated[Path, typer.Option(help="Directory for the figures and metrics.")],
    backend: Annotated[
        str | None, typer.Option(help="sleigh or swimmer [default: the policy's training one].")
    ] = None,
    u_target: Annotated[
        list[float] | None, typer.Option("--u-target", help="Target speed; repeat for several.")
    ] = None,
    sleigh_params: Annotated[
        str | None,
        typer.Option(help="Sleigh preset or .toml file [default: the policy's training one]."),
    ] = None,
    seconds: Annotated[float, typer.Option(help="Episode length [s].")] = 100.0,
    transient: Annotated[
        float, typer.Option(help="Seconds dropped before the limit cycle.")
    ] = 50.0,
    theta_target: Annotated[float, typer.Option(help="Target heading [deg].")] = 0.0,
    executor: ExecutorOption = "auto",
    workers: WorkersOption = None,
    address: AddressOption = None,
) -> None:
    """Run the deterministic policy from rest; write Fig. 5c/5d, 6, 7 style plots and metrics."""
    from kutta.agents.config import EVALUATION_TARGETS
    from kutta.experiments.evaluation import evaluate_policy, write_evaluation
    from kutta.experiments.policy_environment import describe_line

    checks.output_directory("--out", out)
    targets = u_target if u_target else list(EVALUATION_TARGETS)
    seconds = checks.positive("--seconds", seconds)
    if not 0.0 <= transient < seconds:
        raise ParameterError(f"--transient must lie in [0, {seconds}), got {transient!r}")
    with open_executor(executor, workers, address) as runner:
        report = evaluate_policy(
            checkpoint,
            backend,
            targets,
            sleigh_params,
            seconds,
            transient,
            float(np.radians(theta_target)),
            runner,
        )
    environment = report.environment or {}
    typer.echo(f"kutta: evaluating on {describe_line(environment)}", err=True)
    write_evaluation(report, out, title=f"{checkpoint} on {environment['backend']}")
    print_json(report.summary())


@app.command("plot-runs", short_help="Plot one metrics column of several runs.")
@reports_errors
def plot_runs(
    runs: Annotated[list[Path], typer.Argument(help="Run directories (with metrics.csv).")],
    out: Annotated[Path, typer.Option(help="PNG file to write.")],
    column: Annotated[str, typer.Option(help="metrics.csv column to plot.")] = "episode_reward",
) -> None:
    """Plot one metrics column of several runs against iteration (Fig. 5a/5b style)."""
    from kutta.experiments.training_jobs import read_metrics
    from kutta.plotting.common import save_png
    from kutta.plotting.learning import learning_curves

    checks.output_file("--out", out)
    curves = {run.name: read_metrics(run, column) for run in runs}
    if not any(values.size for _, values in curves.values()):
        raise ParameterError(f"no run has a value in the column {column!r}: nothing to plot")
    save_png(learning_curves(curves, ylabel=column), out)
    print_json({"figure": str(out), "runs": [str(r) for r in runs]})
