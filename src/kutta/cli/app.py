"""The Typer application that every subcommand module registers on, and shared helpers."""

from __future__ import annotations

import functools
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, ParamSpec, TypeVar

import typer

from kutta.errors import KuttaError

if TYPE_CHECKING:
    from kutta.parallel import Executor

app = typer.Typer(
    name="kutta",
    help="Physics-informed reinforcement learning for fish-like swimming robots.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # Plain help: Rich markup would eat the units in brackets ([s], [deg], [BL]).
    rich_markup_mode=None,
)

P = ParamSpec("P")
R = TypeVar("R")

#: Exit code for input kutta refuses (bad flag values, bad files).
EXIT_BAD_INPUT = 2
#: Exit code for a simulation or training that failed while running.
EXIT_FAILED = 1


def reports_errors(command: Callable[P, R]) -> Callable[P, R]:
    """Turn kutta's own errors into one clear line on stderr and a non-zero exit code."""

    @functools.wraps(command)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return command(*args, **kwargs)
        except KuttaError as error:
            code = EXIT_BAD_INPUT if isinstance(error, ValueError) else EXIT_FAILED
            typer.echo(f"kutta: error: {error}", err=True)
            raise typer.Exit(code) from None

    return wrapper


def print_json(obj: Any) -> None:
    """Print ``obj`` as JSON on stdout (what ``--json`` flags produce)."""
    json.dump(obj, sys.stdout, indent=2, sort_keys=True)
    sys.stdout.write("\n")


def _print_version(value: bool) -> None:
    if value:
        from kutta import __version__

        typer.echo(f"kutta {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_print_version, is_eager=True, help="Print the version."
    ),
) -> None:
    """Physics-informed reinforcement learning for fish-like swimming robots."""


#: Options shared by the commands that run many episodes (the rollout layer).
ExecutorOption = Annotated[
    str,
    typer.Option(
        "--executor",
        help="Who runs the episodes: auto (a process pool on every core when there are "
        "several), inprocess, process, or ray.",
    ),
]
WorkersOption = Annotated[int | None, typer.Option(help="Parallel workers (default: every core).")]
CheckpointArgument = Annotated[
    Path, typer.Argument(help="Checkpoint directory (e.g. RUN/checkpoints/best).")
]
AddressOption = Annotated[
    str | None,
    typer.Option(help="Ray only: address of a running cluster (`ray start --head`)."),
]


def open_executor(kind: str, workers: int | None, address: str | None) -> Executor:
    """The executor the flags ask for (validated by :func:`kutta.parallel.make_executor`)."""
    from kutta.agents.rollout import warm_up
    from kutta.parallel import make_executor

    return make_executor(kind, workers=workers, address=address, warm_up=warm_up)
