"""Fuzz of both environments: random options, starting states and actions.

Every episode must run to its time limit with finite observations and rewards and no
exception; the swimmer's step halvings (a solver step whose body-fluid iteration did not
converge, retried as two halves) are counted and printed. The fast versions run in
``./dev test``; the full ones (10^3 swimmer episodes, 10^4 sleigh episodes) in
``./dev test-slow``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import pytest

import kutta  # noqa: F401 - registers the environments

#: Swimmer resolutions and foils the fuzz draws from.
SWIMMER_SETTINGS = (("naca0018", 200), ("naca0018", 100), ("joukowski", 200), ("naca0018", 60))


@dataclass
class FuzzReport:
    episodes: int = 0
    steps: int = 0
    non_finite: int = 0
    halvings: int = 0


def _start(rng: np.random.Generator) -> list[float]:
    """A starting state (u, omega, x, y, theta): moving or spinning, anywhere, any heading."""
    return [
        float(rng.uniform(-0.5, 3.0)),
        float(rng.uniform(-4.0, 4.0)),
        float(rng.uniform(-20.0, 20.0)),
        float(rng.uniform(-20.0, 20.0)),
        float(rng.uniform(-math.pi, math.pi)),
    ]


def _actions(rng: np.random.Generator, steps: int) -> np.ndarray:
    """(steps,) actions: a stroke-like sinusoid, a random walk or white noise, past the box."""
    kind = rng.integers(3)
    t = np.arange(steps) * 0.1
    if kind == 0:
        return rng.uniform(0.2, 1.2) * np.sin(rng.uniform(0.5, 3.0) * t + rng.uniform(0, 6.3))
    if kind == 1:
        return np.clip(np.cumsum(rng.normal(0.0, 0.3, steps)), -1.3, 1.3)
    return rng.uniform(-1.3, 1.3, steps)


def fuzz_swimmer(episodes: int, seconds: float, seed: int) -> FuzzReport:
    rng = np.random.default_rng(seed)
    report = FuzzReport()
    envs = {
        setting: gym.make(
            "kutta/Swimmer-v0", foil=setting[0], panels=setting[1], episode_seconds=seconds
        )
        for setting in SWIMMER_SETTINGS
    }
    for episode in range(episodes):
        env = envs[SWIMMER_SETTINGS[episode % len(SWIMMER_SETTINGS)]]
        options = {"initial_state": _start(rng), "u_target": float(rng.uniform(0.0, 3.0))}
        observation, _ = env.reset(seed=int(rng.integers(2**31)), options=options)
        swimmer = env.unwrapped.backend.swimmers[0]  # type: ignore[attr-defined]
        retries_before = swimmer.retries
        truncated = False
        for action in _actions(rng, round(seconds / 0.1)):
            observation, reward, terminated, truncated, _ = env.step(np.array([action]))
            report.steps += 1
            if not (np.all(np.isfinite(observation)) and math.isfinite(float(reward))):
                report.non_finite += 1
            assert not terminated
        assert truncated
        report.halvings += swimmer.retries - retries_before
        report.episodes += 1
    return report


def fuzz_sleigh(episodes: int, seconds: float, seed: int, batch: int = 500) -> FuzzReport:
    rng = np.random.default_rng(seed)
    report = FuzzReport()
    for preset in ("low-speed", "high-speed"):
        envs = gym.make_vec(
            "kutta/Sleigh-v0",
            num_envs=batch,
            vectorization_mode="vector_entry_point",
            params=preset,
            episode_seconds=seconds,
        )
        for _ in range(episodes // (2 * batch)):
            starts = np.array([_start(rng) for _ in range(batch)])
            options = {"initial_state": starts, "u_target": rng.uniform(0.0, 3.0, batch)}
            envs.reset(seed=int(rng.integers(2**31)), options=options)
            actions = np.stack([_actions(rng, round(seconds / 0.1)) for _ in range(batch)], 1)
            for row in actions:
                observation, reward, _, _, _ = envs.step(row[:, None])
                report.steps += batch
                report.non_finite += int(np.sum(~np.isfinite(observation).all(axis=1)))
                report.non_finite += int(np.sum(~np.isfinite(reward)))
            report.episodes += batch
        envs.close()
    return report


def _check(report: FuzzReport, episodes: int, name: str) -> None:
    print(
        f"{name}: {report.episodes} episodes, {report.steps} steps, {report.non_finite} "
        f"non-finite, {report.halvings} step halvings"
    )
    assert report.episodes == episodes
    assert report.non_finite == 0


def test_swimmer_fuzz_short() -> None:
    _check(fuzz_swimmer(24, 2.0, seed=1), 24, "swimmer")


def test_sleigh_fuzz_short() -> None:
    _check(fuzz_sleigh(1000, 10.0, seed=2), 1000, "sleigh")


@pytest.mark.slow
def test_swimmer_fuzz_thousand_episodes() -> None:
    _check(fuzz_swimmer(1000, 5.0, seed=3), 1000, "swimmer")


@pytest.mark.slow
def test_sleigh_fuzz_ten_thousand_episodes() -> None:
    _check(fuzz_sleigh(10_000, 20.0, seed=4), 10_000, "sleigh")
