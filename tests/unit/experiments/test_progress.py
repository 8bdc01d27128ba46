"""Stage progress and wall time: counted from the runs' files, kept across invocations."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from kutta.experiments.progress import StageClock, TrainingProgress, finished_iterations


def test_finished_iterations_counts_metric_rows(tmp_path: Path) -> None:
    assert finished_iterations(tmp_path) == 0  # no metrics.csv yet
    (tmp_path / "metrics.csv").write_text("iteration,reward\n")
    assert finished_iterations(tmp_path) == 0
    (tmp_path / "metrics.csv").write_text("iteration,reward\n0,1.0\n1,2.0\n")
    assert finished_iterations(tmp_path) == 2


def _logged_runs(tmp_path: Path, runs: list[tuple[str, int, int]]) -> list[tuple[Path, int]]:
    """Run folders ``name`` whose ``metrics.csv`` holds ``rows`` rows, each with its total."""
    made = []
    for name, rows, total in runs:
        run = tmp_path / name
        run.mkdir()
        (run / "metrics.csv").write_text("iteration\n" + "".join(f"{i}\n" for i in range(rows)))
        made.append((run, total))
    return made


def test_training_progress_sums_runs_capped_at_their_totals(tmp_path: Path) -> None:
    runs = _logged_runs(tmp_path, [("a", 3, 5), ("b", 9, 4)])
    with TrainingProgress("stage", runs, enabled=True) as progress:
        assert progress._bar is not None
        assert progress._bar.total == 9
        assert progress._bar.n == 3 + 4
    with TrainingProgress("stage", runs, enabled=False) as quiet:
        assert quiet._bar is None


def test_training_progress_weighs_each_run_by_its_cost_per_iteration(tmp_path: Path) -> None:
    runs = _logged_runs(tmp_path, [("cheap", 50, 100), ("costly", 1, 10)])
    # 100 cheap iterations of 0.2 s and 10 costly ones of 3 s: 20 s and 30 s of work.
    with TrainingProgress("stage", runs, enabled=True, costs=[0.2, 3.0]) as progress:
        assert progress._bar is not None
        assert progress._bar.total == pytest.approx(50.0)
        assert progress._bar.n == pytest.approx(50 * 0.2 + 1 * 3.0)
        assert "51/110 iterations" in str(progress._bar)
    with pytest.raises(ValueError, match="2 positive numbers"):
        TrainingProgress("stage", runs, enabled=True, costs=[1.0])
    with pytest.raises(ValueError, match="2 positive numbers"):
        TrainingProgress("stage", runs, enabled=True, costs=[1.0, 0.0])


def test_stage_clock_adds_the_time_of_earlier_invocations(tmp_path: Path) -> None:
    path = tmp_path / "stage" / "wall.json"
    with StageClock(path) as first:
        time.sleep(0.05)
    assert json.loads(path.read_text())["seconds"] >= 0.05
    earlier = first.seconds
    with StageClock(path) as second:  # a resumed stage: the clock goes on from there
        time.sleep(0.05)
    assert second.seconds >= earlier + 0.05
    assert json.loads(path.read_text())["seconds"] >= earlier + 0.05
