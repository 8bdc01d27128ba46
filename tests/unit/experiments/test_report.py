"""report.md from hand-written stage summaries: medians over seeds, wall times, labels."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from kutta.experiments.budgets import QUICK, Budget
from kutta.experiments.report import write_report
from kutta.experiments.reproduce import Context
from kutta.fileio import write_text
from kutta.parallel import InProcessExecutor

CUSTOM = Budget(
    name="medium",
    seeds=3,
    surrogate_iterations=6,
    curriculum_starts=(0, 1, 2, 3, 4),
    evaluate_every=1,
    swimmer_trajectories=2,
    swimmer_updates=2,
    tracking_seconds=10.0,
)


def _metrics(cross_track: float) -> dict[str, float]:
    return {
        "mean_cross_track": cross_track,
        "max_cross_track": 2 * cross_track,
        "mean_speed_error": 0.1,
        "mean_speed_bias": -0.05,
        "fraction_completed": 0.5,
        "duration": 10.0,
    }


def _stage(out: Path, name: str, summary: dict[str, Any]) -> None:
    record = {"budget": "medium", "seconds": 12.0, "summary": summary}
    write_text(out / name / "stage.json", json.dumps(record))


def _report(out: Path, budget: Budget, stages: tuple[str, ...]) -> str:
    context = Context(out, budget, InProcessExecutor(), lambda _: None)
    return write_report(context, stages).read_text(encoding="utf-8")


def test_path_tracking_rows_give_the_median_and_range_over_seeds(tmp_path: Path) -> None:
    per_seed = {f"s{k}": _metrics(c) for k, c in enumerate((1.0, 3.0, 2.0))}
    _stage(tmp_path, "fig9", {"line": per_seed})
    text = _report(tmp_path, CUSTOM, ("fig9",))
    assert "| line | 2 [1, 3] | 4 [2, 6] | 0.1 [0.1, 0.1] | -0.05 [-0.05, -0.05] |" in text
    assert "budget **medium** (a custom budget, given below)" in text


def test_an_older_single_policy_tracking_summary_still_reads(tmp_path: Path) -> None:
    _stage(tmp_path, "fig9", {"circle": _metrics(1.5)})
    assert "| circle | 1.5 | 3 | 0.1 | -0.05 | 0.50 |" in _report(tmp_path, QUICK, ("fig9",))


def test_costs_come_from_the_runs_wall_times(tmp_path: Path) -> None:
    summary = {
        "transfer-low-s0": {"iterations": 2},
        "transfer-low-s1": {"iterations": 2},
        "direct-s0": {"iterations": 2},
    }
    _stage(tmp_path, "swimmer", summary)
    for name, seconds in (("transfer-low-s0", 60.0), ("transfer-low-s1", 180.0)):
        rows = f"iteration,elapsed_seconds\n0,{seconds / 2}\n1,{seconds}\n"
        write_text(tmp_path / "swimmer" / name / "metrics.csv", rows)
    text = _report(tmp_path, CUSTOM, ("swimmer",))
    # The direct baseline is not a fine-tuning cost: the median of 1 and 3 min.
    assert "| about 16 h | 2 [1, 3] min per run (trajectories: 2;" in text
    assert "| 1000 DPG updates | 16.1 min | see benchmarks/RESULTS.md |" in text


def test_the_relative_progress_speed_is_progress_over_u_ref() -> None:
    from kutta.experiments.report import relative_progress_speed

    # u_ref = 0.9 - (-0.1) = 1.0, so the body progresses 10 % short of it
    metrics = {"mean_progress_speed": 0.9, "mean_progress_speed_bias": -0.1}
    assert relative_progress_speed(metrics) == pytest.approx(-0.1, abs=1e-15)


def test_the_improved_track_rows_name_both_loops_gains() -> None:
    from kutta.experiments.report import improved_track_rows

    def metrics(cross_track: float, gains: tuple[float, float]) -> dict[str, float]:
        return {
            "speed_gain": gains[0],
            "heading_gain": gains[1],
            "ideal_mean_cross_track": 0.5,
            "mean_cross_track": cross_track,
            "mean_progress_speed": 0.98,
            "mean_progress_speed_bias": -0.02,
        }

    trimmed = (0.05, 0.05)
    tracks = {
        "k=0": {"line": {"s0": metrics(0.6, (0.0, 0.0)), "s1": metrics(0.9, (0.0, 0.0))}},
        "k=0.05,k_h=0.05": {
            "line": {f"s{k}": metrics(x, trimmed) for k, x in enumerate((0.7, 0.8, 1.0))}
        },
    }
    rows = improved_track_rows({"tracks": tracks})
    assert "| 0 | 0 | line | 0.50 [0.50, 0.50] | +0.25 [+0.10, +0.40] | -2.0 [-2.0, -2.0] % |" in (
        rows
    )
    assert "| 0.05 | 0.05 | line | 0.50 [0.50, 0.50] | +0.30 [+0.20, +0.50] |" in rows[-1]
