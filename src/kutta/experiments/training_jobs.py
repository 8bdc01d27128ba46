"""Training runs as picklable jobs, so independent runs share the executor's workers."""

from __future__ import annotations

import csv
import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kutta.agents.config import TrainConfig
from kutta.errors import ParameterError
from kutta.parallel.executors import Executor


@dataclass(frozen=True)
class TrainJob:
    """One ``kutta train STAGE --out RUN_DIR`` run.

    Attributes:
        config: the run's resolved configuration (its stage is ``config.stage``).
        run_dir: the run directory; a finished run there is reused, a killed one resumed.
    """

    config: TrainConfig
    run_dir: str


def run_train_job(job: TrainJob) -> dict[str, Any]:
    """Run (or resume, or reuse) one training run; return where it ended."""
    from kutta.agents.trainer import train

    run_dir = Path(job.run_dir)
    final = run_dir / "checkpoints" / "final"
    if final.is_dir():
        return {"run_dir": str(run_dir), "reused": True}
    config = dataclasses.replace(job.config, progress_bar=False)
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
    """(iterations, values) of one ``metrics.csv`` column, rows where it is filled.

    Raises:
        ParameterError: if the run has no ``metrics.csv`` or it has no such column.
    """
    path = Path(run_dir) / "metrics.csv"
    if not path.is_file():
        raise ParameterError(f"{path} does not exist")
    with path.open(encoding="utf-8") as handle:
        reader = csv.DictReader(handle)
        if column not in (reader.fieldnames or ()):
            raise ParameterError(f"{path} has no column {column!r}")
        rows = [row for row in reader if row.get(column)]
    return (
        np.array([int(r["iteration"]) for r in rows]),
        np.array([float(r[column]) for r in rows]),
    )
