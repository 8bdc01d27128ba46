"""Speed of the SB3 baselines: the raw VecEnv, and TD3 / SAC training, against stock SB3.

Prints, on this machine:

* environment steps/s of :class:`kutta.baselines.vec_env.KuttaVecEnv` on the low-speed
  sleigh at n = 1, 8, 32 bodies (random actions; no learner);
* training steps/s (environment steps per wall second, updates included) of stock SB3
  TD3 on the single ``kutta/Sleigh-v0`` (SB3's defaults: 400-300 networks, one gradient
  step per step, torch's default threads): the reference of about 65 steps/s;
* training steps/s of TD3 and SAC on the ``KuttaVecEnv`` (the paper's 5 x 40 networks, one
  torch thread) at several (n_envs, train_freq, gradient_steps), with the updates per
  transition ``gradient_steps / (n_envs train_freq)``, and with SB3's default network sizes
  at one body and one update per step.

Each training measurement starts after SB3's warm-up (``learning_starts``) and times
``--steps`` environment steps. Run: ``.venv/bin/python benchmarks/bench_baselines.py``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe
from kutta.baselines.config import PAPER_NET_ARCH, BaselineConfig
from kutta.baselines.training import build_model, environment_spec
from kutta.baselines.vec_env import KuttaVecEnv

#: (n_envs, train_freq, gradient_steps) of the training measurements.
SETTINGS = ((1, 1, 1), (8, 1, 8), (8, 1, 2), (8, 1, 1), (32, 1, 4), (32, 1, 1))
#: SB3's default warm-up (random actions, no updates) before the timed steps.
WARM_UP = 100


def env_speed(bodies: int, steps: int) -> float:
    """Environment steps/s of the raw VecEnv with ``bodies`` sleighs."""
    venv = KuttaVecEnv(environment_spec(BaselineConfig()), bodies)
    venv.seed(0)
    venv.reset()
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, size=(steps, bodies, 1)).astype(np.float32)
    venv.step(actions[0])  # compilation
    started = time.perf_counter()
    for action in actions:
        venv.step(action)
    return steps * bodies / (time.perf_counter() - started)


def _timed_learn(model: object, steps: int) -> float:
    model.learn(total_timesteps=WARM_UP)  # type: ignore[attr-defined]
    started = time.perf_counter()
    model.learn(total_timesteps=steps, reset_num_timesteps=False)  # type: ignore[attr-defined]
    return steps / (time.perf_counter() - started)


def stock_speed(steps: int) -> float:
    """Training steps/s of SB3's default TD3 on the single kutta/Sleigh-v0."""
    from stable_baselines3 import TD3

    env = gym.make("kutta/Sleigh-v0", params="low-speed", u_target_range=(0.2, 3.0))
    return _timed_learn(TD3("MlpPolicy", env, seed=0, verbose=0, device="cpu"), steps)


def baseline_speed(
    algorithm: str,
    setting: tuple[int, int, int],
    steps: int,
    net_arch: tuple[int, ...] = PAPER_NET_ARCH,
) -> float:
    """Training steps/s of ``algorithm`` on the KuttaVecEnv at ``setting``."""
    bodies, frequency, gradient = setting
    config = BaselineConfig(
        algorithm=algorithm,
        n_envs=bodies,
        train_freq=frequency,
        gradient_steps=gradient,
        net_arch=net_arch,
    )
    venv = KuttaVecEnv(environment_spec(config), bodies)
    return _timed_learn(build_model(config, venv), steps)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=4000, help="timed training steps")
    parser.add_argument("--env-steps", type=int, default=2000, help="raw VecEnv steps per n")
    parser.add_argument("--skip-stock", action="store_true", help="skip the stock SB3 run")
    args = parser.parse_args()
    print(describe())
    print("raw KuttaVecEnv (low-speed sleigh), environment steps/s:")
    for bodies in (1, 8, 32):
        print(f"  n = {bodies:2d}: {env_speed(bodies, args.env_steps):10.0f}")
    if not args.skip_stock:
        threads = torch.get_num_threads()
        speed = stock_speed(min(args.steps, 2000))
        print(f"stock SB3 TD3 on kutta/Sleigh-v0 ({threads} torch threads): {speed:.0f} steps/s")
    torch.set_num_threads(1)
    print("SB3 on KuttaVecEnv, 5 x 40 networks, 1 torch thread: training steps/s")
    print("  algorithm  n_envs  train_freq  gradient_steps  updates/transition  steps/s")
    for algorithm in ("td3", "sac"):
        for setting in SETTINGS:
            speed = baseline_speed(algorithm, setting, args.steps)
            ratio = setting[2] / (setting[0] * setting[1])
            print(
                f"  {algorithm:9s}  {setting[0]:6d}  {setting[1]:10d}  {setting[2]:14d}  "
                f"{ratio:18.3f}  {speed:7.0f}"
            )
    for algorithm, default in (("td3", (400, 300)), ("sac", (256, 256))):
        speed = baseline_speed(algorithm, (1, 1, 1), args.steps, default)
        print(f"  {algorithm} with SB3's default {list(default)} networks, (1, 1, 1): {speed:.0f}")


if __name__ == "__main__":
    main()
