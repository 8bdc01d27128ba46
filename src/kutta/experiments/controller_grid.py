"""One evaluation for every controller: a fixed grid of targets, seeds and heading steps.

A :class:`Controller` maps a batch of observations and the time since the episode start to
torques; :class:`PolicyController` wraps a :class:`kutta.Policy`, :class:`ActionController`
any function of observations to actions in [-1, 1] (a stable-baselines3 model's
``predict``), :class:`kutta.experiments.gait.TunedGait` the tuned sine gait, and
:class:`SpeedLoopController` any of them with a speed loop around it (beyond the paper).
Every one of them runs on the same :class:`EvaluationGrid` (``docs/evaluation.md``):

* constant heading (theta_t = 0) at u_t = 0.5, 1.0, 1.5, 2.0, 2.5 BL/s;
* heading steps at u_t = 1.5: theta_t jumps from 0 to +pi/4, -pi/4, +pi/2 or -pi/2 at 50 s;
* seeds 0, 1, 2 for each: a seed draws the initial state (u_0 ~ U[0, 0.2] BL/s,
  omega_0 ~ U[-0.2, 0.2] rad/s, theta_0 ~ U[-0.2, 0.2] rad, at the origin), the same for
  every case and controller, so that comparisons are paired.

All grid episodes of a controller run as one batch on the sleigh (one vector environment);
on the swimmer, one episode per job, spread over the executor's workers. The evaluation
clips the controller's torques to +-tau_m and counts how often it had to. Its metrics
(:class:`EpisodeMetrics`) use eq. (13) with the paper's weights, whatever reward the
controller was trained with. The same controller and seeds give the same numbers, bit for
bit, on every executor.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import os
import pickle
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from kutta import checks
from kutta.agents.config import SELECTION_SEED, SelectionSettings
from kutta.envs.spec import EnvironmentSpec
from kutta.envs.task import (
    OBSERVATION_FIELDS,
    TARGET_SPEED_MAX,
    RewardWeights,
    tracking_reward,
    validate_observations,
)
from kutta.errors import ParameterError, SimulationError
from kutta.experiments.speed_loop import speed_loop_boost, speed_loop_target
from kutta.fileio import write_json, write_text
from kutta.frames import wrap_angle
from kutta.parallel.executors import Executor, InProcessExecutor
from kutta.policy import Policy

#: The weights of eq. (13) every grid reward uses (the paper's), whatever a controller
#: was trained with.
PAPER_REWARD = RewardWeights()
#: Default absolute tolerance on reward per step below which :func:`win_table` calls a tie.
TIE_TOLERANCE = 1e-3


class Controller(Protocol):
    """Anything that turns observations (and the time) into torques.

    Attributes:
        name: how results and win tables call it.
        observation_fields: the observation components it reads, in order (names from
            :data:`kutta.envs.task.OBSERVATION_NAMES`); the evaluation builds the
            environment's observation from them.
    """

    name: str
    observation_fields: tuple[str, ...]

    def reset(self, batch: int) -> None:
        """Start ``batch`` episodes (clear any state a controller keeps)."""

    def torque(self, observations: np.ndarray, time: float) -> np.ndarray:
        """(B, n_obs) float64 observations at ``time`` s since the episode start -> (B,)
        torque (not clipped: the evaluation clips to +-tau_m and counts it)."""


class PolicyController:
    """A :class:`kutta.Policy` as a :class:`Controller`: ``policy.torque(observations)``.

    Reads ``policy.observation_fields`` (the observation it was trained on). A checkpoint's
    policy pickles (its actor's weights travel to process-pool workers); an exported one
    (``.onnx``, ``.pt``) runs in this process only.
    """

    def __init__(self, policy: Policy, name: str | None = None) -> None:
        self.policy = policy
        self.name = policy.source if name is None else name
        self.observation_fields = validate_observations(tuple(policy.observation_fields))

    def reset(self, batch: int) -> None:
        checks.positive_int("batch", batch)

    def torque(self, observations: np.ndarray, time: float) -> np.ndarray:
        torque: np.ndarray = np.asarray(self.policy.torque(observations), dtype=np.float64)
        return torque.reshape(-1)

    def __reduce__(self) -> tuple[Any, ...]:
        policy = self.policy
        if policy.actor is None:
            raise ParameterError(
                f"{self.name}: an exported policy runs in this process only (use "
                "--executor inprocess, or evaluate its checkpoint)"
            )
        arguments = (policy.actor, policy.torque_limit, policy.dt, policy.environment)
        return (_rebuilt_policy_controller, (*arguments, policy.source, self.name))


def _rebuilt_policy_controller(
    actor: Any, torque_limit: float, dt: float, environment: Any, source: str, name: str
) -> PolicyController:
    policy = Policy.from_actor(actor, torque_limit, dt, environment, source)
    return PolicyController(policy, name)


class ActionController:
    """A function of observations to actions in [-1, 1] as a :class:`Controller`.

    The torque is ``torque_limit * act(observations)``; an action outside [-1, 1] shows
    as a clipped torque. For a stable-baselines3 model:
    ``ActionController("td3", lambda obs: model.predict(obs, deterministic=True)[0])``.
    The function must be picklable to run on a process pool.

    Args:
        name: the controller's name.
        act: (B, n_obs) float64 observations -> B actions (shape (B,) or (B, 1)).
        observation_fields: what ``act`` reads, in order (the paper's four by default).
        torque_limit: ``tau_m`` of the environment it is meant for.
    """

    def __init__(
        self,
        name: str,
        act: Callable[[np.ndarray], Any],
        observation_fields: Sequence[str] = OBSERVATION_FIELDS,
        torque_limit: float = 4.0,
    ) -> None:
        self.name = name
        self.act = act
        self.observation_fields = validate_observations(tuple(observation_fields))
        self.torque_limit = checks.positive("torque_limit", torque_limit)

    def reset(self, batch: int) -> None:
        checks.positive_int("batch", batch)

    def torque(self, observations: np.ndarray, time: float) -> np.ndarray:
        action = np.asarray(self.act(observations), dtype=np.float64).reshape(-1)
        torque: np.ndarray = self.torque_limit * action
        return torque


class SpeedLoopController:
    """A controller with a speed loop around it (beyond the paper, deviations 48).

    The inner controller is given u_t + b instead of u_t, where the boost b integrates the
    body-frame speed it lacks: before each step after the first, b += k (u_t - u) dt, with
    u and u_t read from the observation, and b kept within [-u_t / 2, u_t] (u_t + b within
    the environment's [0, 10]). In steady state the mean u is then u_t whatever the inner
    policy's own bias, as long as it swims faster when asked to. The path tracker's loop
    (:mod:`kutta.experiments.tracking_run`) is the same with the progress along the path in
    place of u.

    Args:
        inner: the controller to wrap; it must read ``u`` and ``u_t``.
        gain: k [1/s], > 0.
        dt: the control interval [s].
        name: how results call it (default: the inner name with the gain).
    """

    def __init__(self, inner: Controller, gain: float, dt: float, name: str | None = None) -> None:
        fields = tuple(inner.observation_fields)
        missing = [f for f in ("u", "u_t") if f not in fields]
        if missing:
            raise ParameterError(
                f"{inner.name}: a speed loop needs a controller that reads u and u_t; "
                f"it reads {', '.join(fields)}"
            )
        self.inner = inner
        self.gain = checks.positive("speed_gain", gain)
        self.dt = checks.positive("dt", dt)
        self.name = f"{inner.name} + speed loop {self.gain:g}/s" if name is None else name
        self.observation_fields = fields
        self._speed, self._target = fields.index("u"), fields.index("u_t")
        self._boost = np.zeros(0)
        self._started = False

    def reset(self, batch: int) -> None:
        self.inner.reset(batch)
        self._boost = np.zeros(checks.positive_int("batch", batch))
        self._started = False

    def torque(self, observations: np.ndarray, time: float) -> np.ndarray:
        target = observations[:, self._target]
        if self._started:  # the speed the last step reached, against the target it had
            lag = (target - observations[:, self._speed]) * self.dt
            self._boost = speed_loop_boost(self._boost, self.gain, lag, target)
        self._started = True
        seen = np.array(observations, dtype=np.float64)
        seen[:, self._target] = speed_loop_target(target, self._boost)
        torque: np.ndarray = np.asarray(self.inner.torque(seen, time), dtype=np.float64)
        return torque.reshape(-1)

    @property
    def boost(self) -> np.ndarray:
        """(B,) the current boost b [BL/s] of each episode."""
        return self._boost.copy()


def check_policy_fits(policy: Policy, spec: EnvironmentSpec) -> None:
    """ParameterError unless ``policy`` was made for ``spec``'s control interval and tau_m."""
    if not math.isclose(policy.dt, spec.dt, rel_tol=1e-12):
        raise ParameterError(
            f"{policy.source} was trained at dt = {policy.dt} s; the grid runs at "
            f"dt = {spec.dt} s: its torques would be held for the wrong time"
        )
    if not math.isclose(policy.torque_limit, spec.torque_limit, rel_tol=1e-12):
        raise ParameterError(
            f"{policy.source} was trained with tau_m = {policy.torque_limit}; the grid's "
            f"tau_m is {spec.torque_limit}"
        )


# -- the grid -------------------------------------------------------------------------------


@dataclass(frozen=True)
class GridCase:
    """One target of the grid.

    Attributes:
        u_target: target speed u_t [BL/s].
        heading_step: theta_t jumps from 0 to this at :attr:`EvaluationGrid.step_time`
            [rad]; 0 for constant heading.
    """

    u_target: float
    heading_step: float = 0.0

    @property
    def name(self) -> str:
        """``u1.5`` at constant heading, ``u1.5 step+45deg`` for a heading step."""
        if self.heading_step == 0.0:
            return f"u{self.u_target:g}"
        return f"u{self.u_target:g} step{math.degrees(self.heading_step):+.4g}deg"

    @property
    def is_step(self) -> bool:
        """Whether theta_t steps within the episode."""
        return self.heading_step != 0.0


@dataclass(frozen=True)
class GridEpisode:
    """One episode to run: a case, the seed that drew its start, and the start itself."""

    case: GridCase
    seed: int
    initial_state: tuple[float, float, float, float, float]


def initial_state(
    seed: int, spread: tuple[float, float, float]
) -> tuple[float, float, float, float, float]:
    """The start (u, omega, x, y, theta) a seed draws: u ~ U[0, spread[0]] BL/s,
    omega ~ U[-spread[1], spread[1]] rad/s, theta ~ U[-spread[2], spread[2]] rad, at the
    origin (numpy's default generator seeded with ``seed``, drawn in that order)."""
    rng = np.random.default_rng(seed)
    u = float(rng.uniform(0.0, spread[0]))
    omega = float(rng.uniform(-spread[1], spread[1]))
    theta = float(rng.uniform(-spread[2], spread[2]))
    return (u, omega, 0.0, 0.0, theta)


@dataclass(frozen=True)
class EvaluationGrid:
    """The targets, seeds and time windows every controller is measured on.

    Attributes:
        speeds: u_t of the constant-heading cases [BL/s] (theta_t = 0).
        heading_speed: u_t of the heading-step cases [BL/s].
        heading_steps: theta_t of each heading-step case after :attr:`step_time` [rad]
            (0 before); each non-zero, |step| < pi.
        seeds: one episode per case and seed; the seed draws the start
            (:func:`initial_state`).
        episode_seconds: episode length [s].
        transient: seconds dropped before the steady speed and heading error (the
            paper's 50 s).
        step_time: when theta_t steps [s].
        settling_seconds: after a heading step, the mean |theta_e| is measured from
            ``step_time + settling_seconds`` on; the same span before the step gives the
            controller's own heading bias, the level a step settles back to [s].
        smoothing_seconds: the centred moving mean of theta_e that the settling time is
            read on [s]; it averages out the stroke's own heading swing.
        settling_band: a heading step has settled once that moving mean stays within
            +-this of the bias before the step, for the rest of the episode [rad].
        initial_spread: half-widths of the drawn start (u [BL/s], omega [rad/s],
            theta [rad]); zeros start every episode at rest.
    """

    speeds: tuple[float, ...] = (0.5, 1.0, 1.5, 2.0, 2.5)
    heading_speed: float = 1.5
    heading_steps: tuple[float, ...] = (math.pi / 4, -math.pi / 4, math.pi / 2, -math.pi / 2)
    seeds: tuple[int, ...] = (0, 1, 2)
    episode_seconds: float = 100.0
    transient: float = 50.0
    step_time: float = 50.0
    settling_seconds: float = 20.0
    smoothing_seconds: float = 10.0
    settling_band: float = 0.1
    initial_spread: tuple[float, float, float] = (0.2, 0.2, 0.2)

    def __post_init__(self) -> None:
        speeds = tuple(_target_speed("speeds", v) for v in self.speeds)
        steps = tuple(checks.finite("heading_steps", v) for v in self.heading_steps)
        if not speeds and not steps:
            raise ParameterError("an evaluation grid needs at least one speed or heading step")
        if any(s == 0.0 or abs(s) >= math.pi for s in steps):
            raise ParameterError(
                f"heading_steps must be non-zero and within (-pi, pi) rad, got {list(steps)}"
            )
        if len(set(speeds)) != len(speeds) or len(set(steps)) != len(steps):
            raise ParameterError("an evaluation grid's speeds and heading steps must not repeat")
        for seed in self.seeds:
            if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
                raise ParameterError(f"seeds must be whole numbers >= 0, got {seed!r}")
        seeds = tuple(int(seed) for seed in self.seeds)
        if not seeds or len(set(seeds)) != len(seeds):
            raise ParameterError(f"seeds must be distinct and at least one, got {list(seeds)}")
        seconds = checks.positive("episode_seconds", self.episode_seconds)
        transient = checks.non_negative("transient", self.transient)
        step_time = checks.positive("step_time", self.step_time)
        settling = checks.positive("settling_seconds", self.settling_seconds)
        smoothing = checks.positive("smoothing_seconds", self.smoothing_seconds)
        if transient >= seconds:
            raise ParameterError(
                f"transient must be < episode_seconds ({seconds}), got {transient}"
            )
        if steps and step_time + max(settling, smoothing) >= seconds:
            raise ParameterError(
                "step_time + max(settling_seconds, smoothing_seconds) must be < "
                f"episode_seconds ({seconds}), got {step_time} + {max(settling, smoothing)}"
            )
        if steps and settling > step_time:
            raise ParameterError(
                f"settling_seconds ({settling}) must be <= step_time ({step_time}): the span "
                "before the step measures the bias a step settles back to"
            )
        spread = tuple(checks.non_negative("initial_spread", v) for v in self.initial_spread)
        if len(spread) != 3:
            raise ParameterError(f"initial_spread must be (u, omega, theta), got {spread}")
        for name, value in (
            ("speeds", speeds),
            ("heading_steps", steps),
            ("seeds", seeds),
            ("episode_seconds", seconds),
            ("transient", transient),
            ("step_time", step_time),
            ("settling_seconds", settling),
            ("smoothing_seconds", smoothing),
            ("settling_band", checks.positive("settling_band", self.settling_band)),
            ("initial_spread", spread),
            ("heading_speed", _target_speed("heading_speed", self.heading_speed)),
        ):
            object.__setattr__(self, name, value)

    @property
    def cases(self) -> tuple[GridCase, ...]:
        """The constant-heading cases, then the heading steps."""
        constant = tuple(GridCase(u) for u in self.speeds)
        return constant + tuple(GridCase(self.heading_speed, s) for s in self.heading_steps)

    def episodes(self) -> list[GridEpisode]:
        """Every episode of the grid: each case with each seed, in that order."""
        starts = {seed: initial_state(seed, self.initial_spread) for seed in self.seeds}
        return [GridEpisode(case, seed, starts[seed]) for case in self.cases for seed in self.seeds]

    def describe(self) -> dict[str, Any]:
        """JSON-ready settings (angles in rad)."""
        entry = dataclasses.asdict(self)
        return {key: list(v) if isinstance(v, tuple) else v for key, v in entry.items()}


def _target_speed(name: str, value: object) -> float:
    speed = checks.finite(name, value)
    if not 0.0 < speed <= TARGET_SPEED_MAX:
        raise ParameterError(f"{name} must lie in (0, {TARGET_SPEED_MAX}] BL/s, got {speed!r}")
    return speed


#: The evaluation grid of ``docs/evaluation.md``: 9 cases x 3 seeds = 27 episodes.
DEFAULT_GRID = EvaluationGrid()
#: The cheaper grid of :func:`select_best`: the targets, heading step and seed of the
#: trainer's selection episodes (``selection.kind = "evaluation"``, SelectionSettings'
#: defaults: u_t = 0.5, 1.5, 2.5, one +pi/4 step, seed 1000, not one of the evaluation
#: grid's seeds, so the chosen checkpoint is then measured on starts it was not chosen on),
#: here from the grid's drawn start rather than from rest. 4 episodes.
SELECTION_GRID = EvaluationGrid(
    speeds=SelectionSettings().targets,
    heading_steps=(SelectionSettings().heading_step,),
    seeds=(SELECTION_SEED,),
)


# -- running a batch --------------------------------------------------------------------------


@dataclass(frozen=True)
class BatchRecord:
    """What a batch of B episodes of T steps recorded.

    Attributes:
        u: (B, T + 1) float64 speed [BL/s], first at the start.
        theta_error: (B, T + 1) float64 theta_e [rad]; entry t + 1 against the target in
            force during step t.
        torque: (B, T) float64 torque applied (after the clip) [-].
        clipped: (B, T) bool, whether the controller's torque exceeded tau_m.
    """

    u: np.ndarray
    theta_error: np.ndarray
    torque: np.ndarray
    clipped: np.ndarray


def grid_environment(
    spec: EnvironmentSpec, observation_fields: Sequence[str], episode_seconds: float
) -> EnvironmentSpec:
    """``spec`` with episodes of ``episode_seconds`` and the controller's observation."""
    task = dataclasses.replace(
        spec.task, episode_seconds=episode_seconds, observations=tuple(observation_fields)
    )
    return dataclasses.replace(spec, task=task)


def run_batch(
    controller: Controller,
    spec: EnvironmentSpec,
    episodes: Sequence[GridEpisode],
    step_time: float,
) -> BatchRecord:
    """Run ``episodes`` together on one vector environment of ``spec``.

    theta_t starts at 0 and takes each episode's heading step before the step at
    ``step_time`` [s]. The controller's torques are clipped to +-tau_m.

    Raises:
        ParameterError: the controller returned the wrong number of torques or a
            non-finite one.
        SimulationError: a body left the physical envelope.
    """
    batch, steps, limit, dt = len(episodes), spec.steps, spec.torque_limit, spec.dt
    step_index = round(step_time / dt)
    headings = np.array([e.case.heading_step for e in episodes], dtype=np.float64)
    env = spec.make_vector_env(batch)
    try:
        observation, info = env.reset(
            seed=0,
            options={
                "u_target": np.array([e.case.u_target for e in episodes], dtype=np.float64),
                "theta_target": np.zeros(batch),
                "initial_state": np.array([e.initial_state for e in episodes], dtype=np.float64),
            },
        )
        u, error = np.empty((batch, steps + 1)), np.empty((batch, steps + 1))
        torque, clipped = np.empty((batch, steps)), np.zeros((batch, steps), dtype=bool)
        u[:, 0], error[:, 0] = info["u"], info["theta_error"]
        controller.reset(batch)
        for t in range(steps):
            if t == step_index and np.any(headings != 0.0):
                observation = env.set_targets(theta_target=headings)
            raw = _torques(controller, observation.astype(np.float64), t * dt, batch)
            clipped[:, t] = np.abs(raw) > limit
            action = np.clip(raw, -limit, limit) / limit
            observation, _, terminated, _, info = env.step(action[:, None])
            if np.any(terminated):
                index = int(np.argmax(terminated))
                raise SimulationError(
                    f"{controller.name}, case {episodes[index].case.name}, seed "
                    f"{episodes[index].seed}: {info['failure'][index]}"
                )
            u[:, t + 1], error[:, t + 1], torque[:, t] = (
                info["u"],
                info["theta_error"],
                info["torque"],
            )
    finally:
        env.close()
    return BatchRecord(u, error, torque, clipped)


def _torques(
    controller: Controller, observation: np.ndarray, time: float, batch: int
) -> np.ndarray:
    raw = np.asarray(controller.torque(observation, time), dtype=np.float64).reshape(-1)
    if raw.size != batch:
        raise ParameterError(
            f"controller {controller.name} returned {raw.size} torque(s) for {batch} observations"
        )
    if not np.all(np.isfinite(raw)):
        raise ParameterError(
            f"controller {controller.name} returned a non-finite torque at t = {time:g} s"
        )
    return raw


@dataclass(frozen=True)
class BatchJob:
    """One batch for one worker (picklable when its controller is)."""

    controller: Controller
    spec: EnvironmentSpec
    episodes: tuple[GridEpisode, ...]
    step_time: float


def run_batch_job(job: BatchJob) -> BatchRecord:
    """Run one batch (the function workers execute)."""
    return run_batch(job.controller, job.spec, job.episodes, job.step_time)


def travels(controller: Controller) -> bool:
    """Whether ``controller`` pickles (and so can run on a process pool or Ray)."""
    try:
        pickle.dumps(controller)
    except Exception:  # whatever pickling raises (closures, exported sessions): no
        return False
    return True


def run_batches(jobs: Sequence[BatchJob], executor: Executor | None = None) -> list[BatchRecord]:
    """The records of ``jobs`` in their order, on ``executor`` (in-process when omitted or
    when there is one job)."""
    runner = executor if executor is not None and len(jobs) > 1 else InProcessExecutor()
    return runner.map(run_batch_job, list(jobs))


# -- metrics --------------------------------------------------------------------------------


@dataclass(frozen=True)
class EpisodeMetrics:
    """What one grid episode measured.

    Attributes:
        case, u_target, heading_step, seed: which episode.
        reward_per_step: mean over all steps of eq. (13) with :data:`PAPER_REWARD`.
        steady_speed: mean u after the transient [BL/s].
        relative_speed_error: ``(steady_speed - u_t) / u_t``.
        heading_error: mean |theta_e| after the transient [rad].
        heading_error_after_settling: mean |theta_e| from ``step_time +
            settling_seconds`` on [rad] (heading steps only, else None).
        bias_before_step: mean theta_e (signed) over the ``settling_seconds`` before the
            step [rad], the level the settling time is measured against (heading steps
            only, else None).
        settling_time: seconds from the heading step until the moving mean of theta_e
            stays within the band around ``bias_before_step``; an unsettled step counts
            the longest time measurable (heading steps only, else None).
        settled: whether the step settled (heading steps only, else None).
        mean_abs_torque: mean |tau| over all steps [-].
        clipped_share: share of steps whose torque the evaluation clipped.
    """

    case: str
    u_target: float
    heading_step: float
    seed: int
    reward_per_step: float
    steady_speed: float
    relative_speed_error: float
    heading_error: float
    heading_error_after_settling: float | None
    bias_before_step: float | None
    settling_time: float | None
    settled: bool | None
    mean_abs_torque: float
    clipped_share: float


def episode_metrics(
    record: BatchRecord, episodes: Sequence[GridEpisode], grid: EvaluationGrid, dt: float
) -> list[EpisodeMetrics]:
    """The metrics of each episode of a batch, in order."""
    u_target = np.array([e.case.u_target for e in episodes])
    reward = tracking_reward(
        record.u[:, 1:], u_target[:, None], record.theta_error[:, 1:], PAPER_REWARD
    )
    start = round(grid.transient / dt)
    steady = np.mean(record.u[:, start:], axis=1)
    heading = np.mean(np.abs(record.theta_error[:, start:]), axis=1)
    step_index = round(grid.step_time / dt)
    settle_index = round((grid.step_time + grid.settling_seconds) / dt)
    bias_index = round((grid.step_time - grid.settling_seconds) / dt)
    window = max(1, round(grid.smoothing_seconds / dt))
    metrics = []
    for row, episode in enumerate(episodes):
        after: float | None = None
        bias: float | None = None
        settling: float | None = None
        settled: bool | None = None
        if episode.case.is_step:
            errors = record.theta_error[row]
            after = float(np.mean(np.abs(errors[settle_index:])))
            bias = float(wrap_angle(np.mean(np.unwrap(errors[bias_index + 1 : step_index + 1]))))
            settling, settled = settling_time(
                errors[step_index + 1 :], dt, window, grid.settling_band, bias
            )
        metrics.append(
            EpisodeMetrics(
                case=episode.case.name,
                u_target=episode.case.u_target,
                heading_step=episode.case.heading_step,
                seed=episode.seed,
                reward_per_step=float(np.mean(reward[row])),
                steady_speed=float(steady[row]),
                relative_speed_error=float((steady[row] - u_target[row]) / u_target[row]),
                heading_error=float(heading[row]),
                heading_error_after_settling=after,
                bias_before_step=bias,
                settling_time=settling,
                settled=settled,
                mean_abs_torque=float(np.mean(np.abs(record.torque[row]))),
                clipped_share=float(np.mean(record.clipped[row])),
            )
        )
    return metrics


def settling_time(
    theta_error: np.ndarray, dt: float, window: int, band: float, level: float = 0.0
) -> tuple[float, bool]:
    """Settling time [s] of a heading step and whether it settled.

    Args:
        theta_error: (N,) float64 theta_e [rad] of the states after the step (entry j at
            ``(j + 1) dt`` after it), measured against the new target.
        dt: sample interval [s].
        window: samples of the centred moving mean (truncated at the step, never at the
            end: the last centre has a full window after it).
        band: settled when |wrap(moving mean - level)| stays <= this [rad].
        level: the heading error to settle to [rad] (the controller's bias before the
            step; 0 for the target itself).

    Returns:
        ``(time, settled)``: the time of the first centre after which the moving mean
        stays in the band; if its last value is outside, ``(longest measurable, False)``.
        theta_e is unwrapped before the mean, so a body turning circles never settles.

    >>> settling_time(np.array([0.5, 0.3, 0.05, 0.0, 0.0, 0.0]), 1.0, 1, 0.1)
    (3.0, True)
    """
    half = window // 2
    last = theta_error.size - 1 - half
    if last < 0:
        raise ParameterError(
            f"the settling window ({window} samples) is longer than the {theta_error.size} "
            "samples after the step"
        )
    cumulative = np.concatenate([[0.0], np.cumsum(np.unwrap(theta_error))])
    centres = np.arange(last + 1)
    low, high = np.maximum(centres - half, 0), centres + half + 1
    mean = (cumulative[high] - cumulative[low]) / (high - low)
    outside = np.abs(wrap_angle(mean - level)) > band
    if outside[-1]:
        return float((last + 1) * dt), False
    first = int(np.flatnonzero(outside)[-1]) + 1 if np.any(outside) else 0
    return float((first + 1) * dt), True


# -- results --------------------------------------------------------------------------------

#: Columns of :meth:`GridResult.to_rows`.
ROW_FIELDS = (
    "controller",
    "case",
    "u_target",
    "heading_step_deg",
    "episodes",
    "reward_per_step",
    "reward_per_step_std",
    "steady_speed",
    "relative_speed_error",
    "abs_relative_speed_error",
    "heading_error",
    "heading_error_after_settling",
    "bias_before_step",
    "settling_time",
    "settled_share",
    "mean_abs_torque",
    "clipped_share",
)
#: The name of the aggregate row (every case of the grid, equally weighted).
ALL_CASES = "all"


@dataclass(frozen=True)
class GridResult:
    """One controller's episodes on a grid, and their summaries.

    Attributes:
        controller: the controller's name.
        grid: the grid it ran on.
        environment: the environment, JSON-ready (:func:`describe_environment`).
        episodes: one entry per grid episode, in :meth:`EvaluationGrid.episodes` order.
        wall_seconds: how long the evaluation took (not part of :meth:`to_rows`).
    """

    controller: str
    grid: EvaluationGrid
    environment: dict[str, Any]
    episodes: tuple[EpisodeMetrics, ...]
    wall_seconds: float = 0.0

    def to_rows(self) -> list[dict[str, Any]]:
        """One row per case (means over its seeds), then the :data:`ALL_CASES` row (means
        over the cases; steps-only columns over the heading steps). None = not measured."""
        rows = [self._row(case.name, self._of(case.name)) for case in self.grid.cases]
        aggregate = self._row(ALL_CASES, list(self.episodes))
        aggregate.update(u_target=None, heading_step_deg=None, steady_speed=None)
        return [*rows, aggregate]

    def episode_rows(self) -> list[dict[str, Any]]:
        """One row per episode (:class:`EpisodeMetrics` fields and the controller)."""
        return [{"controller": self.controller, **dataclasses.asdict(e)} for e in self.episodes]

    @property
    def mean_reward_per_step(self) -> float:
        """Mean reward per step over every episode of the grid."""
        return float(np.mean([e.reward_per_step for e in self.episodes]))

    def to_json(self) -> dict[str, Any]:
        """Everything: controller, environment, grid, rows, episodes, wall time."""
        return {
            "controller": self.controller,
            "environment": self.environment,
            "grid": self.grid.describe(),
            "rows": self.to_rows(),
            "episodes": self.episode_rows(),
            "wall_seconds": self.wall_seconds,
        }

    def _of(self, case: str) -> list[EpisodeMetrics]:
        return [e for e in self.episodes if e.case == case]

    def _row(self, case: str, episodes: list[EpisodeMetrics]) -> dict[str, Any]:
        rewards = [e.reward_per_step for e in episodes]
        first = episodes[0]
        row: dict[str, Any] = {
            "controller": self.controller,
            "case": case,
            "u_target": first.u_target,
            "heading_step_deg": math.degrees(first.heading_step),
            "episodes": len(episodes),
            "reward_per_step": float(np.mean(rewards)),
            "reward_per_step_std": float(np.std(rewards)),
        }
        for name in ("steady_speed", "relative_speed_error"):
            row[name] = _mean_of(episodes, name)
        row["abs_relative_speed_error"] = float(
            np.mean([abs(e.relative_speed_error) for e in episodes])
        )
        for name in (
            "heading_error",
            "heading_error_after_settling",
            "bias_before_step",
            "settling_time",
        ):
            row[name] = _mean_of(episodes, name)
        row["settled_share"] = _mean_of(episodes, "settled")
        for name in ("mean_abs_torque", "clipped_share"):
            row[name] = _mean_of(episodes, name)
        return row


def _mean_of(episodes: Sequence[EpisodeMetrics], name: str) -> float | None:
    """Mean of the field ``name`` over the episodes that measured it (None if none did)."""
    values = [float(v) for e in episodes if (v := getattr(e, name)) is not None]
    return float(np.mean(values)) if values else None


def describe_environment(spec: EnvironmentSpec) -> dict[str, Any]:
    """The environment of a grid run, JSON-ready: backend, body parameters, dt, tau_m,
    substeps (and foil and panels on the swimmer, the current if any)."""
    params = {f.name: getattr(spec.params, f.name) for f in dataclasses.fields(spec.params)}
    params.pop("solver", None)
    entry: dict[str, Any] = {
        "backend": spec.backend,
        "params": params,
        "dt": spec.dt,
        "torque_limit": spec.torque_limit,
        "substeps": spec.substeps,
    }
    if spec.backend == "swimmer":
        entry["foil"] = spec.foil if isinstance(spec.foil, str) else "contour"
        entry["panels"] = spec.panels
    if spec.current is not None:
        entry["current"] = repr(spec.current)
    return entry


def evaluate_grid(
    controller: Controller,
    spec: EnvironmentSpec,
    grid: EvaluationGrid = DEFAULT_GRID,
    executor: Executor | None = None,
    batch_size: int | None = None,
) -> GridResult:
    """Run ``controller`` on every episode of ``grid`` in ``spec``'s environment.

    ``spec`` gives the body, dt and tau_m; the grid the episode length, targets and starts;
    the controller its observation. ``batch_size`` episodes run together (default: all of
    them on the sleigh, one on the swimmer); the batches go to ``executor`` (in-process when
    omitted, or when the controller does not pickle). The numbers do not depend on either.
    """
    prepared = grid_environment(spec, controller.observation_fields, grid.episode_seconds)
    if executor is not None and not travels(controller):
        executor = None  # an exported policy, a closure: it runs here
    episodes = grid.episodes()
    default = len(episodes) if prepared.backend == "sleigh" else 1
    size = default if batch_size is None else checks.positive_int("batch_size", batch_size)
    jobs = [
        BatchJob(controller, prepared, tuple(episodes[i : i + size]), grid.step_time)
        for i in range(0, len(episodes), size)
    ]
    started = time.perf_counter()
    records = run_batches(jobs, executor)
    metrics = [
        m
        for job, record in zip(jobs, records, strict=True)
        for m in episode_metrics(record, job.episodes, grid, prepared.dt)
    ]
    wall = time.perf_counter() - started
    return GridResult(controller.name, grid, describe_environment(prepared), tuple(metrics), wall)


# -- comparing controllers ------------------------------------------------------------------


@dataclass(frozen=True)
class Win:
    """Who wins one case (or :data:`ALL_CASES`) by reward per step.

    Attributes:
        case: the case's name.
        winners: the best controller, or several when they tie (within the tolerance).
        rewards: every controller's reward per step, by name.
        margin: the winners' lead over the best of the others (None if all tie).
    """

    case: str
    winners: tuple[str, ...]
    rewards: dict[str, float]
    margin: float | None

    @property
    def tie(self) -> bool:
        """Whether several controllers share the win."""
        return len(self.winners) > 1


def win_table(results: Sequence[GridResult], tolerance: float = TIE_TOLERANCE) -> list[Win]:
    """Per case of the grid, then over all cases: the winner by reward per step.

    Controllers within ``tolerance`` (absolute, reward per step) of the best tie.

    Raises:
        ParameterError: fewer than one result, repeated names, or results of different
            grids or environments (they would not be comparable).
    """
    tolerance = checks.non_negative("tolerance", tolerance)
    if not results:
        raise ParameterError("win_table needs at least one grid result")
    names = [r.controller for r in results]
    if len(set(names)) != len(names):
        raise ParameterError(f"controller names must differ to be compared, got {names}")
    first = results[0]
    for result in results[1:]:
        if result.grid != first.grid or result.environment != first.environment:
            raise ParameterError(
                f"{result.controller} ran on another grid or environment than "
                f"{first.controller}: their results are not comparable"
            )
    table = {
        r.controller: {row["case"]: row["reward_per_step"] for row in r.to_rows()} for r in results
    }
    cases = [case.name for case in first.grid.cases] + [ALL_CASES]
    wins = []
    for case in cases:
        rewards = {name: float(table[name][case]) for name in names}
        best = max(rewards.values())
        winners = tuple(n for n in names if rewards[n] >= best - tolerance)
        others = [v for n, v in rewards.items() if n not in winners]
        margin = best - max(others) if others else None
        wins.append(Win(case, winners, rewards, margin))
    return wins


def format_win_table(wins: Sequence[Win]) -> str:
    """A Markdown table: case, each controller's reward per step, winner (ties named)."""
    names = list(wins[0].rewards)
    lines = [
        "| case | " + " | ".join(names) + " | winner |",
        "|---" * (len(names) + 2) + "|",
    ]
    for win in wins:
        values = " | ".join(f"{win.rewards[n]:.4f}" for n in names)
        winner = "tie: " + ", ".join(win.winners) if win.tie else win.winners[0]
        if win.margin is not None:
            winner += f" (by {win.margin:.4f})"
        lines.append(f"| {win.case} | {values} | {winner} |")
    return "\n".join(lines) + "\n"


def write_grid_results(
    results: Sequence[GridResult],
    out: str | os.PathLike[str],
    tolerance: float = TIE_TOLERANCE,
) -> None:
    """Write ``grid.csv`` (:meth:`GridResult.to_rows` of each), ``episodes.csv``,
    ``grid.json`` and, for several controllers, ``wins.csv`` and ``wins.md``."""
    directory = Path(out)
    directory.mkdir(parents=True, exist_ok=True)
    _write_csv(directory / "grid.csv", [row for r in results for row in r.to_rows()])
    _write_csv(directory / "episodes.csv", [row for r in results for row in r.episode_rows()])
    summary: dict[str, Any] = {"controllers": [r.to_json() for r in results]}
    if len(results) > 1:
        wins = win_table(results, tolerance)
        summary["wins"] = [dataclasses.asdict(w) for w in wins]
        summary["tie_tolerance"] = tolerance
        _write_csv(
            directory / "wins.csv",
            [
                {"case": w.case, "winners": " ".join(w.winners), "margin": w.margin, **w.rewards}
                for w in wins
            ],
        )
        write_text(directory / "wins.md", format_win_table(wins))
    write_json(directory / "grid.json", summary)


def _write_csv(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    write_text(path, text.getvalue())


# -- choosing a checkpoint ------------------------------------------------------------------


@dataclass(frozen=True)
class Selection:
    """The best checkpoint on a grid and every candidate's score.

    Attributes:
        best: the checkpoint with the highest mean reward per step (the first of equals).
        scores: (checkpoint, mean reward per step) of every candidate, in the given order.
        results: the candidates' grid results, in the same order.
    """

    best: Path
    scores: tuple[tuple[Path, float], ...]
    results: tuple[GridResult, ...]


def select_best(
    checkpoints: Sequence[str | os.PathLike[str]],
    spec: EnvironmentSpec,
    grid: EvaluationGrid = SELECTION_GRID,
    executor: Executor | None = None,
) -> Selection:
    """Evaluate checkpoint folders on ``grid`` and pick the best by mean reward per step.

    The default grid is :data:`SELECTION_GRID` (4 episodes, on a seed the evaluation grid
    does not use). Ties go to the earliest checkpoint in ``checkpoints``.

    Raises:
        ParameterError: no checkpoints, a path that is not a checkpoint folder, or a
            policy whose dt or tau_m differ from ``spec``'s.
    """
    if not checkpoints:
        raise ParameterError("select_best needs at least one checkpoint folder")
    paths = [Path(c) for c in checkpoints]
    controllers = []
    for path in paths:
        if not path.is_dir():
            raise ParameterError(f"{path} is not a checkpoint folder")
        policy = Policy.load(path)
        check_policy_fits(policy, spec)
        controllers.append(PolicyController(policy, str(path)))
    results = tuple(evaluate_grid(c, spec, grid, executor) for c in controllers)
    scores = tuple((p, r.mean_reward_per_step) for p, r in zip(paths, results, strict=True))
    best = max(range(len(scores)), key=lambda i: (scores[i][1], -i))
    return Selection(paths[best], scores, results)
