"""An ambient current: a uniform water velocity in the world frame, for disturbance rejection.

In a uniform stream the potential flow, and so the fluid force and moment, depend only on
the body's velocity relative to the water (Galilean invariance), and the linear
dissipation acts on that relative velocity too. So a body in a steady current is simulated
exactly in the frame moving with the water (still water, the backend as it is), and its
position over ground is the water-frame position plus the water's displacement. This is
what :class:`CurrentBackend` does for any backend (the swimmer and the sleigh): the
observation's ``u`` (and ``v``) are speeds through the water, ``x``, ``y`` in ``info`` are
over ground, and the wake drifts with the water.

A slowly varying current (:attr:`Current.period` with a speed or direction amplitude) is
simulated the same way, which neglects the inertial force of the water's acceleration on
the body (its displaced and added mass times ``dU/dt``): an approximation, good while
``|dU/dt|`` is small (docs/deviations.md). Beyond the paper, which swims in still water.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from kutta import checks
from kutta.envs.backend import Backend
from kutta.errors import ParameterError

#: Largest current speed accepted [BL/s] (the task's speeds are a few BL/s).
CURRENT_SPEED_MAX = 10.0


@dataclass(frozen=True)
class Current:
    """A uniform water velocity, world frame, optionally varying sinusoidally in time.

    ``U(t) = s(t) (cos a(t), sin a(t))`` with
    ``s(t) = |U0| (1 + speed_amplitude sin(2 pi t / period))`` and
    ``a(t) = atan2(U0_y, U0_x) + direction_amplitude sin(2 pi t / period)``, t from reset.

    Attributes:
        velocity: ``U0 = (U_x, U_y)`` [BL/s], world frame; ``|U0| <= 10``.
        speed_amplitude: relative amplitude of the speed's variation, in [0, 1) [-].
        direction_amplitude: amplitude of the direction's variation, in [0, pi] [rad].
        period: period of the variation [s], > 0; only used when an amplitude is not 0.
    """

    velocity: tuple[float, float] = (0.0, 0.0)
    speed_amplitude: float = 0.0
    direction_amplitude: float = 0.0
    period: float = 60.0

    def __post_init__(self) -> None:
        values = checks.numbers("current.velocity", self.velocity).reshape(-1)
        if values.shape != (2,) or not np.all(np.isfinite(values)):
            raise ParameterError(
                f"current.velocity must be two finite numbers (U_x, U_y) [BL/s], "
                f"got {self.velocity!r}"
            )
        if math.hypot(*values) > CURRENT_SPEED_MAX:
            raise ParameterError(
                f"current.velocity must have a speed <= {CURRENT_SPEED_MAX} BL/s, "
                f"got {values.tolist()}"
            )
        object.__setattr__(self, "velocity", (float(values[0]), float(values[1])))
        speed = checks.non_negative("current.speed_amplitude", self.speed_amplitude)
        if speed >= 1.0:
            raise ParameterError(f"current.speed_amplitude must be in [0, 1), got {speed!r}")
        direction = checks.non_negative("current.direction_amplitude", self.direction_amplitude)
        if direction > math.pi:
            raise ParameterError(
                f"current.direction_amplitude must be in [0, pi] rad, got {direction!r}"
            )
        object.__setattr__(self, "speed_amplitude", speed)
        object.__setattr__(self, "direction_amplitude", direction)
        object.__setattr__(self, "period", checks.positive("current.period", self.period))

    @property
    def steady(self) -> bool:
        """True when the current does not vary in time."""
        return self.speed_amplitude == 0.0 and self.direction_amplitude == 0.0

    def at(self, time: float) -> np.ndarray:
        """(2,) water velocity at ``time`` [s] after reset, world frame [BL/s]."""
        if self.steady:
            return np.array(self.velocity)
        phase = math.sin(2.0 * math.pi * time / self.period)
        speed = math.hypot(*self.velocity) * (1.0 + self.speed_amplitude * phase)
        angle = math.atan2(self.velocity[1], self.velocity[0]) + self.direction_amplitude * phase
        return np.array([speed * math.cos(angle), speed * math.sin(angle)])

    def displacement(self, start: float, dt: float) -> np.ndarray:
        """(2,) water displacement over [start, start + dt] [BL]: exact for a steady current,
        Simpson's rule otherwise."""
        if self.steady:
            return dt * np.array(self.velocity)
        middle = self.at(start + 0.5 * dt)
        return np.asarray(dt / 6.0 * (self.at(start) + 4.0 * middle + self.at(start + dt)))

    @classmethod
    def resolve(cls, value: object) -> Current | None:
        """A :class:`Current` from itself, ``None`` (no current), ``(U_x, U_y)`` or a
        mapping of its fields (``velocity``, ``speed_amplitude``, ...)."""
        if value is None or isinstance(value, Current):
            return value
        if isinstance(value, Mapping):
            known = ("velocity", "speed_amplitude", "direction_amplitude", "period")
            checks.known_keys("current setting(s)", value, known)
            velocity = value.get("velocity", (0.0, 0.0))
            rest = {key: v for key, v in value.items() if key != "velocity"}
            return cls(tuple(velocity) if isinstance(velocity, Sequence) else velocity, **rest)
        if isinstance(value, Sequence) and not isinstance(value, str):
            return cls(tuple(value))
        raise ParameterError(
            "current must be None, (U_x, U_y) [BL/s], a mapping of Current fields or a "
            f"Current, got {value!r}"
        )


