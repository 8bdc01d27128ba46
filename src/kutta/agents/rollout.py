"""Rollouts of an actor on the swimming task: episode specifications in, trajectories out.

The function :func:`rollout` is pure in the sense a process pool needs: it takes the
actor as a state dict of numpy arrays (not a live module), the environment as a
picklable :class:`~kutta.envs.spec.EnvironmentSpec`, and a list of :class:`EpisodeSpec`,
and returns one :class:`Trajectory` per spec, in order. Exploration noise comes from a
generator seeded from each spec (:func:`kutta.agents.exploration.draw_noise`), so a
trajectory does not depend on which other episodes run beside it.

The episodes of a call run in lock step, by one of two loops with the same results:

* the sleigh: :func:`sleigh_rollout`, one compiled (numba) loop over all steps and
  episodes: the actor's forward pass (:func:`~kutta.agents.networks.forward_row`), the
  pre-drawn exploration, the attenuation, the actuation latency, the RK4 substeps
  (:func:`~kutta.sleigh.integrate.rk4_step`), eq. (13) and the observation in the task's
  layout with its pre-drawn sensor noise, writing straight into the trajectories' arrays
  (the attenuation's tanh is the C library's, as :func:`~kutta.agents.networks.libm_tanh`,
  so the trajectories are the environment's, bit for bit);
* the swimmer (and any backend): :func:`env_rollout`, a Python loop stepping the spec's
  Gymnasium vector environment (one body per call for the swimmer).

For the sleigh both loops give the same trajectories, bit for bit
(``tests/unit/agents/test_compiled_rollout.py``), so the compiled loop cannot drift from
the environment users get.

:func:`rollout_episodes` is the rollout layer everything else calls: it cuts the
episodes into chunks whose size does not depend on the executor or its worker count
(10 sleigh episodes as one compiled batch; one swimmer episode per chunk),
so the same episode specifications give the same trajectories, bit for bit, in-process,
on a process pool of any size, or on Ray (:mod:`kutta.parallel`).

An episode may carry a :class:`HeadingSchedule` (the heading curriculum, beyond the paper):
theta_target then changes within the episode. The schedule is data in the specification,
so the trajectory still depends on the specification alone.

The environment's wrappers (``EnvironmentSpec.wrappers``: sensor noise, actuation latency,
randomised bodies; :mod:`kutta.envs.disturbances`) disturb every episode. Each episode
draws them from a generator of its own, seeded :func:`disturbance_seed` of its seed (a
stream apart from its exploration noise), in the order a single wrapped environment
draws them: the episode is the one ``gymnasium.make(..., wrappers=...)`` gives after
``reset(seed=disturbance_seed(seed))``, on either loop. A trajectory's observations are
what the actor saw (noisy with the noise), its actions what the actor chose (applied
``steps`` later with the latency), its rewards and infos the true state's.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np

from kutta import checks
from kutta.agents.exploration import ExplorationSettings, draw_noise, explore
from kutta.agents.networks import (
    StateDict,
    flatten,
    forward_row,
    numpy_forward,
    raw_to_env_action,
)
from kutta.envs.backend import SleighBackend
from kutta.envs.disturbances import draw_episode
from kutta.envs.spec import EnvironmentSpec
from kutta.envs.task import (
    OBSERVATION_FIELDS,
    SPEED_BOUND,
    TASK_OBSERVATIONS,
    YAW_RATE_BOUND,
    action_to_torque,
    observation_bounds,
    observe,
    validate_initial_states,
    validate_target_speed,
)
from kutta.errors import ParameterError, SimulationError
from kutta.parallel.executors import Executor, InProcessExecutor
from kutta.sleigh import SleighParams
from kutta.sleigh.dynamics import STATE_SIZE, equation_coefficients
from kutta.sleigh.integrate import rk4_step

#: Per-step info entries a trajectory keeps, each a (T + 1,) float64 array.
KEPT_INFOS = ("u", "omega", "x", "y", "theta", "theta_error", "u_target")
#: The observation components the compiled sleigh loop computes, in the order of their codes.
SLEIGH_OBSERVATIONS = (*OBSERVATION_FIELDS, *SleighBackend.EXTRA_OBSERVATIONS, *TASK_OBSERVATIONS)
#: Entropy that sets an episode's disturbance stream apart from its exploration stream.
_DISTURBANCE_STREAM = 0x6B7574746121


def disturbance_seed(seed: int) -> int:
    """The seed of an episode's disturbances (its noise and its randomised body), from the
    episode's seed: a generator apart from the one its exploration noise comes from."""
    state = np.random.SeedSequence([int(seed), _DISTURBANCE_STREAM]).generate_state(1, np.uint64)
    return int(state[0] >> np.uint64(1))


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
        observations: (T + 1, n) float32 observations in the task's layout
            (``(u, omega, theta_e, u_t)`` by default) as the actor saw them, first at reset.
        actions: (T, 1) float64 raw actor-output actions chosen (after exploration).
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
    """Run ``episodes`` with the actor in the loop, in lock step; their trajectories in order.

    The sleigh runs through the compiled loop (:func:`sleigh_rollout`), the swimmer (and a
    sleigh in a current) through its vector environment (:func:`env_rollout`); both give
    the same trajectories for the sleigh, bit for bit.

    Args:
        actor: the actor's weights (state dict of float64 numpy arrays).
        environment: the environment of every episode.
        episodes: B episodes, stepped together.

    Returns:
        B trajectories of ``environment.steps`` steps, in the order of ``episodes``.
    """
    if isinstance(environment.params, SleighParams) and environment.current is None:
        return sleigh_rollout(actor, environment, episodes)
    return env_rollout(actor, environment, episodes)


