"""Fixed-step RK4 integration of a batch of Chaplygin sleighs.

The controller acts every control interval ``dt``; inside it the state is advanced by
``substeps`` classical Runge-Kutta steps of ``h = dt / substeps``. The torque is either held
constant over the interval (a zero-order hold, as a controller applies it) or sampled at
the RK4 stage times (to follow a torque given as a function of time).

The kernel is compiled with numba: one call advances all B sleighs through all substeps,
so a batched control step costs about a microsecond.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numba
import numpy as np

from kutta.errors import ParameterError
from kutta.sleigh.dynamics import STATE_SIZE, Coefficients, equation_coefficients, rates
from kutta.sleigh.params import SleighParams

#: RK4 substeps per 0.1 s control interval by default: h = 0.01, global error ~1e-9.
DEFAULT_SUBSTEPS = 10


@numba.njit(cache=True, inline="always")
def _stage(
    u: float,
    omega: float,
    theta: float,
    slope: tuple[float, float, float, float, float],
    step: float,
    torque: float,
    coefficients: Coefficients,
) -> tuple[float, float, float, float, float]:
    """Rates at ``(u, omega, theta) + step * slope``: one RK4 stage (x, y do not enter)."""
    return rates(
        u + step * slope[0], omega + step * slope[1], theta + step * slope[4], torque, coefficients
    )


@numba.njit(cache=True, inline="always")
def rk4_step(
    u: float,
    w: float,
    x: float,
    y: float,
    th: float,
    t0: float,
    t1: float,
    t2: float,
    h: float,
    coefficients: Coefficients,
) -> tuple[float, float, float, float, float]:
    """One classical RK4 step of ``h`` from ``(u, omega, x, y, theta)``; compiled, scalars.

    ``t0``, ``t1``, ``t2``: the torque at the step's start, middle and end (all equal for a
    held torque). The one RK4 step of the sleigh: :func:`advance` and the compiled rollout
    loop (:mod:`kutta.agents.rollout`) both take it.
    """
    half = 0.5 * h
    sixth = h / 6.0
    a = rates(u, w, th, t0, coefficients)
    q = _stage(u, w, th, a, half, t1, coefficients)
    r = _stage(u, w, th, q, half, t1, coefficients)
    e = _stage(u, w, th, r, h, t2, coefficients)
    return (
        u + sixth * (a[0] + 2.0 * q[0] + 2.0 * r[0] + e[0]),
        w + sixth * (a[1] + 2.0 * q[1] + 2.0 * r[1] + e[1]),
        x + sixth * (a[2] + 2.0 * q[2] + 2.0 * r[2] + e[2]),
        y + sixth * (a[3] + 2.0 * q[3] + 2.0 * r[3] + e[3]),
        th + sixth * (a[4] + 2.0 * q[4] + 2.0 * r[4] + e[4]),
    )


@numba.njit(cache=True)
def _advance_kernel(
    state: np.ndarray, torque_nodes: np.ndarray, h: float, substeps: int, coefficients: Coefficients
) -> np.ndarray:
    """RK4 over ``substeps`` steps of ``h``; torque_nodes is (B, 1) held or (B, 2 n + 1)."""
    out = state.copy()
    held = torque_nodes.shape[1] == 1
    for i in range(state.shape[0]):
        u, w, x, y, th = out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4]
        for k in range(substeps):
            if held:
                t0 = t1 = t2 = torque_nodes[i, 0]
            else:
                t0 = torque_nodes[i, 2 * k]
                t1 = torque_nodes[i, 2 * k + 1]
                t2 = torque_nodes[i, 2 * k + 2]
            u, w, x, y, th = rk4_step(u, w, x, y, th, t0, t1, t2, h, coefficients)
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4] = u, w, x, y, th
    return out


def advance(
    params: SleighParams,
    state: np.ndarray,
    torque: np.ndarray,
    dt: float,
    substeps: int = DEFAULT_SUBSTEPS,
) -> np.ndarray:
    """Advance a batch of sleighs over one control interval.

    Args:
        params: sleigh parameters.
        state: (B, 5) float64, columns ``(u, omega, x, y, theta)``.
        torque: (B,) float64 torque held over the interval, or (B, 2 substeps + 1) float64
            torque sampled at ``t0 + k dt / (2 substeps)``, k = 0 .. 2 substeps.
        dt: control interval [-], > 0.
        substeps: RK4 steps inside the interval, >= 1.

    Returns:
        (B, 5) float64 state at the end of the interval (a new array).
    """
    if not dt > 0.0 or not math.isfinite(dt):
        raise ParameterError(f"dt must be finite and > 0, got {dt!r}")
    if substeps < 1:
        raise ParameterError(f"substeps must be >= 1, got {substeps!r}")
    state = np.ascontiguousarray(state, dtype=np.float64)
    if state.ndim != 2 or state.shape[1] != STATE_SIZE:
        raise ParameterError(f"state must have shape (B, {STATE_SIZE}), got {state.shape}")
    nodes = np.asarray(torque, dtype=np.float64)
    if nodes.ndim == 1:
        nodes = nodes.reshape(-1, 1)
    if nodes.shape[0] != state.shape[0] or nodes.shape[1] not in (1, 2 * substeps + 1):
        raise ParameterError(
            f"torque must have shape ({state.shape[0]},) or ({state.shape[0]}, "
            f"{2 * substeps + 1}), got {np.shape(torque)}"
        )
    result: np.ndarray = _advance_kernel(
        state, np.ascontiguousarray(nodes), dt / substeps, substeps, equation_coefficients(params)
    )
    return result


def simulate(
    params: SleighParams,
    torque: Callable[[np.ndarray], np.ndarray],
    duration: float,
    dt: float = 0.1,
    substeps: int = DEFAULT_SUBSTEPS,
    initial_state: np.ndarray | None = None,
    hold: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate one sleigh under a torque given as a function of time.

    Args:
        params: sleigh parameters.
        torque: maps an array of times [-] to the torque at those times.
        duration: simulated time [-]; a whole number of ``dt`` steps is taken.
        dt: output (and control) interval [-].
        substeps: RK4 steps per interval.
        initial_state: (5,) float64; rest at the origin, heading 0, if omitted.
        hold: hold ``torque(t_k)`` over each interval (as a controller would) instead of
            following ``torque(t)`` continuously.

    Returns:
        ``(t, states, torques)``: (T + 1,) times, (T + 1, 5) states, (T,) torque at the
        start of each interval, with ``T = round(duration / dt)``.
    """
    steps = round(duration / dt)
    if steps < 1:
        raise ParameterError(f"duration must be at least one dt, got {duration!r} (dt={dt!r})")
    state = np.zeros((1, STATE_SIZE)) if initial_state is None else np.array([initial_state])
    times = np.arange(steps + 1) * dt
    states = np.empty((steps + 1, STATE_SIZE))
    states[0] = state[0]
    offsets = np.arange(2 * substeps + 1) * (dt / (2 * substeps))
    torques = np.asarray(torque(times[:-1]), dtype=np.float64)
    for k in range(steps):
        nodes = torques[k : k + 1] if hold else np.asarray(torque(times[k] + offsets))[None, :]
        state = advance(params, state, nodes, dt, substeps)
        states[k + 1] = state[0]
    return times, states, torques
