"""`kutta sleigh` end to end: files, figure, JSON summary, refusals."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from kutta.cli import app
from kutta.fileio import load_npz

runner = CliRunner()


def test_sleigh_writes_trajectory_figure_and_summary(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = runner.invoke(
        app,
        [
            "sleigh",
            "--preset",
            "high-speed",
            "--amplitude",
            "1.2",
            "--duration",
            "100",
            "--out",
            str(out),
            "--json",
        ],
    )
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    for key in ("mean_u", "u_amplitude", "omega_amplitude", "period"):
        assert np.isfinite(summary[key])
    assert summary["period"] == pytest.approx(2 * np.pi, rel=1e-2)
    assert 1.7 < summary["mean_u"] < 2.0
    assert sorted(p.name for p in out.iterdir()) == [
        "config.toml",
        "fig2a.png",
        "summary.json",
        "trajectory.csv",
        "trajectory.npz",
    ]
    data = load_npz(out / "trajectory.npz")
    assert data["states"].shape == (1001, 5)
    csv = (out / "trajectory.csv").read_text().splitlines()
    assert csv[0] == "t,u,omega,x,y,theta,torque"
    assert len(csv) == 1002
    assert (out / "fig2a.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    config = tomllib.loads((out / "config.toml").read_text())
    assert config["sleigh"]["mass"] == 0.36
    assert config["forcing"]["amplitude"] == 1.2


def test_params_file_overrides_preset(tmp_path: Path) -> None:
    params = tmp_path / "p.toml"
    params.write_text("[sleigh]\nm = 1.0\nI = 1.0\nb = 0.1\nc_u = 0.05\nc_w = 0.01\n")
    result = runner.invoke(
        app,
        [
            "sleigh",
            "--params",
            str(params),
            "--duration",
            "30",
            "--out",
            str(tmp_path / "o"),
            "--json",
        ],
    )
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["params"]["mass"] == 1.0


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--preset", "medium"], "unknown sleigh preset 'medium'"),
        (["--dt", "0"], "--dt must be > 0"),
        (["--duration", "nan"], "--duration must be finite"),
        (["--window", "500"], "--window must be <= --duration"),
        (["--substeps", "0"], "--substeps must be a whole number >= 1"),
    ],
)
def test_bad_flags_are_refused_and_nothing_is_written(
    tmp_path: Path, args: list[str], message: str
) -> None:
    out = tmp_path / "never"
    result = runner.invoke(app, ["sleigh", "--out", str(out), *args])
    assert result.exit_code == 2
    assert message in result.stderr
    assert not out.exists()


def test_every_command_has_help() -> None:
    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0
    commands = sorted(typer.main.get_command(app).commands)  # type: ignore[attr-defined]
    assert "sleigh" in commands
    for name in commands:
        help_result = runner.invoke(app, [name, "--help"])
        assert help_result.exit_code == 0, name
        assert "--help" in help_result.output


def test_help_keeps_units_in_brackets() -> None:
    # Rich markup would read "[s]" as a style tag and print "Simulated time ."
    result = runner.invoke(app, ["swim", "--help"])
    assert result.exit_code == 0
    assert "Simulated time [s];" in result.output
    assert "(default: every core)" in runner.invoke(app, ["train", "--help"]).output
