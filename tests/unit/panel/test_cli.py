"""``kutta validate`` and ``kutta swim`` write their table, files and JSON summary."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

import kutta.cli.panel_cmds  # noqa: F401  (registers the commands)
from kutta.cli.app import app
from kutta.fileio import load_npz


def test_swim_writes_trajectory_wake_figure_and_json(tmp_path: Path) -> None:
    result = CliRunner().invoke(
        app,
        [
            "swim",
            "--duration",
            "13",
            "--window",
            "12.6",
            "--panels",
            "60",
            "--out",
            str(tmp_path),
            "--json",
        ],
    )
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    for key in ("mean_u", "u_amplitude", "omega_amplitude", "period", "steps", "wall_seconds"):
        assert key in summary
    assert summary["steps"] == 130
    trajectory = load_npz(tmp_path / "trajectory.npz")
    assert trajectory["t"].shape == (131,)
    assert trajectory["forces"].shape == (130, 2)
    assert load_npz(tmp_path / "wake.npz")["final_positions"].shape == (130, 2)
    assert (tmp_path / "swimmer.png").stat().st_size > 0


def test_swim_refuses_an_unknown_foil(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["swim", "--foil", "plate", "--out", str(tmp_path)])
    assert result.exit_code == 2
