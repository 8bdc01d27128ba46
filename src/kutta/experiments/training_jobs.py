"""Training runs as picklable jobs, so independent runs share the executor's workers."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kutta.parallel.executors import Executor


@dataclass(frozen=True)
class TrainJob:
    """One ``kutta train STAGE --out RUN_DIR --set ...`` run.

    Attributes:
        stage: the trainer's stage name.
        run_dir: the run directory; a finished run there is reused, a killed one resumed.
        overrides: ``key=value`` settings on top of the stage's paper defaults.
    """

    stage: str
    run_dir: str
    overrides: tuple[str, ...]


def run_train_job(job: TrainJob) -> dict[str, Any]:
    """Run (or resume, or reuse) one training run; return where it ended."""
    from kutta.agents.config import load_config
    from kutta.agents.trainer import train

    run_dir = Path(job.run_dir)
    final = run_dir / "checkpoints" / "final"
    if final.is_dir():
        return {"run_dir": str(run_dir), "reused": True}
    config = load_config(job.stage, None, [*job.overrides, "progress_bar=false"])
    result = train(config, run_dir, resume=(run_dir / "config.toml").is_file())
    return {
        "run_dir": str(run_dir),
        "reused": False,
        "iterations": result.iterations,
        "best_reward": result.best_reward,
        "best_iteration": result.best_iteration,
    }


def run_all(jobs: list[TrainJob], executor: Executor) -> list[dict[str, Any]]:
    """Run the jobs side by side on ``executor`` (each run itself is in-process)."""
    return executor.map(run_train_job, jobs)


def read_metrics(run_dir: str | Path, column: str) -> tuple[np.ndarray, np.ndarray]:
    """(iterations, values) of one ``metrics.csv`` column, rows where it is filled."""
    with (Path(run_dir) / "metrics.csv").open(encoding="utf-8") as handle:
        rows = [row for row in csv.DictReader(handle) if row.get(column)]
    return (
        np.array([int(r["iteration"]) for r in rows]),
        np.array([float(r[column]) for r in rows]),
    )
