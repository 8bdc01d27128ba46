"""The task's episode logic over a batch backend, shared by the single and vector envs."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from kutta import checks
from kutta.envs.backend import Backend
from kutta.envs.disturbances import (
    ActionQueue,
    WrapperSettings,
    noisy_observation,
    randomized_body,
)
from kutta.envs.task import (
    OBSERVATION_FIELDS,
    TaskConfig,
    check_actions,
    envelope_message,
    observation_bounds,
    observe,
    outside_envelope,
    tracking_reward,
    validate_initial_states,
    validate_target_range,
    validate_target_speed,
)
from kutta.errors import ParameterError
from kutta.panel.swimmer import SwimmerParams
from kutta.sleigh import SleighParams
from kutta.sleigh.dynamics import STATE_SIZE

#: Keys accepted in ``reset(options=...)``.
RESET_OPTIONS = ("u_target", "theta_target", "initial_state")


class TaskRunner:
    """Targets, step count, observation and reward of B bodies stepping together.

    With ``isolate_failures`` (the vector environment), a body whose state leaves the
    physical envelope ends its own episode: :meth:`step` reports it terminated, with the
    reason in ``info["failure"]`` and reward 0, and restarts it at rest where it last was
    inside the envelope, while the other bodies run on. Without it (the single
    environment) such a state raises :class:`~kutta.errors.SimulationError`.

    With ``wrappers`` (:class:`~kutta.envs.disturbances.WrapperSettings`) the runner applies
    them to every body, as the single-environment wrappers of :mod:`kutta.envs.wrappers`
    do to one: each body draws from its own generator (given to :meth:`reset`), in their
    order; the noise goes into the observations returned (the reward and ``info`` keep
    the true state), the latency delays the actions given (``info["torque"]`` is the
    applied one), the randomisation draws each body's parameters at every reset
    (``info["body_mass"]``, ...).
    """

    def __init__(
        self,
        backend: Backend,
        config: TaskConfig,
        isolate_failures: bool = False,
        wrappers: WrapperSettings | None = None,
    ) -> None:
        self.backend = backend
        self.config = config
        self.isolate_failures = isolate_failures
        self.wrappers = wrappers
        self._range = config.u_target_range
        size = backend.batch_size
        self.u_target = np.full(size, self._range[0])
        self.theta_target = np.zeros(size)
        self.torque = np.zeros(size)
        self.action_clipped = np.zeros(size, dtype=bool)
        self.steps = 0
        self.failure = np.full(size, "", dtype=object)
        self._observation = np.zeros((size, len(config.observations)), dtype=np.float32)
        self._theta_error = np.zeros(size)
        self._generators: Sequence[np.random.Generator] | None = None
        self._low, self._high = observation_bounds(config.observations)
        self._deviations: np.ndarray | None = None
        self._noise: np.ndarray | None = None
        self._queue: ActionQueue | None = None
        self._ranges: dict[str, tuple[float, float]] = {}
        #: Each body's parameters in this episode (with the randomisation), else None.
        self.body_params: list[SleighParams | SwimmerParams] | None = None
        self._nominal: SleighParams | SwimmerParams | None = None
        if wrappers is not None:
            self._configure(wrappers)

    def _configure(self, wrappers: WrapperSettings) -> None:
        size = self.backend.batch_size
        if wrappers.noise is not None:
            self._deviations = wrappers.noise.deviations(self.config.observations)
            self._noise = np.zeros((size, len(self.config.observations)))
        if wrappers.latency is not None:
            self._queue = ActionQueue(wrappers.latency.steps, (size,))
        if wrappers.randomize is not None:
            nominal = getattr(self.backend, "params", None)
            if not isinstance(nominal, SleighParams | SwimmerParams):
                raise ParameterError("the randomisation needs a sleigh or swimmer backend")
            self._nominal = nominal
            self._ranges = wrappers.randomize.ranges(nominal)
            self.body_params = [nominal] * size

    @property
    def u_target_range(self) -> tuple[float, float]:
        """(low, high) of the uniform draw of u_t at reset; settable (the curriculum)."""
        return self._range

    @u_target_range.setter
    def u_target_range(self, value: tuple[float, float]) -> None:
        self._range = validate_target_range(value)

    @property
    def time(self) -> float:
        """Time since reset [s]."""
        return self.steps * self.config.dt

    def reset(
        self,
        rng: np.random.Generator,
        options: dict[str, Any] | None,
        generators: Sequence[np.random.Generator] | None = None,
    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Start an episode; return (B, n) observations and the info arrays.

        ``generators``: one per body, each drawing that body's u_t and disturbances (as a
        single environment's ``np_random``); required with wrappers. Without them the
        batch draws its u_t from ``rng``.
        """
        options = dict(options or {})
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise ParameterError(
                f"unknown reset option(s) {unknown}; allowed: {', '.join(RESET_OPTIONS)}"
            )
        size = self.backend.batch_size
        if generators is None and self.wrappers is not None:
            raise ParameterError("a task with wrappers needs one generator per body to reset")
        if generators is not None and len(generators) != size:
            raise ParameterError(
                f"reset needs {size} generators (one per body), got {len(generators)}"
            )
        self._generators = generators
        nominal = self._nominal
        if generators is not None and self.body_params is not None and nominal is not None:
            for index, generator in enumerate(generators):  # before u_t: the wrapper's order
                params = randomized_body(nominal, self._ranges, generator)
                self.backend.set_body_params(index, params)
                self.body_params[index] = params
        low, high = self._range
        if generators is None:
            drawn = rng.uniform(low, high, size=size)
        else:
            drawn = np.array([g.uniform(low, high, size=1)[0] for g in generators])
        if options.get("u_target") is None:
            u_target = drawn
        else:
            u_target = self._per_body("u_target", options["u_target"])
        self.u_target = np.array([validate_target_speed(v) for v in u_target])
        theta = options.get("theta_target")
        self.theta_target = (
            np.zeros(size) if theta is None else self._per_body("theta_target", theta)
        )
        self.backend.reset(self._initial_states(options.get("initial_state")))
        self.steps = 0
        self.torque = np.zeros(size)
        self.action_clipped = np.zeros(size, dtype=bool)
        self.failure = np.full(size, "", dtype=object)
        if self._queue is not None:
            self._queue.clear()
        self._update_observation()
        self._draw_noise()
        return self._observed(), self.infos()

    def step(
        self, action: object
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool, dict[str, np.ndarray]]:
        """Apply B actions; return observations, rewards (eq. 13), (B,) terminated (only
        with ``isolate_failures``), truncation and infos."""
        values = check_actions(action, self.backend.batch_size)
        if self._queue is not None:  # checked when given, applied steps later
            values = self._queue.push(values)
        self.action_clipped = np.abs(values) > 1.0
        self.torque = self.config.torque_limit * np.clip(values, -1.0, 1.0)
        size = self.backend.batch_size
        terminated = np.zeros(size, dtype=bool)
        if self.isolate_failures:  # where each body was, to restart a failed one there
            before = np.array(self.backend.kinematics(), dtype=np.float64)
        self.backend.step(self.torque)
        self.steps += 1
        if self.isolate_failures:
            terminated = self._isolate(before)
        self._update_observation()
        u = self.backend.kinematics()[:, 0]
        reward = tracking_reward(u, self.u_target, self._theta_error, self.config.reward)
        reward[terminated] = 0.0
        truncated = self.steps >= self.config.episode_steps
        self._draw_noise()
        return self._observed(), reward, terminated, truncated, self.infos()

    def _isolate(self, before: np.ndarray) -> np.ndarray:
        """(B,) bool: the bodies that left the envelope, each restarted at rest where it was."""
        after = self.backend.kinematics()
        failed = outside_envelope(after)
        self.failure = np.full(len(failed), "", dtype=object)
        for index in np.flatnonzero(failed):
            self.failure[index] = envelope_message(float(after[index, 0]), float(after[index, 1]))
            start = before[index].copy()
            start[:2] = 0.0
            self.backend.reset_body(int(index), start)
        return failed

    def set_targets(self, u_target: object = None, theta_target: object = None) -> np.ndarray:
        """Change the targets mid-episode (path tracking); return the new observations
        (with the sensor noise of this step, not a new draw)."""
        if u_target is not None:
            values = self._per_body("u_target", u_target)
            self.u_target = np.array([validate_target_speed(v) for v in values])
        if theta_target is not None:
            self.theta_target = self._per_body("theta_target", theta_target)
        self._update_observation()
        return self._observed()

    def _draw_noise(self) -> None:
        """This step's sensor noise, one draw per body from its generator."""
        if self._deviations is None or self._generators is None:
            return
        deviations, size = self._deviations, len(self._deviations)
        self._noise = np.stack([deviations * g.standard_normal(size) for g in self._generators])

    def _observed(self) -> np.ndarray:
        """(B, n) float32 observations as the agent sees them (noisy with the noise)."""
        if self._noise is None:
            return self._observation.copy()
        return noisy_observation(self._observation, self._noise, self._low, self._high)

    def infos(self) -> dict[str, np.ndarray]:
        """Info arrays over the batch: pose, torque (and whether the action was clipped),
        time, targets and backend extras."""
        kinematics = self.backend.kinematics()
        size = self.backend.batch_size
        info: dict[str, np.ndarray] = {
            "x": kinematics[:, 2].copy(),
            "y": kinematics[:, 3].copy(),
            "theta": kinematics[:, 4].copy(),
            "u": kinematics[:, 0].copy(),
            "omega": kinematics[:, 1].copy(),
            "torque": self.torque.copy(),
            "action_clipped": self.action_clipped.copy(),
            "time": np.full(size, self.time),
            "u_target": self.u_target.copy(),
            "theta_target": self.theta_target.copy(),
            "theta_error": self._theta_error.copy(),
        }
        if self.isolate_failures:  # why a body's episode ended ("" while it runs)
            info["failure"] = self.failure.copy()
        if self.body_params is not None:  # the randomised bodies of this episode
            for name in self._ranges:
                info[f"body_{name}"] = np.array([getattr(p, name) for p in self.body_params])
        info.update(self.backend.extras())
        return info

    def _update_observation(self) -> None:
        names = self.config.observations
        extras = None
        if names != OBSERVATION_FIELDS:
            extras = self.backend.extra_observations()
            if "previous_torque" in names:  # the torque of the last interval, 0 at reset
                extras = {**extras, "previous_torque": self.torque}
        self._observation, self._theta_error = observe(
            self.backend.kinematics(), self.theta_target, self.u_target, names, extras
        )

    def _per_body(self, name: str, value: object) -> np.ndarray:
        size = self.backend.batch_size
        array = checks.numbers(name, value)
        if array.ndim == 0:
            array = np.full(size, float(array))
        if array.shape != (size,):
            raise ParameterError(f"{name} must be a number or {size} numbers, got {value!r}")
        return checks.finite_array(name, array, (size,))

    def _initial_states(self, value: object) -> np.ndarray:
        size = self.backend.batch_size
        if value is None:
            return np.zeros((size, STATE_SIZE))
        return validate_initial_states(value, size)


class RunnerAccess:
    """What the single and the vector environment expose of their :class:`TaskRunner`."""

    _runner: TaskRunner

    @property
    def backend(self) -> Backend:
        """The dynamics backend."""
        return self._runner.backend

    @property
    def u_target_range(self) -> tuple[float, float]:
        """(low, high) of the uniform draw of u_t at reset; settable (the curriculum)."""
        return self._runner.u_target_range

    @u_target_range.setter
    def u_target_range(self, value: tuple[float, float]) -> None:
        self._runner.u_target_range = value

    def set_u_target_range(self, low: float, high: float) -> None:
        """Set ``u_target_range``; reachable as ``envs.call("set_u_target_range", low, high)``."""
        self.u_target_range = (low, high)
