"""Speed of the paper's DPG on the surrogate: updates, rollouts, the whole stage.

Prints (paper's figures from its Intel Xeon Gold 6148F, TensorFlow/Keras, beside):

* seconds per 1000 DPG updates at the paper's settings (1000 sampled transitions, critic
  and actor fits of 5 epochs in mini-batches of 32; deviations 25) -- paper: 966 s;
* the same, and one fit, in float32 (``dpg.precision = "float32"``, the paper's Keras type);
* the same fit done by torch autograd + torch.optim.Adam, for comparison;
* seconds for 10 sleigh trajectories of 100 s with the actor and the exploration in the
  loop, through the trainer's rollout (the compiled loop), median of the repeats -- paper:
  6.1 s;
* the projected time of the surrogate stage (3000 iterations of 10 trajectories and 10
  updates), and with ``--measure-iterations N`` the trainer's own time for N iterations;
* with ``--breakdown``, where one update's time goes (float32 and float64): sampling, the
  epoch orders, the targets of eqs. 15 and 16, the two fits, each the best of 5 rounds.

Run: ``.venv/bin/python benchmarks/bench_dpg.py [--updates 200] [--measure-iterations 30]
[--breakdown]``.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe
from kutta.agents.buffer import ReplayBuffer
from kutta.agents.config import load_config
from kutta.agents.dpg import DPGSettings, Learner, actor_targets, critic_targets, update
from kutta.agents.exploration import ExplorationSettings
from kutta.agents.fitting import AdamSettings, FittedNetwork, epoch_orders, fit
from kutta.agents.networks import Actor, Critic
from kutta.agents.rollout import EpisodeSpec, rollout
from kutta.agents.trainer import add_to_buffer, train
from kutta.envs.spec import EnvironmentSpec

PAPER_SECONDS_PER_1000_UPDATES = 16.1 * 60
PAPER_SECONDS_PER_10_TRAJECTORIES = 6.1


def _trajectories(actor: Actor, count: int, seed: int) -> list:  # type: ignore[type-arg]
    specs = [
        EpisodeSpec(seed=seed + i, u_target=1.0, exploration=ExplorationSettings())
        for i in range(count)
    ]
    return rollout(actor.numpy_state(), EnvironmentSpec.sleigh("low-speed"), specs)


def bench_rollouts(actor: Actor, repeats: int) -> float:
    """Median seconds of ``repeats`` (>= 5) calls of 10 trajectories, after a warm-up."""
    _trajectories(actor, 10, 0)  # warm-up (numba's cache)
    times = []
    for r in range(max(repeats, 5)):
        started = time.perf_counter()
        _trajectories(actor, 10, 100 * r)
        times.append(time.perf_counter() - started)
    return statistics.median(times)


def bench_updates(actor: Actor, critic: Critic, count: int, precision: str) -> float:
    """Seconds per 1000 updates in ``precision``, from copies of the networks."""
    buffer = _filled_buffer(actor)
    actor_copy, critic_copy = Actor(), Critic()
    actor_copy.load_numpy_state(actor.numpy_state())
    critic_copy.load_numpy_state(critic.numpy_state())
    learner = Learner.create(actor_copy, critic_copy, AdamSettings())
    rng = np.random.default_rng(0)
    settings = DPGSettings(precision=precision)
    update(learner, buffer, rng, settings, alpha=0.01)  # warm-up (numba compile)
    started = time.perf_counter()
    for _ in range(count):
        update(learner, buffer, rng, settings, alpha=0.01)
    return (time.perf_counter() - started) / count * 1000.0


def _filled_buffer(actor: Actor) -> ReplayBuffer:
    buffer = ReplayBuffer()
    for seed in range(0, 100, 10):  # 100 trajectories: 1e5 transitions
        add_to_buffer(buffer, _trajectories(actor, 10, seed))
    return buffer


def _best_of(function: Callable[[], object], repeats: int, rounds: int = 5) -> float:
    """Seconds per call: the best of ``rounds`` rounds of ``repeats`` calls, after one call."""
    function()
    best = float("inf")
    for _ in range(rounds):
        started = time.perf_counter()
        for _ in range(repeats):
            function()
        best = min(best, (time.perf_counter() - started) / repeats)
    return best


def update_breakdown(
    actor: Actor, critic: Critic, precision: str, repeats: int
) -> dict[str, float]:
    """Milliseconds of the pieces of one update (paper settings), after 50 warm-up updates.

    The pieces are timed apart, each on the same sample, so they add up to about the whole.
    """
    buffer = _filled_buffer(actor)
    net_actor, net_critic = Actor(), Critic()
    net_actor.load_numpy_state(actor.numpy_state())
    net_critic.load_numpy_state(critic.numpy_state())
    learner = Learner.create(net_actor, net_critic, AdamSettings())
    rng = np.random.default_rng(0)
    settings = DPGSettings(precision=precision)
    for _ in range(50):  # moments and weights as in training, not fresh
        update(learner, buffer, rng, settings, alpha=0.01)
    batch = buffer.batch(buffer.sample_indices(rng, settings.sample_size))
    order = epoch_orders(rng, len(batch["rewards"]), settings.epochs)
    q_target = critic_targets(net_actor, net_critic, batch, settings.gamma, precision)
    mu_target = actor_targets(
        net_actor, net_critic, batch["states"], 0.01, "autograd", 1e-5, precision
    )
    critic_inputs = np.concatenate([batch["states"], batch["actions"]], axis=1)
    pieces: dict[str, Callable[[], object]] = {
        "whole update": lambda: update(learner, buffer, rng, settings, alpha=0.01),
        "sample + batch": lambda: buffer.batch(buffer.sample_indices(rng, 1000)),
        "epoch orders (2)": lambda: [epoch_orders(rng, 1000, 5) for _ in range(2)],
        "critic targets (eq. 15)": lambda: critic_targets(
            net_actor, net_critic, batch, settings.gamma, precision
        ),
        "actor targets (eq. 16)": lambda: actor_targets(
            net_actor, net_critic, batch["states"], 0.01, "autograd", 1e-5, precision
        ),
        "critic fit": lambda: fit(learner.critic, critic_inputs, q_target, order, 32, precision),
        "actor fit": lambda: fit(learner.actor, batch["states"], mu_target, order, 32, precision),
    }
    return {name: 1e3 * _best_of(piece, repeats) for name, piece in pieces.items()}


def bench_kernel_fit(critic: Critic, fits: int, precision: str) -> float:
    """Seconds per fit of the kernel (5 epochs x 32 mini-batches of 1000 samples)."""
    rng = np.random.default_rng(0)
    inputs, targets = rng.normal(size=(1000, 5)), rng.normal(size=(1000, 1))
    order = epoch_orders(rng, 1000, 5)
    copy = Critic()
    copy.load_numpy_state(critic.numpy_state())
    model = FittedNetwork(copy)
    fit(model, inputs, targets, order, 32, precision)
    started = time.perf_counter()
    for _ in range(fits):
        fit(model, inputs, targets, order, 32, precision)
    return (time.perf_counter() - started) / fits


def bench_torch_fit(critic: Critic, fits: int) -> float:
    """Seconds per fit (5 epochs x 32 mini-batches of 1000 samples) of torch autograd + Adam."""
    rng = np.random.default_rng(0)
    inputs, targets = rng.normal(size=(1000, 5)), rng.normal(size=(1000, 1))
    order = epoch_orders(rng, 1000, 5)
    optimiser = torch.optim.Adam(critic.parameters(), lr=1e-3, eps=1e-7, fused=True)
    x, y = torch.from_numpy(inputs), torch.from_numpy(targets)
    started = time.perf_counter()
    for _ in range(fits):
        for epoch in range(5):
            for start in range(0, 1000, 32):
                index = torch.from_numpy(order[epoch, start : start + 32])
                optimiser.zero_grad()
                torch.nn.functional.mse_loss(critic(x[index]), y[index]).backward()
                optimiser.step()
    return (time.perf_counter() - started) / fits


def measure_stage(iterations: int) -> float:
    """Seconds per iteration of the real trainer at the paper's settings."""
    out = tempfile.mkdtemp(prefix="kutta-bench-")
    try:
        config = load_config(
            "surrogate-dpg",
            None,
            [
                f"iterations={iterations}",
                "tensorboard=false",
                "progress_bar=false",
                "evaluate_every=10",
                f"checkpoint_every={max(1, iterations // 2)}",
            ],
        )
        started = time.perf_counter()
        train(config, out)
        return (time.perf_counter() - started) / iterations
    finally:
        shutil.rmtree(out, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=int, default=200, help="DPG updates to time")
    parser.add_argument("--rollouts", type=int, default=10, help="batches of 10 to time (>= 5)")
    parser.add_argument(
        "--measure-iterations",
        type=int,
        default=0,
        help="also time this many real trainer iterations",
    )
    parser.add_argument(
        "--breakdown", action="store_true", help="also time the pieces of one update"
    )
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(describe())
    rng = np.random.default_rng(0)
    actor, critic = Actor(), Critic()
    actor.initialise(rng)
    critic.initialise(rng)
    if args.breakdown:
        for precision in ("float32", "float64"):
            for name, ms in update_breakdown(actor, critic, precision, 50).items():
                print(f"{precision} {name + ':':30s} {ms:7.3f} ms")
    rollout_seconds = bench_rollouts(actor, args.rollouts)
    update_seconds = bench_updates(actor, critic, args.updates, "float64")
    update_seconds_32 = bench_updates(actor, critic, args.updates, "float32")
    kernel_fit = bench_kernel_fit(critic, 20, "float64")
    kernel_fit_32 = bench_kernel_fit(critic, 20, "float32")
    torch_fit = bench_torch_fit(critic, 10)
    per_iteration = rollout_seconds + 10 * update_seconds / 1000.0
    print(
        f"1000 DPG updates (paper settings):   {update_seconds:8.1f} s   "
        f"(paper {PAPER_SECONDS_PER_1000_UPDATES:.0f} s; bar 60 s)"
    )
    print(f"1000 DPG updates, float32:           {update_seconds_32:8.1f} s")
    print(
        f"one fit, numba kernel / torch Adam:  {kernel_fit * 1e3:8.1f} ms / "
        f"{torch_fit * 1e3:.1f} ms "
        f"({kernel_fit / 160 * 1e6:.0f} / {torch_fit / 160 * 1e6:.0f} us per Adam step)"
    )
    print(
        f"one fit, numba kernel, float32:      {kernel_fit_32 * 1e3:8.1f} ms "
        f"({kernel_fit_32 / 160 * 1e6:.0f} us per Adam step)"
    )
    print(
        f"10 sleigh trajectories of 100 s:     {rollout_seconds:8.3f} s   "
        f"(median of {max(args.rollouts, 5)}) "
        f"(paper {PAPER_SECONDS_PER_10_TRAJECTORIES} s; bar 0.3 s)"
    )
    print(
        f"surrogate stage, projected:          {3000 * per_iteration / 60:8.1f} min "
        "(3000 iterations; bar 30 min)"
    )
    if args.measure_iterations:
        measured = measure_stage(args.measure_iterations)
        print(
            f"trainer, measured per iteration:     {measured:8.3f} s over "
            f"{args.measure_iterations} -> {3000 * measured / 60:.1f} min for 3000"
        )


if __name__ == "__main__":
    main()
