"""The rollout layer: episodes in, trajectories out, on any executor.

Episodes are cut into chunks whose size does not depend on the executor or its worker
count (10 sleigh episodes run as one batched vector environment; one swimmer episode
per chunk), so the same episode specifications give the same trajectories, bit for
bit, in-process, on a process pool of any size, or on Ray.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from kutta.agents.networks import StateDict
from kutta.agents.rollout import EnvironmentSpec, EpisodeSpec, Trajectory, rollout
from kutta.parallel.executors import Executor, InProcessExecutor

#: Sleigh episodes per chunk: one batched vector environment of this many sleighs.
SLEIGH_CHUNK = 10


@dataclass(frozen=True)
class RolloutJob:
    """One chunk of episodes for one worker (picklable)."""

    actor: StateDict
    environment: EnvironmentSpec
    episodes: tuple[EpisodeSpec, ...]


def run_job(job: RolloutJob) -> list[Trajectory]:
    """Run one chunk (the function workers execute)."""
    return rollout(job.actor, job.environment, job.episodes)


def chunk_size(environment: EnvironmentSpec) -> int:
    """Episodes per chunk for this environment."""
    return SLEIGH_CHUNK if environment.backend == "sleigh" and environment.batched else 1


def rollout_episodes(
    actor: StateDict,
    environment: EnvironmentSpec,
    episodes: Sequence[EpisodeSpec],
    executor: Executor | None = None,
) -> list[Trajectory]:
    """Trajectories of ``episodes`` in their order, computed by ``executor``.

    Args:
        actor: the actor's weights (state dict of numpy arrays).
        environment: backend and environment settings.
        episodes: what to run; each carries its own seed and exploration.
        executor: in-process when omitted.
    """
    runner = executor or InProcessExecutor()
    size = chunk_size(environment)
    jobs = [
        RolloutJob(actor, environment, tuple(episodes[start : start + size]))
        for start in range(0, len(episodes), size)
    ]
    return [trajectory for chunk in runner.map(run_job, jobs) for trajectory in chunk]
