"""Equations of motion of the dissipative Chaplygin sleigh, paper eqs. (6)-(10).

State of one sleigh, in the order of :data:`STATE_FIELDS` (shape ``(5,)``; a batch of B
sleighs is ``(B, 5)``):

* ``u`` [-]: longitudinal velocity along the body axis X_b (equal at C and at P);
* ``omega`` [-]: yaw rate, counter-clockwise positive;
* ``x``, ``y`` [-]: position of the centre of mass C in the world frame;
* ``theta`` [rad]: heading of X_b from the world X axis, counter-clockwise, not wrapped.

The torque ``tau`` is the reaction wheel's torque on the body, counter-clockwise positive
(``docs/deviations.md`` item 2). The lateral velocity of C in the body frame is fixed by
the knife-edge constraint, ``v = b omega`` (eq. 1).
"""

from __future__ import annotations

import numpy as np

from kutta.sleigh.params import SleighParams

#: Column order of a sleigh state array.
STATE_FIELDS = ("u", "omega", "x", "y", "theta")
STATE_SIZE = len(STATE_FIELDS)


def reduced_velocity_derivative(
    params: SleighParams, u: np.ndarray, omega: np.ndarray, torque: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``(du/dt, domega/dt)`` from eqs. (6) and (7); arrays of any common shape.

    du/dt = b omega^2 - (c_u / m) u,
    domega/dt = (tau - m b omega u - c_w omega) / (I + m b^2).
    """
    b = params.constraint_distance
    du = b * omega**2 - (params.damping_u / params.mass) * u
    domega = (torque - params.mass * b * omega * u - params.damping_omega * omega) / (
        params.effective_inertia
    )
    return du, domega


def state_derivative(params: SleighParams, state: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """Time derivative of a batch of states, eqs. (6)-(10).

    Args:
        params: sleigh parameters.
        state: (B, 5) float64, columns :data:`STATE_FIELDS`.
        torque: (B,) float64, torque on the body [-].

    Returns:
        (B, 5) float64, d(state)/dt.
    """
    u, omega, theta = state[:, 0], state[:, 1], state[:, 4]
    du, domega = reduced_velocity_derivative(params, u, omega, torque)
    b = params.constraint_distance
    cos, sin = np.cos(theta), np.sin(theta)
    dx = u * cos - omega * b * sin  # eq. (9)
    dy = u * sin + omega * b * cos  # eq. (10)
    return np.stack([du, domega, dx, dy, omega], axis=1)  # eq. (8): dtheta/dt = omega


def constraint_point(params: SleighParams, state: np.ndarray) -> np.ndarray:
    """(B, 2) world position of the knife edge P, a distance b behind C along X_b."""
    theta = state[:, 4]
    b = params.constraint_distance
    return np.stack([state[:, 2] - b * np.cos(theta), state[:, 3] - b * np.sin(theta)], axis=1)


def kinetic_energy(params: SleighParams, u: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """``m u^2 / 2 + (I + m b^2) omega^2 / 2``, the energy of the power balance."""
    return 0.5 * params.mass * u**2 + 0.5 * params.effective_inertia * omega**2
