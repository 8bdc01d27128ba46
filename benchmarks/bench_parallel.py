"""Parallel swimmer rollouts: one worker against every local core, and Ray's overhead.

Runs 8 swimmer trajectories of 100 s (1000 control steps, 100 panels, full wake) with a
fixed actor through the rollout layer, on: one in-process worker; a local process pool
with one worker per core; and a local Ray cluster of the same size (when Ray is
installed). Pools are started and warmed up before timing; their start-up is reported
apart. Bars (parallel issue): speed-up >= 1.7x on 2 cores; Ray overhead <= 15 %.

Run: .venv/bin/python benchmarks/bench_parallel.py [--trajectories 8] [--seconds 100]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe
from kutta.agents.exploration import ExplorationSettings
from kutta.agents.networks import Actor
from kutta.agents.rollout import EnvironmentSpec, EpisodeSpec, rollout_episodes
from kutta.parallel import Executor, InProcessExecutor, ProcessPoolExecutor, make_executor

SPEED_UP_BAR = 1.7
RAY_OVERHEAD_BAR = 0.15


def _workload(trajectories: int, seconds: float) -> tuple[dict[str, np.ndarray], EnvironmentSpec,
                                                          list[EpisodeSpec]]:  # fmt: skip
    actor = Actor()
    actor.initialise(np.random.default_rng(0))
    environment = EnvironmentSpec("swimmer", {"episode_seconds": seconds})
    noise = ExplorationSettings("gaussian", deviation=0.2)
    episodes = [EpisodeSpec(seed=i, u_target=0.5 + 0.25 * i, exploration=noise)
                for i in range(trajectories)]  # fmt: skip
    return actor.numpy_state(), environment, episodes


def _timed(executor: Executor, workload: tuple) -> tuple[float, list]:  # type: ignore[type-arg]
    started = time.perf_counter()
    result = rollout_episodes(*workload, executor=executor)
    return time.perf_counter() - started, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trajectories", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=100.0)
    args = parser.parse_args()
    workers = os.cpu_count() or 1
    workload = _workload(args.trajectories, args.seconds)
    warm = _workload(workers, 1.0)
    print(f"machine: {describe()}")
    print(f"{args.trajectories} swimmer trajectories of {args.seconds:g} s, 100 panels, full wake")

    serial = InProcessExecutor()
    _timed(serial, warm)
    one, reference = _timed(serial, workload)
    print(f"  1 worker (in-process):   {one:7.2f} s")

    started = time.perf_counter()
    pool = ProcessPoolExecutor(workers)
    _timed(pool, warm)
    print(f"  pool start-up + warm-up: {time.perf_counter() - started:7.2f} s (not in the figures)")
    many, pooled = _timed(pool, workload)
    pool.close()
    speed_up = one / many
    same = all(
        np.array_equal(a.observations, b.observations)
        for a, b in zip(reference, pooled, strict=True)
    )
    print(f"  {workers} workers (process pool): {many:7.2f} s, speed-up {speed_up:.2f}x "
          f"(bar {SPEED_UP_BAR}x: {'meets' if speed_up >= SPEED_UP_BAR else 'MISSES'}); "
          f"bit-identical: {same}")  # fmt: skip

    try:
        ray_executor = make_executor("ray", workers=workers)
    except Exception as error:  # Ray is optional
        print(f"  ray: not run ({error})")
        return
    _timed(ray_executor, warm)
    on_ray, rayed = _timed(ray_executor, workload)
    ray_executor.close()
    overhead = on_ray / many - 1.0
    same = all(
        np.array_equal(a.observations, b.observations)
        for a, b in zip(reference, rayed, strict=True)
    )
    print(
        f"  {workers} workers (Ray, local):   {on_ray:7.2f} s, overhead vs pool "
        f"{100 * overhead:+.1f} % (bar {100 * RAY_OVERHEAD_BAR:.0f} %: "
        f"{'meets' if overhead <= RAY_OVERHEAD_BAR else 'MISSES'}); bit-identical: {same}"
    )


if __name__ == "__main__":
    main()
