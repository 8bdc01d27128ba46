"""The ``kutta`` command line.

Each subcommand lives in its own module and registers itself on :data:`app`; this
package imports them in the order they appear in ``kutta --help``.
"""

from __future__ import annotations

from kutta.cli import (
    baseline_cmd,  # noqa: F401  (registers `kutta baseline train`, `kutta baseline fine-tune`)
    export_cmd,  # noqa: F401  (registers `kutta export`)
    grid_cmds,  # noqa: F401  (registers `kutta grid-eval`, `kutta gait-search`)
    identify_cmds,  # noqa: F401  (registers `kutta dataset`, `kutta fit`)
    panel_cmds,  # noqa: F401  (registers `kutta validate`, `kutta swim`)
    reproduce_cmd,  # noqa: F401  (registers `kutta reproduce`)
    rl_cmds,  # noqa: F401  (registers `kutta train`, `kutta evaluate`, `kutta plot-runs`)
    sleigh_cmd,  # noqa: F401  (registers `kutta sleigh`)
    station_cmd,  # noqa: F401  (registers `kutta station`)
    track_cmd,  # noqa: F401  (registers `kutta track`)
)
from kutta.cli.app import app


def main() -> None:
    """Entry point of the ``kutta`` console script."""
    app()


__all__ = ["app", "main"]
