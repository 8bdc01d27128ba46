"""Rollouts of an actor on the swimming task: episode specifications in, trajectories out.

The function :func:`rollout` is pure in the sense a process pool needs: it takes the
actor as a state dict of numpy arrays (not a live module), the environment as a
picklable :class:`~kutta.envs.spec.EnvironmentSpec`, and a list of :class:`EpisodeSpec`,
and returns one :class:`Trajectory` per spec, in order. Exploration noise comes from a
generator seeded from each spec (:func:`kutta.agents.exploration.draw_noise`), so a
trajectory does not depend on which other episodes run beside it.

Every episode runs through the one loop of :func:`rollout`: the episodes of a call step
together in one vector environment of the spec (for the sleigh, one batched kernel call
per step; for the swimmer, one body per call).

:func:`rollout_episodes` is the rollout layer everything else calls: it cuts the
episodes into chunks whose size does not depend on the executor or its worker count
(10 sleigh episodes as one batched vector environment; one swimmer episode per chunk),
so the same episode specifications give the same trajectories, bit for bit, in-process,
on a process pool of any size, or on Ray (:mod:`kutta.parallel`).

An episode may carry a :class:`HeadingSchedule` (the heading curriculum, beyond the paper):
theta_target then changes within the episode. The schedule is data in the specification,
so the trajectory still depends on the specification alone.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kutta.agents.exploration import ExplorationSettings, draw_noise, explore
from kutta.agents.networks import StateDict, flatten, numpy_forward, raw_to_env_action
from kutta.envs.spec import EnvironmentSpec
from kutta.errors import ParameterError
from kutta.parallel.executors import Executor, InProcessExecutor

#: Per-step info entries a trajectory keeps, each a (T + 1,) float64 array.
KEPT_INFOS = ("u", "omega", "x", "y", "theta", "theta_error")


@dataclass(frozen=True)
class HeadingSchedule:
    """theta_target within an episode, piecewise linear in time (the heading curriculum).

    On segment k, ``times[k] <= t < times[k + 1]`` (the last segment runs on), the offset
    is ``headings[k] + rates[k] (t - times[k])`` [rad]; a step is a segment with rate 0, a
    ramp (a steady turn) a segment with rate != 0. The episode's target heading at time t
    is ``EpisodeSpec.theta_target`` plus this offset.

    Attributes:
        times: segment starts [s], the first 0, strictly increasing.
        headings: offset at each segment's start [rad], finite.
        rates: turn rate of each segment [rad/s], finite.

    >>> HeadingSchedule((0.0, 10.0), (0.0, 0.5), (0.0, 0.1)).values(np.array([5.0, 12.0]))
    array([0. , 0.7])
    """

    times: tuple[float, ...] = (0.0,)
    headings: tuple[float, ...] = (0.0,)
    rates: tuple[float, ...] = (0.0,)

    def __post_init__(self) -> None:
        times = tuple(float(v) for v in self.times)
        headings = tuple(float(v) for v in self.headings)
        rates = tuple(float(v) for v in self.rates)
        if not (len(times) == len(headings) == len(rates) >= 1):
            raise ParameterError(
                "a heading schedule needs as many times, headings and rates (>= 1), got "
                f"{len(times)}, {len(headings)} and {len(rates)}"
            )
        if not all(math.isfinite(v) for v in (*times, *headings, *rates)):
            raise ParameterError("a heading schedule's times, headings and rates must be finite")
        if times[0] != 0.0 or any(b <= a for a, b in itertools.pairwise(times)):
            raise ParameterError(
                f"heading schedule times must start at 0 and increase strictly, got {list(times)}"
            )
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "headings", headings)
        object.__setattr__(self, "rates", rates)

    def values(self, times: np.ndarray) -> np.ndarray:
        """(K,) float64 offsets [rad] at (K,) float64 times [s] (>= 0)."""
        at = np.asarray(times, dtype=np.float64)
        segment = np.searchsorted(np.array(self.times), at, side="right") - 1
        segment = np.clip(segment, 0, len(self.times) - 1)
        start = np.array(self.times)[segment]
        offsets: np.ndarray = np.array(self.headings)[segment] + np.array(self.rates)[segment] * (
            at - start
        )
        return offsets


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode to run.

    Attributes:
        seed: seeds the episode's exploration noise and the environment's reset.
        u_target: target speed u_t [BL/s].
        theta_target: target heading [rad].
        initial_state: (u, omega, x, y, theta) to start from; rest at the origin if None.
        exploration: the exploratory policy of this episode.
        heading: theta_target changing within the episode (offsets added to
            ``theta_target``); constant ``theta_target`` if None (the paper's episodes).
    """

    seed: int
    u_target: float
    theta_target: float = 0.0
    initial_state: tuple[float, float, float, float, float] | None = None
    exploration: ExplorationSettings = field(default_factory=lambda: ExplorationSettings("none"))
    heading: HeadingSchedule | None = None


@dataclass(frozen=True)
class Trajectory:
    """One episode of T steps.

    Attributes:
        observations: (T + 1, 4) float32 ``(u, omega, theta_e, u_t)``, first at reset.
        actions: (T, 1) float64 raw actor-output actions applied (after exploration).
        rewards: (T,) float64 eq. (13) rewards.
        terminated: (T,) bool, a true terminal state (never for kutta's environments).
        truncated: (T,) bool, the time limit (True at the last step only).
        infos: each of :data:`KEPT_INFOS` as (T + 1,) float64, plus ``torque`` (T,) [-]
            and ``time`` (T + 1,) [s].

    With a :class:`HeadingSchedule`, ``observations[t + 1]`` holds the target of step
    t + 1 (what the next action sees), while ``rewards[t]`` and ``infos["theta_error"][t + 1]``
    measure the state after step t against the target in force during step t.
    """

    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    infos: dict[str, np.ndarray]

    @property
    def total_reward(self) -> float:
        """Sum of the rewards of the episode."""
        return float(self.rewards.sum())


