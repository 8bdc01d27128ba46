"""The swimming task, written once for every backend: observation, reward, targets.

The task is the paper's regulation problem (eqs. 13-14): swim at the target speed ``u_t``
while holding the heading ``theta_target``. It knows nothing of the dynamics; a backend
(the Chaplygin sleigh, the panel-method swimmer) supplies ``(u, omega, x, y, theta)``.

Observation, float32, shape (4,) (or (B, 4) for a batch), in this order:

=====  ============  =========================================  ======================
index  name          meaning                                    bounds
=====  ============  =========================================  ======================
0      ``u``         longitudinal speed [BL/s]                  :data:`SPEED_BOUND`
1      ``omega``     yaw rate [rad/s]                           :data:`YAW_RATE_BOUND`
2      ``theta_e``   ``wrap(theta_target - theta)`` [rad]       [-pi, pi]
3      ``u_t``       target speed [BL/s]                        [0, :data:`TARGET_SPEED_MAX`]
=====  ============  =========================================  ======================

``TaskConfig.observations`` may choose other components by name, in any order, from
:data:`OBSERVATION_NAMES`: the four above and the extras ``v`` (sway velocity of the centre
of mass [BL/s]; on the sleigh ``b omega``, its knife-edge constraint), ``force_x``,
``force_y`` (fluid force, body frame [mass BL/s^2]) and ``moment`` (fluid moment about the
centre of mass [mass BL^2/s^2]; the swimmer only), and, on every backend, the task's own
``previous_torque`` (the torque applied during the last control interval, ``tau_m`` times the
clipped action [-]; 0 at reset). Beyond the paper: its observation is the default four.

The speed and yaw-rate bounds are a physical envelope far beyond what a torque of at most
``tau_m = 4`` reaches on either backend; a state outside them means the simulation has
gone wrong, and the environment raises :class:`~kutta.errors.SimulationError` rather than
hand a learner a clipped or non-finite observation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from kutta import checks
from kutta.errors import ParameterError, SimulationError
from kutta.frames import wrap_angle

#: Bound on |u| in the observation space [BL/s].
SPEED_BOUND = 100.0
#: Bound on |omega| in the observation space [rad/s].
YAW_RATE_BOUND = 100.0
#: Largest target speed the task accepts [BL/s].
TARGET_SPEED_MAX = 10.0
#: Bound on the fluid force and moment components of the observation (an envelope).
FORCE_BOUND = 1e4
#: Observation names, in order: the paper's observation, the default.
OBSERVATION_FIELDS = ("u", "omega", "theta_e", "u_t")
#: Observation components a backend may add (:meth:`Backend.extra_observations`).
EXTRA_OBSERVATIONS = ("v", "force_x", "force_y", "moment")
#: Observation components the task itself keeps, on every backend: the torque applied during
#: the last control interval (0 at reset).
TASK_OBSERVATIONS = ("previous_torque",)
#: Bound on the previous torque in the observation (an envelope: |tau| <= tau_m).
TORQUE_BOUND = 1e3
#: Every observation component a task may ask for, with its (low, high) bounds.
OBSERVATION_BOUNDS: dict[str, tuple[float, float]] = {
    "u": (-SPEED_BOUND, SPEED_BOUND),
    "omega": (-YAW_RATE_BOUND, YAW_RATE_BOUND),
    "theta_e": (-math.pi, math.pi),
    "u_t": (0.0, TARGET_SPEED_MAX),
    "v": (-SPEED_BOUND, SPEED_BOUND),
    "force_x": (-FORCE_BOUND, FORCE_BOUND),
    "force_y": (-FORCE_BOUND, FORCE_BOUND),
    "moment": (-FORCE_BOUND, FORCE_BOUND),
    "previous_torque": (-TORQUE_BOUND, TORQUE_BOUND),
}
OBSERVATION_NAMES = tuple(OBSERVATION_BOUNDS)
#: The unit of each observation component ("mass" is the body's mass unit).
OBSERVATION_UNITS: dict[str, str] = {
    "u": "BL/s",
    "omega": "rad/s",
    "theta_e": "rad",
    "u_t": "BL/s",
    "v": "BL/s",
    "force_x": "mass BL/s^2",
    "force_y": "mass BL/s^2",
    "moment": "mass BL^2/s^2",
    "previous_torque": "-",
}

OBSERVATION_LOW = np.array([-SPEED_BOUND, -YAW_RATE_BOUND, -math.pi, 0.0], dtype=np.float32)
OBSERVATION_HIGH = np.array(
    [SPEED_BOUND, YAW_RATE_BOUND, math.pi, TARGET_SPEED_MAX], dtype=np.float32
)


#: Names of the reward's weights (:class:`RewardWeights`), in the order of its fields.
REWARD_WEIGHTS = (
    "speed_squared",
    "speed_absolute",
    "heading_squared",
    "heading_absolute",
    "speed_undershoot",
)


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward, paper eq. (13), and kutta's undershoot term.

    r = -w_us (u - u_t)^2 - w_ua |u - u_t| - w_hs theta_e^2 - w_ha |theta_e|
    - w_uu max(u_t - u, 0).

    The last term (``speed_undershoot``, beyond the paper: deviations 45) charges a speed
    below the target once more, so that the trade of eq. (13) between speed and heading
    no longer settles below u_t; its default 0 leaves the paper's reward, bit for bit.
    """

    speed_squared: float = 1.0
    speed_absolute: float = 0.2
    heading_squared: float = 0.5
    heading_absolute: float = 0.1
    speed_undershoot: float = 0.0

    def __post_init__(self) -> None:
        for name in REWARD_WEIGHTS:
            value = checks.non_negative(f"reward.{name}", getattr(self, name))
            object.__setattr__(self, name, value)

    def as_tuple(self) -> tuple[float, float, float, float, float]:
        """The weights in the order of :data:`REWARD_WEIGHTS` (the compiled loops' layout)."""
        return (
            self.speed_squared,
            self.speed_absolute,
            self.heading_squared,
            self.heading_absolute,
            self.speed_undershoot,
        )

    @classmethod
    def resolve(cls, value: object) -> RewardWeights:
        """A :class:`RewardWeights`, or one from a mapping of its field names."""
        if isinstance(value, RewardWeights):
            return value
        if isinstance(value, Mapping):
            checks.known_keys("reward weight(s)", value, REWARD_WEIGHTS)
            return cls(**value)
        raise ParameterError(
            f"reward must be a RewardWeights or a mapping of its weights, got {value!r}"
        )


