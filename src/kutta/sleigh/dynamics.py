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

import math

import numba
import numpy as np

from kutta.sleigh.params import SleighParams

#: Column order of a sleigh state array.
STATE_FIELDS = ("u", "omega", "x", "y", "theta")
STATE_SIZE = len(STATE_FIELDS)


#: ``(b, c_u / m, m b, c_w, 1 / (I + m b^2))``: the sleigh's parameters as the equations
#: use them (:func:`equation_coefficients`).
Coefficients = tuple[float, float, float, float, float]


def equation_coefficients(params: SleighParams) -> Coefficients:
    """The combinations of ``(m, I, b, c_u, c_w)`` that eqs. (6)-(10) use."""
    b = params.constraint_distance
    return (
        b,
        params.damping_u / params.mass,
        params.mass * b,
        params.damping_omega,
        1.0 / params.effective_inertia,
    )


@numba.njit(cache=True, inline="always")
def velocity_rates(
    u: float, omega: float, torque: float, coefficients: Coefficients
) -> tuple[float, float]:
    """``(du/dt, domega/dt)`` of one sleigh, eqs. (6) and (7); compiled, scalars.

    du/dt = b omega^2 - (c_u / m) u,
    domega/dt = (tau - m b omega u - c_w omega) / (I + m b^2).

    The one definition of eqs. (6)-(7): the RK4 kernel, :func:`state_derivative`,
    :func:`reduced_velocity_derivative` and the fits of ``kutta.identify`` all evaluate it.
    """
    b, damping_u_per_mass, mass_b, damping_omega, inverse_inertia = coefficients
    du = b * omega * omega - damping_u_per_mass * u
    domega = (torque - mass_b * omega * u - damping_omega * omega) * inverse_inertia
    return du, domega


@numba.njit(cache=True, inline="always")
def rates(
    u: float, omega: float, theta: float, torque: float, coefficients: Coefficients
) -> tuple[float, float, float, float, float]:
    """d(u, omega, x, y, theta)/dt of one sleigh, eqs. (6)-(10); compiled, scalars."""
    du, domega = velocity_rates(u, omega, torque, coefficients)
    b = coefficients[0]
    cos = math.cos(theta)
    sin = math.sin(theta)
    dx = u * cos - omega * b * sin  # eq. (9)
    dy = u * sin + omega * b * cos  # eq. (10)
    return du, domega, dx, dy, omega  # eq. (8): dtheta/dt = omega


@numba.njit(cache=True)
def _rates_kernel(state: np.ndarray, torque: np.ndarray, coefficients: Coefficients) -> np.ndarray:
    """(B, 5) rates of (B, 5) states under (B,) torques, row by row with :func:`rates`."""
    out = np.empty((state.shape[0], STATE_SIZE))
    for i in range(state.shape[0]):
        row = rates(state[i, 0], state[i, 1], state[i, 4], torque[i], coefficients)
        for k in range(STATE_SIZE):
            out[i, k] = row[k]
    return out


def state_derivative(params: SleighParams, state: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """Time derivative of a batch of states, eqs. (6)-(10).

    Args:
        params: sleigh parameters.
        state: (B, 5) float64, columns :data:`STATE_FIELDS`.
        torque: (B,) float64, torque on the body [-].

    Returns:
        (B, 5) float64, d(state)/dt.
    """
    rows = np.ascontiguousarray(state, dtype=np.float64).reshape(-1, STATE_SIZE)
    torques = np.ascontiguousarray(np.broadcast_to(torque, rows.shape[:1]), dtype=np.float64)
    result: np.ndarray = _rates_kernel(rows, torques, equation_coefficients(params))
    return result


def reduced_velocity_derivative(
    params: SleighParams, u: np.ndarray, omega: np.ndarray, torque: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``(du/dt, domega/dt)`` from eqs. (6) and (7) (:func:`velocity_rates`); arrays of any
    common shape."""
    u, omega, torque = np.broadcast_arrays(*(np.asarray(a, np.float64) for a in (u, omega, torque)))
    state = np.zeros((u.size, STATE_SIZE))
    state[:, 0], state[:, 1] = u.ravel(), omega.ravel()
    out = state_derivative(params, state, torque.ravel())
    return out[:, 0].reshape(u.shape), out[:, 1].reshape(u.shape)


def constraint_point(params: SleighParams, state: np.ndarray) -> np.ndarray:
    """(B, 2) world position of the knife edge P, a distance b behind C along X_b."""
    theta = state[:, 4]
    b = params.constraint_distance
    return np.stack([state[:, 2] - b * np.cos(theta), state[:, 3] - b * np.sin(theta)], axis=1)


def kinetic_energy(params: SleighParams, u: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """``m u^2 / 2 + (I + m b^2) omega^2 / 2``, the energy of the power balance."""
    return 0.5 * params.mass * u**2 + 0.5 * params.effective_inertia * omega**2