def env_rollout(
    actor: StateDict, environment: EnvironmentSpec, episodes: Sequence[EpisodeSpec]
) -> list[Trajectory]:
    """:func:`rollout` through the Gymnasium vector environment, one Python step at a time.

    The path of the swimmer, and for the sleigh the reference the compiled loop is tested
    against (it is the environment users get).
    """
    if not episodes:
        return []
    batch, steps, limit = len(episodes), environment.steps, environment.torque_limit
    env = environment.make_vector_env(batch)
    layers = flatten(actor)
    targets = heading_targets(episodes, environment)
    seed: int | list[int] = episodes[0].seed
    if environment.wrappers is not None:  # one generator per episode, of its own
        seed = [disturbance_seed(e.seed) for e in episodes]
    observation, info = env.reset(seed=seed, options=_reset_options(episodes, targets))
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
        if np.any(terminated):  # training data never holds a failed body: stop as before
            env.close()
            raise SimulationError(str(info["failure"][int(np.argmax(terminated))]))
        if targets is not None:  # the next step's target: s' is what the next action sees
            observation = env.set_targets(theta_target=targets[t + 1])
        recorder.actions[t], recorder.rewards[t], recorder.torque[t] = raw, reward, info["torque"]
        recorder.terminated[t], recorder.truncated[t] = terminated, truncated
        recorder.record(t + 1, observation, info)
    env.close()
    return recorder.trajectories()


#: Status codes of :func:`_sleigh_kernel`.
_DONE, _LEFT_ENVELOPE, _NON_FINITE_ACTION = 0, 1, 2


