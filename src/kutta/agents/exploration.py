"""Exploratory policies beta(s) of the paper's DPG, in the actor's output units.

Both act on the actor's raw output ``a`` (before the attenuation
``tau = tau_m tanh(a / tau_m)``), so the attenuation also bounds the explored torques
(deviations 24):

* ``"epsilon-greedy"`` (the sleigh): with probability epsilon the action is replaced by a
  draw from N(0, deviation^2), deviation sigma = 3; otherwise ``mu(s)``.
* ``"gaussian"`` (the swimmer): N(0, deviation^2) noise added to every action, deviation
  0.2. Near zero torque the raw output and the torque agree (``tanh x ~ x``), so 0.2 is
  also 0.2 torque units there; in the env's [-1, 1] units it would be 0.8 torque units.
* ``"none"``: the deterministic policy.

Every episode draws its noise up front from its own generator, seeded from its episode
specification: the draws do not depend on how episodes are batched.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kutta import checks
from kutta.errors import ParameterError

#: Names of the exploration strategies.
EXPLORATION_KINDS = ("epsilon-greedy", "gaussian", "none")


@dataclass(frozen=True)
class ExplorationSettings:
    """Which exploration and its parameters.

    Attributes:
        kind: one of :data:`EXPLORATION_KINDS`.
        epsilon: probability of a random action (epsilon-greedy only), in [0, 1].
        deviation: standard deviation of the random action or the added noise, in
            actor-output units (~ torque units near zero).
    """

    kind: str = "epsilon-greedy"
    epsilon: float = 0.2
    deviation: float = 3.0

    def __post_init__(self) -> None:
        if self.kind not in EXPLORATION_KINDS:
            raise ParameterError(
                f"exploration.kind must be one of {', '.join(EXPLORATION_KINDS)}, got {self.kind!r}"
            )
        epsilon = checks.non_negative("exploration.epsilon", self.epsilon)
        if epsilon > 1.0:
            raise ParameterError(f"exploration.epsilon must lie in [0, 1], got {epsilon!r}")
        object.__setattr__(self, "epsilon", epsilon)
        object.__setattr__(
            self, "deviation", checks.non_negative("exploration.deviation", self.deviation)
        )


@dataclass(frozen=True)
class EpisodeNoise:
    """Pre-drawn noise of one episode of T steps.

    The exploratory raw action at step t is ``replacement[t]`` if ``replace[t]``, else
    ``mu(s_t) + additive[t]`` (see :func:`explore`).

    Attributes:
        replace: (T,) bool, the epsilon-greedy coin.
        replacement: (T,) float64 random actions [actor-output units].
        additive: (T,) float64 noise added to the greedy action [actor-output units].
    """

    replace: np.ndarray
    replacement: np.ndarray
    additive: np.ndarray


def draw_noise(settings: ExplorationSettings, seed: int, steps: int) -> EpisodeNoise:
    """The noise of one episode of ``steps`` steps, from a generator seeded with ``seed``."""
    rng = np.random.default_rng(seed)
    coins = rng.random(steps)
    draws = rng.normal(0.0, 1.0, steps) * settings.deviation
    zeros = np.zeros(steps)
    if settings.kind == "epsilon-greedy":
        return EpisodeNoise(coins < settings.epsilon, draws, zeros)
    if settings.kind == "gaussian":
        return EpisodeNoise(np.zeros(steps, dtype=bool), zeros, draws)
    return EpisodeNoise(np.zeros(steps, dtype=bool), zeros, zeros.copy())


def explore(
    greedy: np.ndarray, replace: np.ndarray, replacement: np.ndarray, additive: np.ndarray
) -> np.ndarray:
    """Exploratory raw actions ``beta(s)`` of B episodes at one step.

    Args:
        greedy: (B,) float64 deterministic raw actions ``mu(s)``.
        replace, replacement, additive: (B,) this step's entries of each episode's
            :class:`EpisodeNoise`.

    Returns:
        (B,) float64 raw actions.
    """
    return np.where(replace, replacement, greedy + additive)