@dataclass(frozen=True)
class TaskConfig:
    """Settings of the task shared by every backend.

    Attributes:
        dt: control interval [s]; the paper's 0.1.
        episode_seconds: episode length [s]; the episode is truncated after
            ``round(episode_seconds / dt)`` steps (the paper's 100 s, 1000 steps).
        torque_limit: ``tau_m`` [-]; torque = ``torque_limit * action`` (deviations 6).
        u_target_range: (low, high) target speeds drawn uniformly at reset when the reset
            options give none; the curriculum widens it (a point (1, 1) at first).
        reward: weights of eq. (13): a :class:`RewardWeights` or a mapping of its fields
            (``speed_squared``, ``speed_absolute``, ``heading_squared``,
            ``heading_absolute``, and kutta's ``speed_undershoot``; each >= 0).
        observations: names of the observation's components, in order, from
            :data:`OBSERVATION_NAMES`; the paper's four by default.
    """

    dt: float = 0.1
    episode_seconds: float = 100.0
    torque_limit: float = 4.0
    u_target_range: tuple[float, float] = (1.0, 1.0)
    reward: RewardWeights = field(default_factory=RewardWeights)
    observations: tuple[str, ...] = OBSERVATION_FIELDS

    def __post_init__(self) -> None:
        object.__setattr__(self, "reward", RewardWeights.resolve(self.reward))
        object.__setattr__(self, "observations", validate_observations(self.observations))
        object.__setattr__(self, "dt", checks.positive("dt", self.dt))
        seconds = checks.positive("episode_seconds", self.episode_seconds)
        object.__setattr__(self, "episode_seconds", seconds)
        if round(seconds / self.dt) < 1:
            raise ParameterError(
                f"episode_seconds must be at least one dt ({self.dt}), got {seconds!r}"
            )
        object.__setattr__(self, "torque_limit", checks.positive("torque_limit", self.torque_limit))
        object.__setattr__(self, "u_target_range", validate_target_range(self.u_target_range))

    @property
    def episode_steps(self) -> int:
        """Control steps per episode."""
        return round(self.episode_seconds / self.dt)


