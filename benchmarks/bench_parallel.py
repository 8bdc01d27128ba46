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
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe
from kutta.agents.exploration import ExplorationSettings
from kutta.agents.networks import Actor
from kutta.agents.rollout import EpisodeSpec, rollout_episodes, warm_up
from kutta.envs.spec import EnvironmentSpec
from kutta.parallel import Executor, InProcessExecutor, ProcessPoolExecutor, make_executor

SPEED_UP_BAR = 1.7
RAY_OVERHEAD_BAR = 0.15


def _workload(
    trajectories: int, seconds: float
) -> tuple[dict[str, np.ndarray], EnvironmentSpec, list[EpisodeSpec]]:
    actor = Actor()
    actor.initialise(np.random.default_rng(0))
    environment = EnvironmentSpec.swimmer(episode_seconds=seconds)
    noise = ExplorationSettings("gaussian", deviation=0.2)
    episodes = [
        EpisodeSpec(seed=i, u_target=0.5 + 0.25 * i, exploration=noise) for i in range(trajectories)
    ]
    return actor.numpy_state(), environment, episodes


def _timed(executor: Executor, workload: tuple) -> tuple[float, list]:  # type: ignore[type-arg]
    started = time.perf_counter()
    result = rollout_episodes(*workload, executor=executor)
    return time.perf_counter() - started, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trajectories", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=100.0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    workers = os.cpu_count() or 1
    workload = _workload(args.trajectories, args.seconds)
    warm = _workload(4 * workers, 1.0)
    print(f"machine: {describe()}")
    print(
        f"{args.trajectories} swimmer trajectories of {args.seconds:g} s, 100 panels, full "
        f"wake; median of {args.repeats} rounds, executors interleaved"
    )
    executors: dict[str, Executor] = {
        "in-process (default threads)": InProcessExecutor(),
        "1 worker (pool of 1)": ProcessPoolExecutor(1, warm_up=warm_up),
        f"{workers} workers (process pool)": ProcessPoolExecutor(workers, warm_up=warm_up),
    }
    try:
        executors[f"{workers} workers (Ray, local)"] = make_executor(
            "ray", workers=workers, warm_up=warm_up
        )
    except Exception as error:  # Ray is optional
        print(f"  ray: not run ({error})")
    started = time.perf_counter()
    for executor in executors.values():
        _timed(executor, warm)
    print(f"  start-up and warm-up of all executors: {time.perf_counter() - started:.1f} s")
    times: dict[str, list[float]] = {name: [] for name in executors}
    reference = rollout_episodes(*workload)
    identical = dict.fromkeys(executors, True)
    for _ in range(args.repeats):
        for name, executor in executors.items():
            seconds, result = _timed(executor, workload)
            times[name].append(seconds)
            identical[name] &= all(
                np.array_equal(a.observations, b.observations)
                for a, b in zip(reference, result, strict=True)
            )
    for executor in executors.values():
        executor.close()
    median = {name: statistics.median(values) for name, values in times.items()}
    for name, value in median.items():
        spread = ", ".join(f"{v:.2f}" for v in times[name])
        print(f"  {name:34s} {value:6.2f} s  ({spread}); bit-identical: {identical[name]}")
    one, many = median["1 worker (pool of 1)"], median[f"{workers} workers (process pool)"]
    speed_up = one / many
    print(
        f"  speed-up, {workers} workers over 1: {speed_up:.2f}x (bar {SPEED_UP_BAR}x: "
        f"{'meets' if speed_up >= SPEED_UP_BAR else 'MISSES'}); over in-process "
        f"{median['in-process (default threads)'] / many:.2f}x"
    )
    ray_name = f"{workers} workers (Ray, local)"
    if ray_name in median:
        overhead = median[ray_name] / many - 1.0
        print(
            f"  Ray overhead against the pool: {100 * overhead:+.1f} % (bar "
            f"{100 * RAY_OVERHEAD_BAR:.0f} %: "
            f"{'meets' if overhead <= RAY_OVERHEAD_BAR else 'MISSES'})"
        )


if __name__ == "__main__":
    main()