def sleigh_rollout(
    actor: StateDict, environment: EnvironmentSpec, episodes: Sequence[EpisodeSpec]
) -> list[Trajectory]:
    """:func:`rollout` of sleigh episodes as one compiled loop over all steps and episodes.

    Does what :func:`env_rollout` does through ``SwimmingVectorEnv`` (reset options checked
    as the environment checks them, eq. (13) rewards, theta_e wrapped to (-pi, pi],
    float32 observations in the task's layout that the actor reads back as float64, the
    heading schedule's targets, the time limit, the wrappers), with the same arithmetic:
    the actor's :func:`forward_row`, the C library's tanh for the attenuation, the sleigh's
    :func:`~kutta.sleigh.integrate.rk4_step`, the noise of
    :func:`~kutta.envs.disturbances.draw_episode` added and clipped as
    :func:`~kutta.envs.disturbances.noisy_observation` does.
    A state leaving the physical envelope raises the environment's
    :class:`~kutta.errors.SimulationError`, a non-finite action its ParameterError.

    Args and returns as :func:`rollout`; ``environment`` must be a sleigh's.
    """
    if not isinstance(environment.params, SleighParams):
        raise ParameterError(f"sleigh_rollout needs a sleigh environment, got {environment!r}")
    if not episodes:
        return []
    batch, steps, task = len(episodes), environment.steps, environment.task
    u_target = checks.finite_array("u_target", [e.u_target for e in episodes], (batch,))
    u_target = np.array([validate_target_speed(v) for v in u_target])
    targets = heading_targets(episodes, environment)
    if targets is None:
        constant = np.array([[e.theta_target for e in episodes]], dtype=np.float64)
        targets = np.repeat(constant, steps + 1, axis=0)
    checks.finite_array("theta_target", targets[0], (batch,))
    initial = validate_initial_states(
        [np.zeros(STATE_SIZE) if e.initial_state is None else e.initial_state for e in episodes],
        batch,
    )
    noises = [draw_noise(e.exploration, e.seed, steps) for e in episodes]
    replace = np.stack([n.replace for n in noises], axis=1)
    replacement = np.stack([n.replacement for n in noises], axis=1)
    additive = np.stack([n.additive for n in noises], axis=1)
    layers = flatten(actor)
    weights = task.reward
    names = task.observations
    layout = np.array([SLEIGH_OBSERVATIONS.index(name) for name in names], dtype=np.int64)
    body_coefficients = None
    noise = np.zeros((batch, 0, len(names)))
    wrappers, queue = environment.wrappers, None
    if wrappers is not None:
        draws = [
            draw_episode(
                wrappers,
                environment.params,
                names,
                task.u_target_range,
                np.random.default_rng(disturbance_seed(e.seed)),
                steps,
            )
            for e in episodes
        ]
        if wrappers.randomize is not None:
            body_coefficients = np.array([equation_coefficients(d.params) for d in draws])  # type: ignore[arg-type]
        if wrappers.noise is not None:
            noise = np.stack([d.noise for d in draws])
        if wrappers.latency is not None and wrappers.latency.steps > 0:
            queue = np.zeros((wrappers.latency.steps, batch))
    low, high = (bound.astype(np.float64) for bound in observation_bounds(names))
    observations = np.zeros((batch, steps + 1, len(names)), dtype=np.float32)
    actions = np.zeros((batch, steps))
    rewards = np.zeros((batch, steps))
    torque = np.zeros((batch, steps))
    kinematics = np.zeros((STATE_SIZE, batch, steps + 1))
    theta_error = np.zeros((batch, steps + 1))
    plain = names == OBSERVATION_FIELDS and noise.shape[1] == 0  # the paper's observation
    status, row = _sleigh_kernel(
        layers.parameters,
        layers.sizes,
        equation_coefficients(environment.params),
        body_coefficients,
        environment.params.constraint_distance,
        task.dt / environment.substeps,
        environment.substeps,
        task.torque_limit,
        weights.as_tuple(),
        initial,
        u_target,
        targets,
        replace,
        replacement,
        additive,
        None if plain else layout,
        noise,
        low,
        high,
        queue,
        observations,
        actions,
        rewards,
        torque,
        kinematics,
        theta_error,
    )
    if status == _NON_FINITE_ACTION:  # the environment's own check and message
        limit = task.torque_limit
        action_to_torque(raw_to_env_action(actions[:, row], limit), limit, batch)
    if status != _DONE:  # the environment's own check and message
        state = kinematics[:, :, row].T.copy()
        extras = {
            "v": environment.params.constraint_distance * state[:, 1],
            "previous_torque": torque[:, row - 1] if row > 0 else np.zeros(batch),
        }
        observe(state, targets[max(row - 1, 0)], u_target, names, extras)
        raise SimulationError(f"the sleigh rollout stopped at step {row} (status {status})")
    time = np.tile(np.arange(steps + 1) * task.dt, (batch, 1))
    terminated = np.zeros((batch, steps), dtype=bool)
    truncated = np.zeros((batch, steps), dtype=bool)
    truncated[:, -1] = True
    infos = dict(zip(("u", "omega", "x", "y", "theta"), kinematics, strict=True))
    infos["theta_error"] = theta_error
    infos["u_target"] = np.repeat(u_target[:, None], steps + 1, axis=1)
    return [
        Trajectory(
            observations=observations[b],
            actions=actions[b, :, None],
            rewards=rewards[b],
            terminated=terminated[b],
            truncated=truncated[b],
            infos={
                **{key: infos[key][b] for key in KEPT_INFOS},
                "time": time[b],
                "torque": torque[b],
            },
        )
        for b in range(batch)
    ]