def validate_observations(value: object) -> tuple[str, ...]:
    """Check a sequence of observation names against :data:`OBSERVATION_NAMES`."""
    if isinstance(value, str) or not isinstance(value, tuple | list) or not value:
        raise ParameterError(
            f"observations must be a non-empty list of names from {OBSERVATION_NAMES}, "
            f"got {value!r}"
        )
    names = tuple(value)
    unknown = [name for name in names if name not in OBSERVATION_BOUNDS]
    if unknown:
        raise ParameterError(
            f"unknown observation(s) {unknown}; allowed: {', '.join(OBSERVATION_NAMES)}"
        )
    if len(set(names)) != len(names):
        raise ParameterError(f"observations must not repeat a name, got {list(names)}")
    return names


def observation_bounds(names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) float32 bounds of an observation of the components ``names``."""
    if names == OBSERVATION_FIELDS:
        return OBSERVATION_LOW, OBSERVATION_HIGH
    low = np.array([OBSERVATION_BOUNDS[name][0] for name in names], dtype=np.float32)
    high = np.array([OBSERVATION_BOUNDS[name][1] for name in names], dtype=np.float32)
    return low, high


def validate_target_range(value: object) -> tuple[float, float]:
    """Check a ``(low, high)`` target-speed range against [0, :data:`TARGET_SPEED_MAX`]."""
    low, high = checks.interval("u_target_range", value)
    if low < 0.0 or high > TARGET_SPEED_MAX:
        raise ParameterError(
            f"u_target_range must lie within [0, {TARGET_SPEED_MAX}], got ({low}, {high})"
        )
    return low, high


def validate_target_speed(value: object) -> float:
    """Check one target speed ``u_t`` [BL/s] against [0, :data:`TARGET_SPEED_MAX`]."""
    speed = checks.finite("u_target", value)
    if not 0.0 <= speed <= TARGET_SPEED_MAX:
        raise ParameterError(f"u_target must lie within [0, {TARGET_SPEED_MAX}], got {speed!r}")
    return speed


def validate_initial_states(value: object, batch: int) -> np.ndarray:
    """(B, 5) float64 starting states (u, omega, x, y, theta) from one state or B of them.

    Refused (ParameterError naming ``initial_state``): what is not numbers, the wrong shape,
    non-finite values and a start outside the physical envelope.
    """
    name = "initial_state (u, omega, x, y, theta)"
    array = checks.numbers(name, value)
    if array.shape == (5,):
        array = np.tile(array, (batch, 1))
    states = checks.finite_array(name, array, (batch, 5))
    if np.any(np.abs(states[:, 0]) > SPEED_BOUND) or np.any(np.abs(states[:, 1]) > YAW_RATE_BOUND):
        raise ParameterError(
            f"{name} must start inside the physical envelope (|u| <= {SPEED_BOUND}, "
            f"|omega| <= {YAW_RATE_BOUND}), got {states.tolist()}"
        )
    return states


#: The task's defaults: the paper's dt, episode length, tau_m and reward weights.
DEFAULT_TASK = TaskConfig()


def tracking_reward(
    u: np.ndarray | float,
    u_target: np.ndarray | float,
    theta_error: np.ndarray | float,
    weights: RewardWeights,
) -> np.ndarray:
    """Reward of paper eq. (13), elementwise over arrays of any common shape.

    With ``weights.speed_undershoot > 0`` it adds ``-w_uu max(u_t - u, 0)``; at 0 (the
    paper's reward) the term is not computed at all, so eq. (13) is what it always was.
    """
    speed_error = np.asarray(u, dtype=np.float64) - u_target
    heading = np.asarray(theta_error, dtype=np.float64)
    penalty = (
        weights.speed_squared * speed_error**2
        + weights.speed_absolute * np.abs(speed_error)
        + weights.heading_squared * heading**2
        + weights.heading_absolute * np.abs(heading)
    )
    if weights.speed_undershoot > 0.0:
        penalty = penalty + weights.speed_undershoot * np.maximum(-speed_error, 0.0)
    reward: np.ndarray = -penalty
    return reward


def envelope_message(u: float, omega: float) -> str:
    """What went wrong when a body's (u, omega) left the physical envelope."""
    return (
        f"state left the physical envelope (|u| <= {SPEED_BOUND}, |omega| <= "
        f"{YAW_RATE_BOUND}, finite): u = {u!r}, omega = {omega!r}"
    )


def outside_envelope(kinematics: np.ndarray) -> np.ndarray:
    """(B,) bool: which bodies' (B, 5) kinematics are non-finite or beyond the bounds."""
    u, omega = kinematics[:, 0], kinematics[:, 1]
    finite = np.all(np.isfinite(kinematics), axis=1)
    with np.errstate(invalid="ignore"):
        inside = (np.abs(u) <= SPEED_BOUND) & (np.abs(omega) <= YAW_RATE_BOUND)
    bad: np.ndarray = ~(finite & inside)
    return bad


def observe(
    kinematics: np.ndarray,
    theta_target: np.ndarray,
    u_target: np.ndarray,
    names: tuple[str, ...] = OBSERVATION_FIELDS,
    extras: Mapping[str, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Observation of a batch from its kinematics.

    Args:
        kinematics: (B, 5) float64, columns (u, omega, x, y, theta).
        theta_target: (B,) float64 target heading [rad].
        u_target: (B,) float64 target speed [BL/s].
        names: the observation's components (:data:`OBSERVATION_NAMES`).
        extras: (B,) arrays of the components of :data:`EXTRA_OBSERVATIONS` and
            :data:`TASK_OBSERVATIONS` in ``names``.

    Returns:
        ``(observation, theta_error)``: (B, len(names)) float32 and (B,) float64.

    Raises:
        SimulationError: if a state is non-finite or outside the observation bounds.
    """
    u, omega = kinematics[:, 0], kinematics[:, 1]
    if not (
        np.all(np.isfinite(kinematics))
        and np.all(np.abs(u) <= SPEED_BOUND)
        and np.all(np.abs(omega) <= YAW_RATE_BOUND)
    ):
        bad = int(
            np.argmax(
                ~np.isfinite(u)
                | (np.abs(u) > SPEED_BOUND)
                | ~np.isfinite(omega)
                | (np.abs(omega) > YAW_RATE_BOUND)
            )
        )
        raise SimulationError(envelope_message(float(u[bad]), float(omega[bad])))
    theta_error = wrap_angle(theta_target - kinematics[:, 4])
    if names == OBSERVATION_FIELDS:
        observation = np.stack([u, omega, theta_error, u_target], axis=1).astype(np.float32)
        return observation, theta_error
    columns = {"u": u, "omega": omega, "theta_e": theta_error, "u_t": u_target}
    for name in names:
        if name in columns:
            continue
        value = np.asarray((extras or {})[name], dtype=np.float64)
        low, high = OBSERVATION_BOUNDS[name]
        if not np.all(np.isfinite(value) & (value >= low) & (value <= high)):
            raise SimulationError(
                f"observation {name} left its envelope [{low}, {high}]: {value.tolist()}"
            )
        columns[name] = value
    observation = np.stack([columns[name] for name in names], axis=1).astype(np.float32)
    return observation, theta_error


def action_to_torque(action: object, torque_limit: float, batch: int) -> np.ndarray:
    """Check a batch of actions, clip them to [-1, 1] and scale them to torques.

    Actions outside the box are clipped, as Gymnasium's continuous-control environments
    do; what is not a finite number (None, strings, booleans, NaN) is refused.

    Args:
        action: array-like of B actions (shape (B,), (B, 1) or, for B = 1, (1,) or scalar).
        torque_limit: ``tau_m``.
        batch: expected B.

    Returns:
        (B,) float64 torques ``tau_m * clip(action, -1, 1)``.
    """
    torques: np.ndarray = torque_limit * np.clip(check_actions(action, batch), -1.0, 1.0)
    return torques


def check_actions(action: object, batch: int) -> np.ndarray:
    """(B,) float64 actions as given (not clipped); ParameterError unless B finite numbers."""
    values = checks.numbers("action", action).reshape(-1)
    if values.size != batch:
        raise ParameterError(f"action must hold {batch} value(s) in [-1, 1], got {values.size}")
    if not np.all(np.isfinite(values)):
        raise ParameterError(f"action must be finite, got {values.tolist()}")
    return values
