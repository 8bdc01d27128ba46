"""The Kutta condition, unsteady Bernoulli pressure and loads of one step (numba, cached).

The step's tangential velocity w and potential phi are affine in the body velocity and in
the bound circulation Gamma (:class:`kutta.panel.solver.StepSystem`); this module solves
the Kutta condition for Gamma and integrates the pressure into force and moment.
"""

from __future__ import annotations

import math

import numba
import numpy as np

#: Where the Kutta condition hands over from equal TE speeds to the paper's equal TE
#: pressures: the ratio of the pressure condition's grip on the flow around the TE to its
#: dphi/dt term, |a0 b0 - aN bN| / (rate |Q0 - QN|) (kernels._kutta_root). Below the first
#: value the equal-speed condition holds, above the second the equal-pressure one, blended
#: smoothly in between. Measured: about 0.03 in the first steps from rest, 5-50 once the
#: swimmer moves (so the paper's condition holds there exactly).
KUTTA_BLEND = (0.5, 2.0)


@numba.njit(cache=True)
def _kutta_root(edge: np.ndarray, rate: float, mode: int) -> tuple[float, bool]:
    """Bound circulation from the Kutta condition at the TE panels 0 and N - 1.

    ``edge`` (2, 6) holds, for panel 0 and panel N - 1, (a, b, q, p, h, r): on those panels
    w = a + Gamma b, phi = p + Gamma q, the time derivative of phi is ``rate * phi - h``
    (BDF2 or backward Euler, ``h`` the history part) and r = |v_b - U|^2. Mode 1 solves
    p_0 = p_N (a quadratic in Gamma), mode 2 w_0 + w_N = 0.
    """
    a0, b0, q0 = edge[0, 0], edge[0, 1], edge[0, 2]
    an, bn, qn = edge[1, 0], edge[1, 1], edge[1, 2]
    linear = -(a0 + an) / (b0 + bn)
    if mode == 2:
        return linear, False
    pressure, fallback = _pressure_root(edge, rate)
    if fallback:
        return linear, True
    # The equal-pressure condition controls the flow around the TE (w_0 = w_N, the mode of
    # b) only through a0 b0 - an bn: near rest (the start) that vanishes beside the
    # dphi/dt term, and equal pressures no longer mean a smooth flow off the TE. There the
    # equal-speed condition, the pressure condition's small-speed limit, takes over.
    ratio = abs(a0 * b0 - an * bn) / max(rate * abs(q0 - qn), 1e-300)
    weight = _smoothstep((ratio - KUTTA_BLEND[0]) / (KUTTA_BLEND[1] - KUTTA_BLEND[0]))
    if weight >= 1.0:
        return pressure, False
    return weight * pressure + (1.0 - weight) * linear, True


@numba.njit(cache=True)
def _smoothstep(x: float) -> float:
    """0 below 0, 1 above 1, 3 x^2 - 2 x^3 between (continuous slope)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * (3.0 - 2.0 * x)


@numba.njit(cache=True)
def _pressure_root(edge: np.ndarray, rate: float) -> tuple[float, bool]:
    """The root of p_0 = p_N (symbols: _kutta_root); True when it has no real root."""
    a0, b0, q0, p0, h0, r0 = edge[0]
    an, bn, qn, pn, hn, rn = edge[1]
    c2 = 0.5 * (b0 * b0 - bn * bn)
    c1 = rate * (q0 - qn) + a0 * b0 - an * bn
    c0 = rate * (p0 - pn) - (h0 - hn) + 0.5 * (a0 * a0 - an * an) - 0.5 * (r0 - rn)
    if abs(c2) <= 1e-14 * max(abs(c1), 1e-300):
        return -c0 / c1, False
    disc = c1 * c1 - 4.0 * c2 * c0
    if disc < 0.0:
        return 0.0, True
    q = -0.5 * (c1 + math.copysign(math.sqrt(disc), c1))
    if q == 0.0:
        return -c1 / (2.0 * c2), False
    first, second = q / c2, c0 / q
    # the physical root lets the flow leave the TE smoothly: w_1 + w_N near 0
    if abs(a0 + an + first * (b0 + bn)) <= abs(a0 + an + second * (b0 + bn)):
        return first, False
    return second, False


@numba.njit(cache=True, fastmath=True)
def evaluate_step(
    velocity: np.ndarray,
    relative_basis: np.ndarray,
    flow0: np.ndarray,
    flow1: np.ndarray,
    potential_basis: np.ndarray,
    potential0: np.ndarray,
    potential1: np.ndarray,
    history: np.ndarray,
    rate: float,
    midpoints: np.ndarray,
    stream: np.ndarray,
    density: float,
    weights_force: np.ndarray,
    weights_moment: np.ndarray,
    mode: int,
) -> tuple[float, bool, np.ndarray, np.ndarray, np.ndarray, float, float, float]:
    """Kutta condition, tangential velocity w, potential phi, pressure and loads of a step.

    w = V . relative_basis + flow0 + Gamma flow1 and phi = V . potential_basis +
    potential0 + Gamma potential1 are affine in the body velocity V = (u, v, omega) and in
    the bound circulation Gamma; dphi/dt = rate * phi - history (BDF2: rate = c0 / dt);
    the pressure is -rho [dphi/dt + (w^2 - |v_b - U|^2) / 2].
    ``mode``: 0 no Kutta condition (Gamma = 0), 1 equal TE pressures, 2 equal TE speeds.
    Returns (Gamma, fallback, w, phi, pressure, F_x, F_y, moment).
    """
    n = flow0.shape[0]
    a = np.empty(n)
    p = np.empty(n)
    r = np.empty(n)
    u, v, om = velocity[0], velocity[1], velocity[2]
    for i in range(n):
        a[i] = u * relative_basis[0, i] + v * relative_basis[1, i] + om * relative_basis[2, i]
        a[i] += flow0[i]
        p[i] = u * potential_basis[0, i] + v * potential_basis[1, i]
        p[i] += om * potential_basis[2, i] + potential0[i]
        rx = u - om * midpoints[i, 1] - stream[0]
        ry = v + om * midpoints[i, 0] - stream[1]
        r[i] = rx * rx + ry * ry
    circulation, fallback = 0.0, False
    if mode != 0:
        edge = np.empty((2, 6))
        for row, index in enumerate((0, n - 1)):
            edge[row, 0], edge[row, 1] = a[index], flow1[index]
            edge[row, 2], edge[row, 3] = potential1[index], p[index]
            edge[row, 4], edge[row, 5] = history[index], r[index]
        circulation, fallback = _kutta_root(edge, rate, mode)
    w = np.empty(n)
    phi = np.empty(n)
    pressure = np.empty(n)
    fx, fy, moment = 0.0, 0.0, 0.0
    for i in range(n):
        w[i] = a[i] + circulation * flow1[i]
        phi[i] = p[i] + circulation * potential1[i]
        pressure[i] = -density * ((rate * phi[i] - history[i]) + 0.5 * (w[i] * w[i] - r[i]))
        fx += pressure[i] * weights_force[i, 0]
        fy += pressure[i] * weights_force[i, 1]
        moment += pressure[i] * weights_moment[i]
    return circulation, fallback, w, phi, pressure, fx, fy, moment