@numba.njit(cache=True, inline="always")
def _wrap(angle: float) -> float:
    """``angle`` wrapped into (-pi, pi], as :func:`kutta.frames.wrap_angle` computes it."""
    wrapped: float = np.pi - np.mod(np.pi - angle, 2.0 * np.pi)
    return wrapped


@numba.njit(cache=True, inline="always")
def _in_envelope(u: float, w: float, x: float, y: float, th: float) -> bool:
    """The state check of :func:`kutta.envs.task.observe`: finite, |u|, |omega| bounded."""
    finite = (
        math.isfinite(u)
        and math.isfinite(w)
        and math.isfinite(x)
        and math.isfinite(y)
        and math.isfinite(th)
    )
    return finite and abs(u) <= SPEED_BOUND and abs(w) <= YAW_RATE_BOUND


@numba.njit(cache=True, inline="always")
def _write_observation(
    observations: np.ndarray,
    b: int,
    t: int,
    layout: np.ndarray,
    state: tuple[float, float, float, float, float, float],
    noise: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
) -> bool:
    """Row t of body b's observation in the layout (codes of :data:`SLEIGH_OBSERVATIONS`)
    from ``state = (u, omega, theta_e, u_t, b, tau)``, ``b`` the sleigh's constraint
    distance, ``tau`` the torque applied during the last interval (0 at reset), plus the
    noise if there is any (``noise.shape[1] > 0``), clipped to [low, high].

    Returns False if the sway speed ``v = b omega`` left its envelope (as
    :func:`kutta.envs.task.observe` checks it).
    """
    u, w, error, target, arm, previous = state
    for k in range(layout.size):
        code = layout[k]
        if code == 0:
            value = u
        elif code == 1:
            value = w
        elif code == 2:
            value = error
        elif code == 3:
            value = target
        elif code == 5:
            value = previous
        else:
            value = arm * w
            if not abs(value) <= SPEED_BOUND:
                return False
        seen = np.float32(value)
        if noise.shape[1] > 0:  # noisy_observation: float32(clip(seen + noise, low, high))
            total = np.float64(seen) + noise[b, t, k]
            seen = np.float32(min(max(total, low[k]), high[k]))
        observations[b, t, k] = seen
    return True


