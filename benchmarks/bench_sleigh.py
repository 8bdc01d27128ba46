"""Rollouts of the Chaplygin sleigh with a policy network in the loop (foundation issue).

Rolls out 10 sleigh trajectories of 100 s (1000 control steps of 0.1 s, 10 RK4 substeps
each) together in one batched vector environment, with an MLP of the paper's size
(4 inputs, 5 hidden layers of 40 with ReLU, 1 output) choosing every action. The paper
reports 6.1 s for a batch of 10 sleigh trajectories; kutta's bar is 0.3 s.

Also times the trainer's rollout of the same 10 trajectories with the paper's actor and
epsilon-greedy exploration (:func:`kutta.agents.rollout.rollout`, one compiled loop over
steps and episodes), median of the repeats after a warm-up.

Run: ./dev bench   (or .venv/bin/python benchmarks/bench_sleigh.py)
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe
from kutta.agents.exploration import ExplorationSettings
from kutta.agents.networks import Actor
from kutta.agents.rollout import EpisodeSpec
from kutta.agents.rollout import rollout as trainer_rollout
from kutta.envs import SleighVectorEnv
from kutta.envs.spec import EnvironmentSpec

TRAJECTORIES = 10
REPEATS = 5
PAPER_SECONDS = 6.1
BAR_SECONDS = 0.3


def paper_sized_policy() -> torch.nn.Sequential:
    """4 -> 5 x 40 ReLU -> 1, ending in tanh (the attenuation a -> tanh(a / tau_m))."""
    layers: list[torch.nn.Module] = []
    width = 4
    for _ in range(5):
        layers += [torch.nn.Linear(width, 40), torch.nn.ReLU()]
        width = 40
    layers += [torch.nn.Linear(40, 1), torch.nn.Tanh()]
    return torch.nn.Sequential(*layers)


def rollout(env: SleighVectorEnv, policy: torch.nn.Sequential, seed: int) -> float:
    """One batched rollout of the whole episodes; returns the wall time [s]."""
    started = time.perf_counter()
    observation, _ = env.reset(seed=seed)
    with torch.inference_mode():
        for _ in range(env.config.episode_steps):
            action = policy(torch.from_numpy(observation)).numpy()
            observation, *_ = env.step(action)
    return time.perf_counter() - started


def compiled_rollout(seed: int) -> float:
    """10 trajectories through the trainer's rollout (the compiled loop); wall time [s]."""
    actor = Actor()
    actor.initialise(np.random.default_rng(seed))
    weights = actor.numpy_state()
    episodes = [
        EpisodeSpec(seed=seed + i, u_target=1.0, exploration=ExplorationSettings())
        for i in range(TRAJECTORIES)
    ]
    environment = EnvironmentSpec.sleigh("low-speed")
    started = time.perf_counter()
    trainer_rollout(weights, environment, episodes)
    return time.perf_counter() - started


def main() -> None:
    torch.set_num_threads(1)
    torch.manual_seed(0)
    policy = paper_sized_policy()
    env = SleighVectorEnv(TRAJECTORIES, params="low-speed", u_target_range=(0.2, 3.0))
    rollout(env, policy, seed=0)  # warm-up: numba's cached kernel, torch's first calls
    times = [rollout(env, policy, seed=k) for k in range(REPEATS)]
    median = statistics.median(times)
    print(f"machine: {describe()}")
    print(f"{TRAJECTORIES} sleigh trajectories x 1000 steps, policy 5x40 in the loop, batched")
    print(f"  median of {REPEATS}: {median:.3f} s (min {min(times):.3f}, max {max(times):.3f})")
    print(
        f"  paper: {PAPER_SECONDS} s; bar: {BAR_SECONDS} s; "
        f"{'meets' if median <= BAR_SECONDS else 'MISSES'} the bar"
    )
    print(f"  per batched step: {1e6 * median / 1000:.1f} us")
    compiled_rollout(0)  # warm-up: numba's cache
    compiled = [compiled_rollout(100 * (k + 1)) for k in range(REPEATS)]
    print("the trainer's rollout (actor + epsilon-greedy exploration, one compiled loop)")
    print(
        f"  median of {REPEATS}: {statistics.median(compiled):.4f} s "
        f"(min {min(compiled):.4f}, max {max(compiled):.4f})"
    )


if __name__ == "__main__":
    main()
