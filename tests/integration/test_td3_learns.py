"""stable-baselines3's TD3 learns on kutta/Sleigh-v0: its return beats the untrained policy's."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from stable_baselines3 import TD3

from kutta.envs import SleighEnv

#: Short episodes (20 s) keep the test under a minute on two cores.
EPISODE_SECONDS = 20.0
TRAINING_STEPS = 6000
#: Improvement of the mean episode return that counts as learning. Measured with these
#: seeds: about -2560 before training, -420 after; half the gain is required.
REQUIRED_IMPROVEMENT = 1000.0


def _mean_return(model: TD3, seeds: list[int]) -> float:
    env = SleighEnv(params="high-speed", episode_seconds=EPISODE_SECONDS)
    returns = []
    for seed in seeds:
        observation, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(observation, deterministic=True)
            observation, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    return float(np.mean(returns))


@pytest.mark.slow
def test_td3_improves_the_return() -> None:
    torch.set_num_threads(1)  # tiny networks: threads only add overhead
    torch.manual_seed(0)
    env = SleighEnv(params="high-speed", episode_seconds=EPISODE_SECONDS)
    model = TD3(
        "MlpPolicy",
        env,
        seed=0,
        learning_starts=1000,
        verbose=0,
        policy_kwargs={"net_arch": [64, 64]},
    )
    before = _mean_return(model, [100, 101])
    model.learn(total_timesteps=TRAINING_STEPS)
    after = _mean_return(model, [100, 101])
    print(f"TD3 mean return: before {before:.1f}, after {after:.1f}")
    assert after > before + REQUIRED_IMPROVEMENT, (before, after)
