"""`kutta reproduce` end to end on a tiny budget: every stage, the report, reuse, resume."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from kutta.cli import app
from kutta.errors import ParameterError
from kutta.experiments.budgets import Budget, budget
from kutta.experiments.reproduce import STAGES, default_stages, reproduce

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
    limit_cycle_seconds=30.0,
)


def _train_then(out: Path, stage: str, monkeypatch: pytest.MonkeyPatch) -> dict[str, Any]:
    """The TINY fits and training runs, then ``stage`` on a one-case grid; its summary."""
    from kutta.experiments import budgets
    from kutta.experiments.controller_grid import EvaluationGrid

    tiny_grid = EvaluationGrid(
        speeds=(1.0,), heading_steps=(), seeds=(0,), episode_seconds=20.0, transient=10.0
    )
    monkeypatch.setattr(budgets.Budget, "grid", lambda self: tiny_grid)
    reproduce(out, TINY, log=lambda _: None, stages=("fig3", "surrogate", "swimmer", stage))
    summary: dict[str, Any] = json.loads((out / stage / "stage.json").read_text())["summary"]
    return summary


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
    assert default_stages(TINY) == tuple(s for s in STAGES if s not in ("improved", "baselines"))
    for stage in default_stages(TINY):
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
    assert sum("reused" in m for m in messages) == len(default_stages(TINY)) - 2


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


def test_the_baselines_stage_is_on_by_default_with_the_full_budget_only() -> None:
    assert "baselines" in default_stages(budget("full"))
    assert "baselines" not in default_stages(budget("quick"))
    assert "baselines" in default_stages(budget("quick"), baselines=True)
    assert "baselines" not in default_stages(budget("full"), baselines=False)
    from kutta.experiments.controller_grid import DEFAULT_GRID

    assert budget("full").grid() == DEFAULT_GRID
    assert budget("quick").grid().seeds == (0,)
    assert budget("quick").grid().cases == DEFAULT_GRID.cases
    with pytest.raises(ParameterError, match="baseline_budget must be quick or full"):
        Budget("x", 1, 10, (0, 1, 2, 3, 4), 1, 1, 1, 1.0, baseline_budget="huge")
    result = CliRunner().invoke(app, ["reproduce", "--stage", "fig2", "--no-baselines"])
    assert result.exit_code != 0
    assert "not with --stage" in result.output


def test_the_improved_stage_is_on_by_default_with_the_full_budget_only() -> None:
    assert "improved" in default_stages(budget("full"))
    assert "improved" not in default_stages(budget("quick"))
    assert "improved" in default_stages(budget("quick"), improved=True)
    assert "improved" not in default_stages(budget("full"), improved=False)
    both = default_stages(budget("full"))
    assert both.index("fig9") < both.index("improved") < both.index("baselines")
    result = CliRunner().invoke(app, ["reproduce", "--stage", "fig2", "--improved"])
    assert result.exit_code != 0
    assert "not with --stage" in result.output


@pytest.mark.slow
def test_the_improved_stage_trains_with_its_reward_and_meets_the_pipeline_on_one_grid(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A tiny improved stage: its surrogate and transfer runs, then one grid with the
    pipeline's fine-tuned policy; the pipeline's total time leaves the stage out."""
    from kutta.agents.config import load_config
    from kutta.experiments.stages import IMPROVED_REWARD

    out = tmp_path / "repro"
    summary = _train_then(out, "improved", monkeypatch)
    assert set(summary["runs"]) == {"improved-low-s0", "improved-transfer-low-s0"}
    assert set(summary["grid"]["controllers"]) == {
        "improved-low-s0",
        "improved-transfer-low-s0",
        "improved-transfer-low-s0 + speed loop 0.05/s",
        "transfer-low-s0",
    }
    assert summary["speed_gain"] == 0.05
    for name, stage in (
        ("improved-low-s0", "surrogate-dpg"),
        ("improved-transfer-low-s0", "transfer"),
    ):
        config = load_config(stage, out / "improved" / name / "config.toml")
        assert dict(config.environment.reward) == IMPROVED_REWARD
    tuned = load_config("transfer", out / "improved" / "improved-transfer-low-s0" / "config.toml")
    assert tuned.init.checkpoint == str(
        out / "improved" / "improved-low-s0" / "checkpoints" / "best"
    )
    text = (out / "report.md").read_text()
    assert "kutta's improved controller on the swimmer's grid" in text
    assert "| improved-transfer-low-s0 + speed loop 0.05/s | " in text
    assert "At constant heading, the steady speed error" in text
    from kutta.experiments.track_checkpoint import TRACKING_PATHS

    folders = {"k=0": "k0", "k=0.05": "k0.05", "k=0.05,k_h=0.05": "k0.05-h0.05"}
    assert set(summary["tracks"]) == set(folders)
    for loops, folder in folders.items():
        assert set(summary["tracks"][loops]) == set(TRACKING_PATHS)
        for name in TRACKING_PATHS:
            metrics = summary["tracks"][loops][name]["s0"]
            assert metrics["mean_cross_track"] >= 0.0
            assert (out / "improved" / "tracks" / folder / "s0" / name).is_dir()
    line = summary["tracks"]["k=0.05,k_h=0.05"]["line"]["s0"]
    assert (line["speed_gain"], line["heading_gain"]) == (0.05, 0.05)
    assert summary["tracks"]["k=0.05"]["line"]["s0"]["heading_gain"] == 0.0
    assert "| 0.05 | 0 | figure-eight | " in text
    assert "| 0.05 | 0.05 | figure-eight | " in text
    assert "| the paper's pipeline (fig3, surrogate, swimmer) |" in text


