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
from kutta.fileio import read_json_object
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
    """Run (or resume, or reuse) one training run; return where it ended.

    The summary comes from the run's final checkpoint whether the run finished now or
    earlier: iterations, best reward and its iteration, and ``seconds``, the run's wall
    time summed over every invocation that worked on it.
    """
    from kutta.agents.trainer import train

    run_dir = Path(job.run_dir)
    final = run_dir / "checkpoints" / "final"
    reused = final.is_dir()
    if not reused:
        config = dataclasses.replace(job.config, progress_bar=False)
        train(config, run_dir, resume=(run_dir / "config.toml").is_file())
    state = read_json_object(final / "state.json", "final checkpoint state")
    return {
        "run_dir": str(run_dir),
        "reused": reused,
        "iterations": int(state["iteration"]),
        "best_reward": state.get("best_reward"),
        "best_iteration": state.get("best_iteration"),
        "seconds": state.get("elapsed_seconds"),
    }


#: Rough seconds per unit of work of a training run on one core, measured in the
#: paper-budget reproduction of 2026-12-17 (two runs side by side): one DPG update, one
#: simulated second of a sleigh episode and of a swimmer episode through its environment.
#: They only order the runs (longest first); nothing depends on their accuracy.
COST_PER_UPDATE = 0.012
COST_PER_SLEIGH_SECOND = 3e-5
COST_PER_SWIMMER_SECOND = 0.013

#: A swimmer run from a random actor simulates about twice as slowly (direct RL took 450-610 s
#: against 340-370 s for fine-tuning): the untrained policy barely moves the body, so its
#: wake stays near it, where every vortex is summed directly instead of by the far expansion.
RANDOM_INIT_SWIMMER_FACTOR = 2.0


def estimated_seconds(config: TrainConfig) -> float:
    """A rough wall time [s] of the run ``config`` on one core, to schedule longest first:
    its exploratory episodes, updates, evaluations and selection episodes."""
    from kutta.agents.trainer import selection_episodes  # the trainer imports torch

    simulated = COST_PER_SLEIGH_SECOND
    if config.environment.backend == "swimmer":
        simulated = COST_PER_SWIMMER_SECOND
        if config.init.actor == "random":
            simulated *= RANDOM_INIT_SWIMMER_FACTOR
    episodes = float(config.trajectories_per_iteration)
    if config.evaluate_every:
        episodes += len(config.evaluation_targets) / config.evaluate_every
    if config.selection.kind == "evaluation":
        chosen_on = selection_episodes(config.selection, config.environment.episode_seconds)
        episodes += len(chosen_on) / config.selection.every
    per_iteration = (
        episodes * config.environment.episode_seconds * simulated
        + config.updates_per_iteration * COST_PER_UPDATE
    )
    return config.iterations * per_iteration


def run_all(
    jobs: list[TrainJob],
    executor: Executor,
    after: list[list[int]] | None = None,
) -> list[dict[str, Any]]:
    """Run the jobs side by side on ``executor``, longest chain first (each run is
    in-process).

    ``after[i]`` lists the jobs whose results job i needs (e.g. the checkpoint it starts
    from); it starts only once they have finished. Of the jobs that may start, the one with
    the longest estimated chain of work (:func:`chain_seconds`) goes first, so a surrogate
    run whose fine-tuning waits for it starts before one that nothing waits for.
    """
    cost = chain_seconds([estimated_seconds(job.config) for job in jobs], after)
    return executor.map_scheduled(run_train_job, jobs, after=after, cost=cost)


def chain_seconds(own: list[float], after: list[list[int]] | None) -> list[float]:
    """Each job's own cost plus the longest chain of the jobs that wait for it (its
    "upward rank"): ``own[i] + max(chain[j] for j with i in after[j])``."""
    waiting: list[list[int]] = [[] for _ in own]
    for j, needs in enumerate(after or []):
        for i in needs:
            waiting[i].append(j)
    chain: dict[int, float] = {}

    def rank(i: int, depth: int = 0) -> float:
        if depth > len(own):
            raise ParameterError("the jobs' dependencies form a cycle")
        if i not in chain:
            chain[i] = own[i] + max((rank(j, depth + 1) for j in waiting[i]), default=0.0)
        return chain[i]

    return [rank(i) for i in range(len(own))]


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
        known = list(reader.fieldnames or ())
        if column not in known:
            raise ParameterError(
                f"{path} has no column {column!r}; its columns: {', '.join(known) or 'none'}"
            )
        rows = [row for row in reader if row.get(column)]
    return (
        np.array([int(r["iteration"]) for r in rows]),
        np.array([float(r[column]) for r in rows]),
    )