class CurrentBackend:
    """Any backend in a uniform current: the inner backend runs in the water's frame.

    Kinematics report ``u``, ``omega`` through the water and ``x``, ``y`` over ground;
    ``info`` adds the water velocity ``current_x``, ``current_y`` [BL/s].
    """

    def __init__(self, inner: Backend, current: Current) -> None:
        self.inner = inner
        self.current = current
        self.batch_size = inner.batch_size
        self.dt = inner.dt
        self._offset = np.zeros(2)
        self._time = 0.0

    def __getattr__(self, name: str) -> object:  # params, swimmers, EXTRA_OBSERVATIONS
        if name == "inner":
            raise AttributeError(name)
        return getattr(self.inner, name)

    def reset(self, initial_states: np.ndarray) -> None:
        self.inner.reset(initial_states)
        self._offset = np.zeros(2)
        self._time = 0.0

    def reset_body(self, index: int, state: np.ndarray) -> None:
        inner = np.array(state, dtype=np.float64)
        inner[2:4] -= self._offset  # the inner backend's positions are in the water's frame
        self.inner.reset_body(index, inner)

    def step(self, torque: np.ndarray) -> None:
        self.inner.step(torque)
        self._offset = self._offset + self.current.displacement(self._time, self.dt)
        self._time += self.dt

    def kinematics(self) -> np.ndarray:
        state = np.array(self.inner.kinematics(), dtype=np.float64)
        state[:, 2:4] += self._offset
        return state

    def extras(self) -> dict[str, np.ndarray]:
        water = self.current.at(self._time)
        extras = dict(self.inner.extras())
        extras["current_x"] = np.full(self.batch_size, water[0])
        extras["current_y"] = np.full(self.batch_size, water[1])
        return extras

    def extra_observations(self) -> dict[str, np.ndarray]:
        return self.inner.extra_observations()

    def set_params(self, params: object) -> None:
        self.inner.set_params(params)

    def set_body_params(self, index: int, params: object) -> None:
        self.inner.set_body_params(index, params)

    def outline(self, index: int) -> np.ndarray:
        return np.asarray(self.inner.outline(index) + self._offset)

    def wake(self, index: int) -> tuple[np.ndarray, np.ndarray] | None:
        wake = self.inner.wake(index)
        if wake is None:
            return None
        positions, circulations = wake
        return positions + self._offset, circulations