@pytest.mark.slow
def test_the_baselines_stage_compares_every_controller(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A tiny baselines stage: gait, SB3 TD3/SAC and the pipeline's policies on one grid."""
    from kutta.baselines import config as baseline_config
    from kutta.experiments import gait

    tiny_sb3 = baseline_config.BaselineBudget("quick", 200, 4, 1, 1, 20, 1, 1)
    monkeypatch.setitem(baseline_config.BUDGETS, "quick", tiny_sb3)
    tiny_search = gait.GaitSearchSettings(
        targets=(1.0,),
        amplitudes=(1.0, 2.0),
        frequencies=(1.0,),
        gains=(1.0,),
        rounds=1,
        episodes=((101, 0.0),),
        episode_seconds=20.0,
        step_time=10.0,
    )
    monkeypatch.setattr(gait, "GaitSearchSettings", lambda: tiny_search)
    out = tmp_path / "repro"
    summary = _train_then(out, "baselines", monkeypatch)
    controllers = set(summary["grid"]["controllers"])
    assert controllers == {
        "low-surrogate-s0",
        "transfer-low-s0",
        "transfer-low-s0-grid-selected",
        "direct-s0",
        "tuned-gait",
        "td3-surrogate-s0",
        "td3-fine-tuned-s0",
        "sac-surrogate-s0",
        "sac-fine-tuned-s0",
    }, controllers
    selection = summary["selection"]["transfer-low-s0"]
    assert selection["chosen"] in selection["scores"]
    assert {"best", "final"} <= set(selection["scores"])
    assert summary["sb3"]["td3-s0"]["surrogate"]["env_steps"] == 200
    assert summary["sb3"]["sac-s0"]["fine-tuned"]["env_steps"] == 20
    # stored relative to the output folder, so the folder can be moved or committed
    surrogate = summary["sb3"]["td3-s0"]["surrogate"]["checkpoint"]
    assert surrogate == "baselines/td3-s0/surrogate/checkpoints/final"
    assert (out / surrogate / "weights.npz").is_file()
    assert summary["grid"]["out"] == "baselines/grid"
    assert set(summary["grid"]["wins"]) == {"u1", "all"}
    text = (out / "report.md").read_text()
    assert "Controllers on one evaluation grid on the swimmer" in text
    assert "Who wins each case" in text


def test_budgets_choose_checkpoints_on_the_selection_episodes() -> None:
    full, quick = budget("full"), budget("quick")
    # about `selections` measurements over a run: every ceil(iterations / selections)
    assert full.selection(3000).kind == "evaluation"
    assert full.selection(3000).every == 300
    assert full.selection(150).every == 15
    assert quick.selection(8).every == 3
    assert quick.selection(120).every == 40
    paper = Budget("x", 1, 10, (0, 1, 2, 3, 4), 1, 1, 1, 1.0, selections=0)
    assert paper.selection(100).kind == "exploration"
    with pytest.raises(ParameterError, match="selections"):
        Budget("x", 1, 10, (0, 1, 2, 3, 4), 1, 1, 1, 1.0, selections=-1)


def test_the_fig2_swimmer_runs_end_on_the_limit_cycle_window() -> None:
    from kutta.analysis import LIMIT_CYCLE_DURATION, LIMIT_CYCLE_WINDOW

    assert budget("quick").limit_cycle_seconds == LIMIT_CYCLE_DURATION
    assert budget("quick").limit_cycle_window() == LIMIT_CYCLE_WINDOW
    assert TINY.limit_cycle_window() == pytest.approx(10.0)
    with pytest.raises(ParameterError, match="limit_cycle_seconds"):
        Budget("x", 1, 10, (0, 1, 2, 3, 4), 1, 1, 1, 1.0, limit_cycle_seconds=0.0)
