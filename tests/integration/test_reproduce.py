"""`kutta reproduce` end to end on a tiny budget: every stage, the report, reuse, resume."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from kutta.cli import app
from kutta.errors import ParameterError
from kutta.experiments.budgets import Budget, budget
from kutta.experiments.reproduce import STAGES, reproduce

#: The smallest budget that exercises every stage (seconds of work, not a result).
TINY = Budget(
    name="tiny",
    seeds=1,
    surrogate_iterations=3,
    curriculum_starts=(0, 1, 2, 3, 4),
    evaluate_every=1,
    swimmer_trajectories=2,
    swimmer_updates=2,
    tracking_seconds=10.0,
    evaluation_seconds=10.0,
)


def test_one_stage_runs_writes_its_marker_and_a_rerun_reuses_it(tmp_path: Path) -> None:
    out = tmp_path / "repro"
    messages: list[str] = []
    reproduce(out, TINY, log=messages.append, stages=("fig2",))
    marker = json.loads((out / "fig2" / "stage.json").read_text())
    assert marker["budget"] == "tiny"
    assert marker["seconds"] > 0.0
    assert (out / "fig2" / "fig2b.png").read_bytes()[:4] == b"\x89PNG"
    text = (out / "report.md").read_text()
    assert "| swimmer u0, A = 1.0 [BL/s] | 0.606 |" in text
    assert "not run yet" in text  # the other stages
    messages.clear()
    reproduce(out, TINY, log=messages.append, stages=("fig2",))
    assert len(messages) == 1
    assert "[fig2] done earlier" in messages[0]


@pytest.mark.slow
def test_every_stage_runs_the_report_fills_and_a_rerun_reuses_them(tmp_path: Path) -> None:
    out = tmp_path / "repro"
    messages: list[str] = []
    report = reproduce(out, TINY, log=messages.append)
    for stage in STAGES:
        marker = json.loads((out / stage / "stage.json").read_text())
        assert marker["budget"] == "tiny"
    text = report.read_text()
    assert "not run yet" not in text
    assert "| swimmer u0, A = 1.0 [BL/s] | 0.606 |" in text
    for figure in (
        "fig2/fig2a.png",
        "fig2/fig2b.png",
        "fig3/fig3a.png",
        "fig5/fig5ab-u0.8.png",
        "fig678/fig6a.png",
        "fig678/fig8a.png",
    ):
        assert (out / figure).read_bytes()[:4] == b"\x89PNG", figure
    assert (out / "fig3" / "low-speed.toml").is_file()
    assert (out / "surrogate" / "low-pretrain-s0" / "config.toml").is_file()
    # The swimmer's runs trained during the surrogate stage, beside its runs: the swimmer
    # stage found every one finished, with its size and wall time from its final checkpoint.
    swimmer_runs = json.loads((out / "swimmer" / "stage.json").read_text())["summary"]
    assert set(swimmer_runs) == {"transfer-low-s0", "direct-s0", "transfer-high-s0"}
    for record in swimmer_runs.values():
        assert record["reused"] is True
        assert record["iterations"] == TINY.swimmer_trajectories
        assert record["seconds"] > 0.0
    surrogate_runs = json.loads((out / "surrogate" / "stage.json").read_text())["summary"]
    assert all(record["reused"] is False for record in surrogate_runs.values())

    # Killed after the swimmer stage: remove the later markers; only those stages rerun.
    for stage in ("fig678", "fig9"):
        (out / stage / "stage.json").unlink()
    messages.clear()
    reproduce(out, TINY, log=messages.append)
    reran = [m for m in messages if m.endswith("running")]
    assert reran == ["[fig678] running", "[fig9] running"]
    assert sum("reused" in m for m in messages) == len(STAGES) - 2


def test_budgets_and_refusals() -> None:
    assert budget("full").surrogate_iterations == 3000
    assert budget("full").curriculum_starts == (0, 500, 1000, 1500, 2500)
    assert budget("full").swimmer_trajectories * budget("full").swimmer_updates == 7500
    with pytest.raises(ParameterError, match="budget must be one of"):
        budget("medium")
    with pytest.raises(ParameterError, match="curriculum_starts must rise from 0"):
        Budget("x", 1, 10, (0, 5, 5, 6, 7), 1, 1, 1, 1.0)
    runner = CliRunner()
    result = runner.invoke(app, ["reproduce", "--quick", "--full"])
    assert result.exit_code == 2
    assert "choose one of --quick and --full" in result.stderr
    result = runner.invoke(app, ["reproduce", "--stage", "fig4"])
    assert result.exit_code == 2
    assert "unknown stage(s) ['fig4']" in result.stderr
