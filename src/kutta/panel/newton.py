"""The free body's implicit step in one compiled call: Newton's method on its equations.

The body's equations at the end of a step (BDF2 in the velocity V = (u, v, omega), body
frame; :class:`kutta.panel.swimmer.Swimmer`) are

    M (rate V - history) + C V - (m omega v + F_x, -m omega u + F_y, moment + tau) = 0,

with M and C the mass and damping diagonals and (F_x, F_y, moment) the fluid loads of the
step's system at V (:func:`kutta.panel.pressure.evaluate_step`), whose added-mass part makes
the coupling implicit. :func:`solve_body` iterates Newton's method with a finite-difference
Jacobian, refreshed at iteration :data:`FRESH_JACOBIAN` and otherwise updated by Broyden's
rule, starting from the Jacobian of the step before when it is given: the same iteration the
swimmer ran in Python, in one call instead of a few dozen.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from kutta.panel.pressure import evaluate_step

#: Relative step of the finite-difference Jacobian (of max(1, |V_k|)).
FD_STEP = 1e-7
#: The iteration at which the Jacobian is recomputed by finite differences.
FRESH_JACOBIAN = 8
#: Outcomes of :func:`solve_body`.
CONVERGED, NOT_CONVERGED, NON_FINITE = 0, 1, 2
#: What :meth:`kutta.panel.solver.StepSystem.kernel_arguments` returns: the step's arrays of
#: :func:`kutta.panel.pressure.evaluate_step` after the velocity, in its order.
SystemArguments = tuple[
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    float,
    np.ndarray,
    np.ndarray,
    float,
    np.ndarray,
    np.ndarray,
    int,
]
#: The body's side: mass and damping diagonals (3,), m, tau, BDF2 rate, BDF2 history (3,).
BodyArguments = tuple[np.ndarray, np.ndarray, float, float, float, np.ndarray]


@numba.njit(cache=True)
def _solve3(matrix: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """matrix^-1 rhs of a 3 x 3 system by its adjugate; NaNs if it is singular."""
    a, b, c = matrix[0, 0], matrix[0, 1], matrix[0, 2]
    d, e, f = matrix[1, 0], matrix[1, 1], matrix[1, 2]
    g, h, i = matrix[2, 0], matrix[2, 1], matrix[2, 2]
    r0, r1, r2 = rhs[0], rhs[1], rhs[2]
    det = a * (e * i - f * h) + b * (f * g - d * i) + c * (d * h - e * g)
    solution = np.empty(3)
    if det == 0.0 or not math.isfinite(det):
        solution[:] = math.nan
        return solution
    solution[0] = ((e * i - f * h) * r0 + (c * h - b * i) * r1 + (b * f - c * e) * r2) / det
    solution[1] = ((f * g - d * i) * r0 + (a * i - c * g) * r1 + (c * d - a * f) * r2) / det
    solution[2] = ((d * h - e * g) * r0 + (b * g - a * h) * r1 + (a * e - b * d) * r2) / det
    return solution


@numba.njit(cache=True)
def _residual(
    velocity: np.ndarray,
    system: SystemArguments,
    body: BodyArguments,
) -> np.ndarray:
    """(3,) residual of the body's equations at ``velocity``."""
    basis, flow0, flow1, potential_basis, potential0, potential1, history, rate = system[:8]
    midpoints, stream, density, weights_force, weights_moment, mode = system[8:]
    result = evaluate_step(
        velocity,
        basis,
        flow0,
        flow1,
        potential_basis,
        potential0,
        potential1,
        history,
        rate,
        midpoints,
        stream,
        density,
        weights_force,
        weights_moment,
        mode,
    )
    fx, fy, moment = result[5], result[6], result[7]
    mass_diagonal, damping_diagonal, mass, tau, velocity_rate, velocity_history = body
    u, v, w = velocity[0], velocity[1], velocity[2]
    residual = np.empty(3)
    for k in range(3):
        residual[k] = mass_diagonal[k] * (velocity_rate * velocity[k] - velocity_history[k])
        residual[k] += damping_diagonal[k] * velocity[k]
    residual[0] -= mass * w * v + fx
    residual[1] += mass * w * u - fy
    residual[2] -= moment + tau
    return residual


@numba.njit(cache=True)
def solve_body(
    system: SystemArguments,
    body: BodyArguments,
    guess: np.ndarray,
    jacobian: np.ndarray,
    have_jacobian: bool,
    tolerance: float,
    max_iterations: int,
) -> tuple[np.ndarray, np.ndarray, int, int, float]:
    """Newton's method on the body's equations from ``guess`` (3,).

    Args:
        system: :meth:`kutta.panel.solver.StepSystem.kernel_arguments`.
        body: (mass diagonal (3,), damping diagonal (3,), m, tau, BDF2 rate, BDF2
            history (3,)).
        jacobian: (3, 3) the Jacobian to start from if ``have_jacobian`` (else ignored).
        tolerance: stop when the largest velocity correction is below it.

    Returns:
        ``(velocity, jacobian, residual evaluations, status, correction size)``: the
        velocity before the last, converged correction; the Jacobian to reuse; and one of
        :data:`CONVERGED`, :data:`NOT_CONVERGED`, :data:`NON_FINITE`.
    """
    velocity = guess.copy()
    jac = jacobian.copy()
    have = have_jacobian
    correction_size = math.inf
    previous_velocity = np.zeros(3)
    previous_residual = np.zeros(3)
    have_previous = False
    evaluations = 0
    converged = False
    for iteration in range(max_iterations):
        residual = _residual(velocity, system, body)
        evaluations += 1
        if not have or iteration == FRESH_JACOBIAN:
            for k in range(3):
                shifted = velocity.copy()
                delta = FD_STEP * max(1.0, abs(velocity[k]))
                shifted[k] += delta
                column = _residual(shifted, system, body)
                for row in range(3):
                    jac[row, k] = (column[row] - residual[row]) / delta
            have = True
        elif have_previous:  # Broyden's update of the reused Jacobian
            dv = velocity - previous_velocity
            dr = residual - previous_residual
            predicted = jac @ dv
            scale = dv @ dv
            for row in range(3):
                for k in range(3):
                    jac[row, k] += (dr[row] - predicted[row]) * dv[k] / scale
        correction = -_solve3(jac, residual)
        correction_size = max(abs(correction[0]), abs(correction[1]), abs(correction[2]))
        if not math.isfinite(correction_size) or correction_size < tolerance:
            converged = True
            break
        previous_velocity, previous_residual = velocity, residual
        have_previous = True
        velocity = velocity + correction
    if not converged:
        return velocity, jac, evaluations, NOT_CONVERGED, correction_size
    if not math.isfinite(correction_size):
        return velocity, jac, evaluations, NON_FINITE, correction_size
    return velocity, jac, evaluations, CONVERGED, correction_size
