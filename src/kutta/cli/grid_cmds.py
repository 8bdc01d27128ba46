"""``kutta grid-eval`` and ``kutta gait-search``: every controller on one evaluation grid,
and the tuned sine-gait baseline (docs/evaluation.md)."""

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

_GRID_HELP = (
    "default: u_t 0.5-2.5 and four heading steps at 1.5, 3 seeds (27 episodes); "
    "selection: u_t 0.5, 1.5, 2.5 and one +45 deg step, seed 1000 (4 episodes)."
)


@app.command("grid-eval", short_help="Evaluate controllers on the fixed evaluation grid.")
@reports_errors
def grid_eval(
    out: Annotated[Path, typer.Option(help="Directory for grid.csv, episodes.csv, grid.json.")],
    checkpoints: Annotated[
        list[Path] | None,
        typer.Argument(
            help="Checkpoint folders or exported policies (.onnx, .pt).", show_default=False
        ),
    ] = None,
    gait: Annotated[
        list[Path] | None,
        typer.Option("--gait", help="A gait file of `kutta gait-search`; repeat for several."),
    ] = None,
    backend: Annotated[str, typer.Option(help="sleigh or swimmer.")] = "sleigh",
    sleigh_params: Annotated[
        str | None, typer.Option(help="Sleigh preset or .toml file [default: low-speed].")
    ] = None,
    grid: Annotated[str, typer.Option(help=_GRID_HELP)] = "default",
    seed: Annotated[
        list[int] | None, typer.Option("--seed", help="Seed instead of the grid's; repeat.")
    ] = None,
    speed_gain: Annotated[
        float,
        typer.Option(
            help="Speed loop gain k in 1/s around every policy (beyond the paper; 0: none): "
            "the policy is given u_t plus k times the integrated u_t - u."
        ),
    ] = 0.0,
    executor: ExecutorOption = "auto",
    workers: WorkersOption = None,
    address: AddressOption = None,
) -> None:
    """Run every controller (checkpoints, exported policies, gaits) on the same grid.

    Writes grid.csv (per case and over all cases: reward per step of eq. 13 with the
    paper's weights, steady speed, heading errors, settling time, torque, clipped share),
    episodes.csv, grid.json and, for several controllers, wins.csv and wins.md (who wins
    each case by reward per step).
    """
    from kutta.experiments.grid_runs import (
        grid_spec,
        load_controllers,
        resolve_grid,
        run_grid_eval,
        winner_of_all,
    )

    checks.output_directory("--out", out)
    spec = grid_spec(backend, sleigh_params)
    chosen = resolve_grid(grid, seed)
    controllers = load_controllers(list(checkpoints or []), list(gait or []), spec, speed_gain)
    with open_executor(executor, workers, address) as runner:
        summary = run_grid_eval(controllers, spec, chosen, out, runner)
    typer.echo(summary.get("win_table", ""), err=True, nl=False)
    typer.echo(f"kutta: {winner_of_all(summary)}; written to {out}", err=True)
    print_json({k: v for k, v in summary.items() if k != "win_table"})


@app.command("gait-search", short_help="Tune the sine-gait baseline on the sleigh surrogate.")
@reports_errors
def gait_search(
    out: Annotated[Path, typer.Option(help="Directory for gait.json and search.csv.")],
    params: Annotated[
        str | None, typer.Option(help="Sleigh preset or .toml file [default: low-speed].")
    ] = None,
    target: Annotated[
        list[float] | None,
        typer.Option("--target", help="Training u_t [BL/s]; repeat [default: 0.6, 0.9, ..., 2.4]."),
    ] = None,
    rounds: Annotated[int, typer.Option(help="Compass-search rounds after the coarse grid.")] = 8,
    executor: ExecutorOption = "auto",
    workers: WorkersOption = None,
    address: AddressOption = None,
) -> None:
    """Tune tau = clip(A sin(w t) + K theta_e, -tau_m, tau_m) at each training u_t.

    For each target: a coarse grid over (A, w, K), then a compass search, maximising the
    mean reward per step of eq. (13) over six training episodes (docs/evaluation.md).
    Writes gait.json (the table, with the search and its cost) and search.csv.
    """
    from kutta.experiments.grid_runs import run_gait_search, search_settings, sleigh_parameters

    checks.output_directory("--out", out)
    settings = search_settings(target, rounds)
    sleigh_parameters("--params", params)  # refused before any worker starts
    with open_executor(executor, workers, address) as runner:
        summary = run_gait_search(params, out, settings, runner)
    typer.echo(
        f"kutta: {summary['episodes']} episodes in {summary['wall_seconds']:.1f} s; "
        f"wrote {summary['gait']}",
        err=True,
    )
    print_json(summary)