@numba.njit(cache=True)
def _sleigh_kernel(
    params: np.ndarray,
    sizes: np.ndarray,
    coefficients: tuple[float, float, float, float, float],
    body_coefficients: np.ndarray | None,
    constraint_distance: float,
    h: float,
    substeps: int,
    torque_limit: float,
    reward: tuple[float, float, float, float, float],
    initial: np.ndarray,
    u_target: np.ndarray,
    targets: np.ndarray,
    replace: np.ndarray,
    replacement: np.ndarray,
    additive: np.ndarray,
    layout: np.ndarray | None,
    noise: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    queue: np.ndarray | None,
    observations: np.ndarray,
    actions: np.ndarray,
    rewards: np.ndarray,
    torque: np.ndarray,
    kinematics: np.ndarray,
    theta_error: np.ndarray,
) -> tuple[int, int]:
    """B sleigh episodes of T steps with the actor in the loop, filling the output arrays.

    The paper's task (``layout``, ``body_coefficients`` and ``queue`` None) keeps its own
    lines: numba compiles a separate version for None arguments and drops the other
    branches, so the default loop is the one it was before the layout and the wrappers
    existed.

    Args:
        params, sizes: the actor as :func:`~kutta.agents.networks.flatten` lays it out.
        coefficients: :func:`~kutta.sleigh.dynamics.equation_coefficients` of the sleigh.
        body_coefficients: (B, 5) float64, each body's coefficients (its episode's
            randomised parameters), or None: every body has ``coefficients``.
        constraint_distance: b, for the sway speed ``v = b omega`` (not randomised).
        h, substeps: RK4 step [s] and steps per control interval.
        torque_limit: ``tau_m``.
        reward: eq. (13)'s weights (speed squared, speed absolute, heading squared,
            heading absolute) and kutta's undershoot weight (its term only when > 0).
        initial: (B, 5) float64 states at reset.
        u_target: (B,) float64 target speeds.
        targets: (T + 1, B) float64 theta_target in force from each step on.
        replace, replacement, additive: (T, B) bool, float64, float64 pre-drawn noise.
        layout: (n,) int64 codes of the observation's components (:data:`SLEIGH_OBSERVATIONS`),
            or None: the paper's ``(u, omega, theta_e, u_t)`` without noise.
        noise: (B, T + 1, n) float64 sensor noise of each observation, or (B, 0, n): none
            (read only with a ``layout``).
        low, high: (n,) float64 bounds of the observation space (the noisy clip).
        queue: (k, B) float64 zeros, the FIFO of a latency of k >= 1 steps (a ring, filled
            in place), or None: each action is applied at once.
        observations: (B, T + 1, n) float32 out.
        actions, rewards, torque: (B, T) float64 out (raw actions, eq. 13, torques).
        kinematics: (5, B, T + 1) float64 out, (u, omega, x, y, theta).
        theta_error: (B, T + 1) float64 out, against the target in force during each step.

    Returns:
        ``(status, row)``: :data:`_DONE` and T; or :data:`_LEFT_ENVELOPE` with the row of
        ``kinematics`` (complete for all B) whose state left the envelope; or
        :data:`_NON_FINITE_ACTION` with the step whose action is not finite.
    """
    batch, steps = actions.shape
    width = sizes.max()
    inputs = np.empty(sizes[0])
    current = np.empty(width)
    following = np.empty(width)
    output = np.empty(sizes[sizes.size - 1])
    scaled = np.empty(batch)
    action = np.empty(batch)
    head = 0  # the oldest entry of the latency's queue
    state = initial.copy()
    for b in range(batch):
        u, w, x, y, th = state[b, 0], state[b, 1], state[b, 2], state[b, 3], state[b, 4]
        kinematics[0, b, 0], kinematics[1, b, 0], kinematics[2, b, 0] = u, w, x
        kinematics[3, b, 0], kinematics[4, b, 0] = y, th
    for b in range(batch):
        u, w, x, y, th = state[b, 0], state[b, 1], state[b, 2], state[b, 3], state[b, 4]
        if not _in_envelope(u, w, x, y, th):
            return _LEFT_ENVELOPE, 0
        error = _wrap(targets[0, b] - th)
        theta_error[b, 0] = error
        if layout is None:  # the paper's layout (a branch numba prunes when compiling)
            observations[b, 0, 0], observations[b, 0, 1] = np.float32(u), np.float32(w)
            observations[b, 0, 2] = np.float32(error)
            observations[b, 0, 3] = np.float32(u_target[b])
        else:
            seen = (u, w, error, u_target[b], constraint_distance, 0.0)
            if not _write_observation(observations, b, 0, layout, seen, noise, low, high):
                return _LEFT_ENVELOPE, 0
    for t in range(steps):
        for b in range(batch):
            for k in range(inputs.size):  # the observation as the actor reads it
                inputs[k] = np.float64(observations[b, t, k])
            forward_row(params, sizes, inputs, current, following, output)
            raw = replacement[t, b] if replace[t, b] else output[0] + additive[t, b]
            actions[b, t] = raw
            scaled[b] = raw / torque_limit
        for b in range(batch):  # the C library's tanh, as networks.libm_tanh
            action[b] = math.tanh(scaled[b])
        for b in range(batch):
            if not math.isfinite(action[b]):  # checked when given, as the latency does
                return _NON_FINITE_ACTION, t
        if queue is not None:  # apply the action given `latency` steps ago, queue this one
            for b in range(batch):
                given = action[b]
                action[b] = queue[head, b]
                queue[head, b] = given
            head = (head + 1) % queue.shape[0]
        left = False
        for b in range(batch):
            held = torque_limit * action[b]  # |action| <= 1: the clip changes nothing
            torque[b, t] = held
            u, w, x, y, th = state[b, 0], state[b, 1], state[b, 2], state[b, 3], state[b, 4]
            if body_coefficients is None:  # pruned when compiling, as ``layout``
                for _ in range(substeps):
                    u, w, x, y, th = rk4_step(u, w, x, y, th, held, held, held, h, coefficients)
            else:
                body = body_coefficients[b]
                co = (body[0], body[1], body[2], body[3], body[4])
                for _ in range(substeps):
                    u, w, x, y, th = rk4_step(u, w, x, y, th, held, held, held, h, co)
            state[b, 0], state[b, 1], state[b, 2], state[b, 3], state[b, 4] = u, w, x, y, th
            kinematics[0, b, t + 1], kinematics[1, b, t + 1] = u, w
            kinematics[2, b, t + 1], kinematics[3, b, t + 1] = x, y
            kinematics[4, b, t + 1] = th
            if not _in_envelope(u, w, x, y, th):
                left = True
                continue
            error = _wrap(targets[t, b] - th)
            theta_error[b, t + 1] = error
            speed = u - u_target[b]
            penalty = (
                reward[0] * (speed * speed)
                + reward[1] * abs(speed)
                + reward[2] * (error * error)
                + reward[3] * abs(error)
            )
            if reward[4] > 0.0:  # kutta's undershoot term (tracking_reward's arithmetic)
                penalty = penalty + reward[4] * max(-speed, 0.0)
            rewards[b, t] = -penalty
            if targets[t + 1, b] != targets[t, b]:  # the next step's target (set_targets)
                error = _wrap(targets[t + 1, b] - th)
            if layout is None:
                observations[b, t + 1, 0] = np.float32(u)
                observations[b, t + 1, 1] = np.float32(w)
                observations[b, t + 1, 2] = np.float32(error)
                observations[b, t + 1, 3] = np.float32(u_target[b])
            else:
                seen = (u, w, error, u_target[b], constraint_distance, held)
                if not _write_observation(observations, b, t + 1, layout, seen, noise, low, high):
                    left = True
        if left:
            return _LEFT_ENVELOPE, t + 1
    return _DONE, steps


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
        self.observations = np.zeros((steps + 1, batch, observation.shape[1]), dtype=np.float32)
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


#: Sleigh episodes per chunk: one compiled batch (:func:`sleigh_rollout`) of this many.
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