def rollout(
    actor: StateDict, environment: EnvironmentSpec, episodes: Sequence[EpisodeSpec]
) -> list[Trajectory]:
    """Run ``episodes`` with the actor in the loop, in lock step; their trajectories in order."""
    if not episodes:
        return []
    batch, steps, limit = len(episodes), environment.steps, environment.torque_limit
    env = environment.make_vector_env(batch)
    layers = flatten(actor)
    targets = heading_targets(episodes, environment)
    observation, info = env.reset(seed=episodes[0].seed, options=_reset_options(episodes, targets))
    noises = [draw_noise(e.exploration, e.seed, steps) for e in episodes]
    replace = np.stack([n.replace for n in noises], axis=1)
    replacement = np.stack([n.replacement for n in noises], axis=1)
    additive = np.stack([n.additive for n in noises], axis=1)
    recorder = _Recorder(batch, steps, observation, info)
    for t in range(steps):
        greedy = numpy_forward(layers, observation.astype(np.float64))[:, 0]
        raw = explore(greedy, replace[t], replacement[t], additive[t])
        observation, reward, terminated, truncated, info = env.step(
            raw_to_env_action(raw, limit)[:, None]
        )
        if targets is not None:  # the next step's target: s' is what the next action sees
            observation = env.set_targets(theta_target=targets[t + 1])
        recorder.actions[t], recorder.rewards[t], recorder.torque[t] = raw, reward, info["torque"]
        recorder.terminated[t], recorder.truncated[t] = terminated, truncated
        recorder.record(t + 1, observation, info)
    env.close()
    return recorder.trajectories()


def heading_targets(
    episodes: Sequence[EpisodeSpec], environment: EnvironmentSpec
) -> np.ndarray | None:
    """(T + 1, B) float64 theta_target [rad] of B episodes at each step, or None.

    None when no episode has a :class:`HeadingSchedule` (every target stays constant).
    Row t is the target in force from time ``t dt`` on (row 0 at the reset).
    """
    if all(e.heading is None for e in episodes):
        return None
    times = np.arange(environment.steps + 1) * environment.dt
    columns = [
        np.full(times.size, e.theta_target)
        if e.heading is None
        else e.theta_target + e.heading.values(times)
        for e in episodes
    ]
    return np.stack(columns, axis=1)


def _reset_options(
    episodes: Sequence[EpisodeSpec], targets: np.ndarray | None = None
) -> dict[str, Any]:
    headings = [e.theta_target for e in episodes] if targets is None else targets[0]
    options: dict[str, Any] = {
        "u_target": np.array([e.u_target for e in episodes], dtype=np.float64),
        "theta_target": np.array(headings, dtype=np.float64),
    }
    states = [np.zeros(5) if e.initial_state is None else e.initial_state for e in episodes]
    options["initial_state"] = np.array(states, dtype=np.float64)
    return options


class _Recorder:
    """Collects the per-step arrays of B episodes running in lock step."""

    def __init__(self, batch: int, steps: int, observation: np.ndarray, info: Mapping[str, Any]):
        self.observations = np.zeros((steps + 1, batch, 4), dtype=np.float32)
        self.actions = np.zeros((steps, batch))
        self.rewards = np.zeros((steps, batch))
        self.truncated = np.zeros((steps, batch), dtype=bool)
        self.terminated = np.zeros((steps, batch), dtype=bool)
        self.infos = {k: np.zeros((steps + 1, batch)) for k in (*KEPT_INFOS, "time")}
        self.torque = np.zeros((steps, batch))
        self.record(0, observation, info)

    def record(self, row: int, observation: np.ndarray, info: Mapping[str, Any]) -> None:
        self.observations[row] = observation
        for key in self.infos:
            self.infos[key][row] = info[key]

    def trajectories(self) -> list[Trajectory]:
        return [
            Trajectory(
                observations=self.observations[:, b].copy(),
                actions=self.actions[:, b, None].copy(),
                rewards=self.rewards[:, b].copy(),
                terminated=self.terminated[:, b].copy(),
                truncated=self.truncated[:, b].copy(),
                infos={
                    **{k: v[:, b].copy() for k, v in self.infos.items()},
                    "torque": self.torque[:, b].copy(),
                },
            )
            for b in range(self.actions.shape[1])
        ]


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
    """Episodes per chunk for this environment: :data:`SLEIGH_CHUNK` sleighs, one swimmer."""
    return SLEIGH_CHUNK if environment.backend == "sleigh" else 1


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
    size = chunk_size(environment)
    jobs = [
        RolloutJob(actor, environment, tuple(episodes[start : start + size]))
        for start in range(0, len(episodes), size)
    ]
    # One chunk gains nothing from workers (and gives the same result here).
    runner = executor if executor is not None and len(jobs) > 1 else InProcessExecutor()
    return [trajectory for chunk in runner.map(run_job, jobs) for trajectory in chunk]


def warm_up() -> None:
    """Load the compiled kernels of both backends (a pool worker's warm-up).

    One short sleigh and swimmer episode each; afterwards no episode in this process
    pays for numba's cache loading.
    """
    from kutta.agents.networks import Actor

    actor = Actor().numpy_state()
    for environment in (EnvironmentSpec.sleigh(), EnvironmentSpec.swimmer()):
        rollout(actor, environment.with_seconds(0.2), [EpisodeSpec(seed=0, u_target=1.0)])
