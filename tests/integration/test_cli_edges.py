"""Rough edges of the command line: whole summaries in ``kutta --help``, ``plot-runs``
refusing columns it does not know, ``validate --out`` writing its table."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import kutta.validation.reference_cases as reference_cases
from kutta.cli import app
from kutta.validation.cases import CaseResult

runner = CliRunner()


def _summaries(width: int) -> dict[str, str]:
    """Command name -> its summary in ``kutta --help`` at a terminal ``width`` wide."""
    result = runner.invoke(app, ["--help"], terminal_width=width)
    assert result.exit_code == 0, result.output
    lines = result.output.split("Commands:", 1)[1].splitlines()
    summaries: dict[str, str] = {}
    name = ""
    for line in lines:
        entry = re.match(r"^  (\S+)\s+(.*)$", line)
        if entry and not line.startswith("   "):
            name = entry.group(1)
            summaries[name] = entry.group(2).strip()
        elif name and line.strip():
            summaries[name] += " " + line.strip()
    return summaries


@pytest.mark.parametrize("width", [80, 120])
def test_every_help_summary_is_a_whole_sentence(width: int) -> None:
    summaries = _summaries(width)
    assert {"reproduce", "fit", "dataset", "track", "plot-runs", "validate"} <= set(summaries)
    for name, summary in summaries.items():
        assert summary.endswith("."), f"{name}: {summary!r}"
        assert not summary.endswith(("...", "Fig.", "eq.", "e.g.")), f"{name}: {summary!r}"
        assert summary.count("(") == summary.count(")"), f"{name}: {summary!r}"


def _run_with_metrics(directory: Path) -> Path:
    directory.mkdir()
    (directory / "metrics.csv").write_text(
        "iteration,episode_reward,critic_loss\n1,-3.0,0.5\n2,-2.0,0.4\n", encoding="utf-8"
    )
    return directory


def test_plot_runs_refuses_an_unknown_column_naming_the_known(tmp_path: Path) -> None:
    run = _run_with_metrics(tmp_path / "run")
    figure = tmp_path / "curve.png"
    result = runner.invoke(
        app, ["plot-runs", str(run), "--out", str(figure), "--column", "no_such_column"]
    )
    assert result.exit_code == 2
    message = result.stderr.strip()
    assert len(message.splitlines()) == 1
    assert "no_such_column" in message
    assert "iteration, episode_reward, critic_loss" in message
    assert not figure.exists()


def test_plot_runs_refuses_a_column_without_values(tmp_path: Path) -> None:
    run = tmp_path / "run"
    run.mkdir()
    (run / "metrics.csv").write_text("iteration,episode_reward,eval\n1,-3.0,\n", "utf-8")
    figure = tmp_path / "curve.png"
    result = runner.invoke(app, ["plot-runs", str(run), "--out", str(figure), "--column", "eval"])
    assert result.exit_code == 2
    assert "'eval'" in result.stderr
    assert not figure.exists()


def test_plot_runs_draws_a_known_column(tmp_path: Path) -> None:
    run = _run_with_metrics(tmp_path / "run")
    figure = tmp_path / "curve.png"
    result = runner.invoke(
        app, ["plot-runs", str(run), "--out", str(figure), "--column", "critic_loss"]
    )
    assert result.exit_code == 0, result.output
    assert figure.stat().st_size > 1000


def _case(name: str, value: float, passed: bool) -> object:
    def case(quick: bool) -> CaseResult:
        error = 0.0 if passed else 1.0
        arrays = {"x": np.linspace(0.0, 1.0, 5), "y": np.linspace(0.0, 1.0, 5)}
        return CaseResult(name, value, 1.0, error, 0.1, "a test case", arrays)

    return case


def test_validate_out_writes_table_md_and_json(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    cases = (_case("first case", 1.0, True), _case("second case", 2.0, False))
    monkeypatch.setattr(reference_cases, "ALL_CASES", cases)
    monkeypatch.setattr("kutta.plotting.validation_extra.any_case_figure", _blank_figure)
    result = runner.invoke(app, ["validate", "--quick", "--out", str(tmp_path)])
    assert result.exit_code == 1  # the second case fails, and the tables say so
    rows = json.loads((tmp_path / "table.json").read_text(encoding="utf-8"))
    assert [row["case"] for row in rows] == ["first case", "second case"]
    assert [row["ok"] for row in rows] == [True, False]
    assert all(row["seconds"] >= 0.0 for row in rows)
    table = (tmp_path / "table.md").read_text(encoding="utf-8").splitlines()
    assert table[0].startswith("| case | kutta | reference | error | tolerance | ok |")
    assert table[2].startswith("| first case | 1 | 1 |")
    assert "| yes |" in table[2]
    assert "| NO |" in table[3]
    assert not list(tmp_path.glob(".*"))  # atomic writes leave no temporary files


def _blank_figure(result: CaseResult) -> object:
    from matplotlib.figure import Figure

    figure = Figure(figsize=(1, 1))
    figure.add_subplot().set_title(result.name)
    return figure
