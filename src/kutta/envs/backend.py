"""The interface between the task and a dynamics backend, and the sleigh backend.

A backend advances a batch of B bodies by one control interval with the torque held, and
reports their kinematics. The task (:mod:`kutta.envs.task`) does everything else.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from kutta import checks
from kutta.errors import ParameterError
from kutta.frames import to_world
from kutta.sleigh import DEFAULT_SUBSTEPS, SleighParams, advance
from kutta.sleigh.dynamics import STATE_SIZE


class Backend(Protocol):
    """Dynamics of a batch of B swimming bodies."""

    #: B, the number of bodies advanced together.
    batch_size: int
    #: Control interval [s].
    dt: float

    def reset(self, initial_states: np.ndarray) -> None:
        """Start every body from (B, 5) states (u, omega, x, y, theta); clear any history."""

    def step(self, torque: np.ndarray) -> None:
        """Advance every body by one control interval under (B,) torques held constant."""

    def reset_body(self, index: int, state: np.ndarray) -> None:
        """Restart body ``index`` alone from the (5,) state (u, omega, x, y, theta)."""

    def kinematics(self) -> np.ndarray:
        """(B, 5) float64 current (u, omega, x, y, theta): body-frame speed and yaw rate,
        world-frame position [BL] and heading [rad]."""

    def extras(self) -> dict[str, np.ndarray]:
        """Backend-specific info entries, each a (B,) or (B, k) array (forces, wake size)."""

    def extra_observations(self) -> dict[str, np.ndarray]:
        """(B,) arrays of the observation extras this backend has (a subset of
        :data:`~kutta.envs.task.EXTRA_OBSERVATIONS`, named as there)."""

    def set_params(self, params: object) -> None:
        """Take new body parameters (same type) for the next episode; call before reset."""

    def set_body_params(self, index: int, params: object) -> None:
        """Take new parameters (same type) for body ``index`` alone (per-body
        randomisation); call before reset."""

    def outline(self, index: int) -> np.ndarray:
        """(K, 2) float64 outline of body ``index`` in the world frame [BL], for rendering."""

    def wake(self, index: int) -> tuple[np.ndarray, np.ndarray] | None:
        """World positions (M, 2) and circulations (M,) of body ``index``'s wake, if any."""


def foil_outline(points: int = 40, thickness: float = 0.18) -> np.ndarray:
    """(2 points - 2, 2) outline of a symmetric NACA-like foil of chord 1, nose at x = 0.5.

    Used to draw bodies that have no geometry of their own (the sleigh).
    """
    beta = np.linspace(0.0, np.pi, points)
    xc = 0.5 * (1.0 - np.cos(beta))
    half = (
        5.0
        * thickness
        * (0.2969 * np.sqrt(xc) - 0.1260 * xc - 0.3516 * xc**2 + 0.2843 * xc**3 - 0.1036 * xc**4)
    )
    upper = np.stack([0.5 - xc, half], axis=1)
    lower = np.stack([0.5 - xc[::-1], -half[::-1]], axis=1)
    return np.concatenate([upper, lower[1:-1]])


class SleighBackend:
    """B Chaplygin sleighs advanced together by the batched RK4 of :mod:`kutta.sleigh`."""

    #: Observation extras the sleigh has: its sway velocity v = b omega (no fluid force).
    EXTRA_OBSERVATIONS = ("v",)

    def __init__(
        self, params: SleighParams, batch_size: int, dt: float, substeps: int = DEFAULT_SUBSTEPS
    ) -> None:
        self.params = params
        self.batch_size = checks.positive_int("batch_size", batch_size)
        self.dt = checks.positive("dt", dt)
        self.substeps = checks.positive_int("substeps", substeps)
        self._state = np.zeros((self.batch_size, STATE_SIZE))
        self._outline = foil_outline()
        #: Each body's parameters when they differ (:meth:`set_body_params`), else None.
        self._body_params: list[SleighParams] | None = None

    def reset(self, initial_states: np.ndarray) -> None:
        self._state = np.array(initial_states, dtype=np.float64).reshape(
            self.batch_size, STATE_SIZE
        )

    def step(self, torque: np.ndarray) -> None:
        if self._body_params is None:
            self._state = advance(self.params, self._state, torque, self.dt, self.substeps)
            return
        torques = np.asarray(torque, dtype=np.float64).reshape(self.batch_size)
        rows = [  # one body at a time: each row's arithmetic is the batch's
            advance(params, self._state[i : i + 1], torques[i : i + 1], self.dt, self.substeps)
            for i, params in enumerate(self._body_params)
        ]
        self._state = np.concatenate(rows)

    def reset_body(self, index: int, state: np.ndarray) -> None:
        self._state = self._state.copy()
        self._state[index] = state

    def kinematics(self) -> np.ndarray:
        return self._state

    def extras(self) -> dict[str, np.ndarray]:
        return {}

    def extra_observations(self) -> dict[str, np.ndarray]:
        # The knife-edge constraint fixes the sway velocity of C: v = b omega (eq. 1).
        return {"v": self.params.constraint_distance * self._state[:, 1]}

    def set_params(self, params: object) -> None:
        if not isinstance(params, SleighParams):
            raise ParameterError(f"params must be a SleighParams, got {params!r}")
        self.params = params
        self._body_params = None

    def set_body_params(self, index: int, params: object) -> None:
        if not isinstance(params, SleighParams):
            raise ParameterError(f"params must be a SleighParams, got {params!r}")
        if self._body_params is None:
            self._body_params = [self.params] * self.batch_size
        self._body_params[index] = params

    def outline(self, index: int) -> np.ndarray:
        _, _, x, y, theta = self._state[index]
        return to_world(self._outline, np.array([x, y]), float(theta))

    def wake(self, index: int) -> tuple[np.ndarray, np.ndarray] | None:
        return None
