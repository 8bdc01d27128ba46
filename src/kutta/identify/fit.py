"""Least-squares fit of the sleigh's parameters to one-step transitions (paper eq. 11).

The fit minimises, over the transitions ``(s, tau, s_next)`` of a data set,

    sum_k |F_p(s_k, tau_k) - s_next_k|^2,

the sum of squared one-step errors in ``u`` and ``omega`` (equal weights, as eq. 11), over
the five parameters ``p = (m, I, b, c_u, c_w)``. Two one-step maps ``F_p`` are offered:

* ``method="step"`` (default): the sleigh's own step, :func:`kutta.sleigh.advance` (RK4,
  torque held, full eq. 7 with ``c_w``). Data made by the sleigh are fitted exactly
  (``docs/deviations.md``: eq. 11 drops c_w; the Euler step biases the fit at dt = 0.1).
* ``method="euler"``: eq. (11) as printed, one explicit Euler step of eqs. (6)-(7) without
  ``c_w``; ``c_w`` is then not identified and is reported as 0.

The parameters are optimised as logarithms, so all of them stay positive. The start is the
linear least-squares estimate of the model's identifiable combinations ``b``, ``c_u/m``,
``1/(I + m b^2)``, ``m b/(I + m b^2)`` and ``c_w/(I + m b^2)`` from finite differences,
mapped back to ``(m, I, b, c_u, c_w)`` (deviations 12).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from kutta import checks
from kutta.analysis import analyse
from kutta.errors import ParameterError, SimulationError
from kutta.identify.dataset import TransitionDataset
from kutta.sleigh import (
    DEFAULT_SUBSTEPS,
    STATE_SIZE,
    SleighParams,
    advance,
    reduced_velocity_derivative,
)

#: One-step maps the fit offers (see the module docstring).
METHODS = ("step", "euler")
#: Fewest transitions accepted: four per parameter, so the residual variance has >= 15 dof.
MIN_TRANSITIONS = 20
#: Parameter names in the order of the optimisation vector.
PARAMETER_NAMES = ("mass", "inertia", "constraint_distance", "damping_u", "damping_omega")
#: Torque range (relative to its magnitude) below which the torque counts as constant.
_CONSTANT_TORQUE_RTOL = 1e-9
#: Largest condition number of the column-scaled regressors of the starting estimate.
_MAX_DESIGN_CONDITION = 1e8
#: Largest condition number of the final Jacobian for which standard errors are reported.
_MAX_JACOBIAN_CONDITION = 1e10
#: Solver tolerances: tight enough that noise-free sleigh data are recovered to ~1e-10.
_SOLVER_TOLERANCE = 1e-12
#: Floors that keep the starting estimate positive when noisy data push a combination <= 0.
_START_FLOOR = 1e-6


@dataclass(frozen=True)
class FitResult:
    """The fitted surrogate and how well it fits.

    Attributes:
        params: the fitted sleigh.
        method: one of :data:`METHODS`.
        transitions: number of transitions fitted.
        rms_residual: ``(u, omega)`` root-mean-square one-step error of the fit.
        cost: half the sum of squared one-step errors (scipy's convention).
        residual_deviation: ``sqrt(2 cost / (2 T - n))``, the noise estimate behind the
            standard errors (n = number of fitted parameters).
        standard_errors: one standard error per parameter from the Gauss-Newton covariance
            ``residual_deviation^2 (J^T J)^-1`` (log-parameters, delta method); None for a
            parameter that was not fitted or when the Jacobian is too ill-conditioned.
        jacobian_condition: condition number of the final Jacobian (log-parameters).
        u0_data: mean u of the data over the analysis window, or None if the transitions
            do not form one trajectory.
        u0_model: mean u of the fitted sleigh under the data's torque, same window.
        u0_error: ``|u0_model - u0_data|``.
        window: (start, end) time of the analysis window, or None.
        evaluations: residual evaluations the solver used.
        notes: remarks on the fit (unidentified parameters, clipped start, conditioning).
    """

    params: SleighParams
    method: str
    transitions: int
    rms_residual: tuple[float, float]
    cost: float
    residual_deviation: float
    standard_errors: dict[str, float | None]
    jacobian_condition: float
    u0_data: float | None
    u0_model: float | None
    u0_error: float | None
    window: tuple[float, float] | None
    evaluations: int
    notes: tuple[str, ...]

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready summary."""
        return {
            "params": self.params.as_dict(),
            "method": self.method,
            "transitions": self.transitions,
            "residual": {
                "rms_u": self.rms_residual[0],
                "rms_omega": self.rms_residual[1],
                "cost": self.cost,
                "deviation": self.residual_deviation,
            },
            "standard_errors": dict(self.standard_errors),
            "jacobian_condition": self.jacobian_condition,
            "u0": {
                "data": self.u0_data,
                "model": self.u0_model,
                "error": self.u0_error,
                "window": None if self.window is None else list(self.window),
            },
            "evaluations": self.evaluations,
            "notes": list(self.notes),
        }


def one_step(
    params: SleighParams,
    state: np.ndarray,
    torque: np.ndarray,
    dt: float,
    method: str = "step",
    substeps: int = DEFAULT_SUBSTEPS,
) -> np.ndarray:
    """The fitted one-step map ``F_p``: (T, 2) ``(u, omega)`` one ``dt`` after ``state``.

    Args:
        params: sleigh parameters.
        state: (T, 2) float64 ``(u, omega)``.
        torque: (T,) float64 torque held over the step.
        dt: step [-], > 0.
        method: ``"step"`` (RK4 of eqs. 6-7 with c_w) or ``"euler"`` (eq. 11, no c_w).
        substeps: RK4 substeps of the ``"step"`` map.
    """
    if method == "euler":
        undamped = dataclasses.replace(params, damping_omega=0.0)
        du, domega = reduced_velocity_derivative(undamped, state[:, 0], state[:, 1], torque)
        return state + dt * np.stack([du, domega], axis=1)
    full = np.zeros((state.shape[0], STATE_SIZE))
    full[:, :2] = state
    return advance(params, full, torque, dt, substeps)[:, :2]


def _params_from_log(x: np.ndarray) -> SleighParams:
    """Sleigh parameters from the log vector (4 entries: c_w = 0)."""
    values = [float(v) for v in np.exp(x)]
    mass, inertia, constraint_distance, damping_u = values[:4]
    damping_omega = values[4] if len(values) == 5 else 0.0
    return SleighParams(mass, inertia, constraint_distance, damping_u, damping_omega)


def _refuse_unidentifiable(torque: np.ndarray, count: int) -> None:
    """Refuse data from which the parameters cannot be identified."""
    if count < MIN_TRANSITIONS:
        raise ParameterError(
            f"the fit needs at least {MIN_TRANSITIONS} transitions (4 per parameter), got {count}"
        )
    spread = float(np.ptp(torque))
    if spread <= _CONSTANT_TORQUE_RTOL * max(1.0, float(np.max(np.abs(torque)))):
        raise ParameterError(
            f"the torque is constant ({float(torque[0])!r}) over all {count} transitions: a "
            "constant or zero torque cannot separate the inertia I + m b^2 from the other "
            "parameters; record the data under a varying torque such as A sin t"
        )


def _linear_fit(design: np.ndarray, target: np.ndarray, names: tuple[str, ...]) -> np.ndarray:
    """Least squares of ``design @ coef = target``, refusing regressors the data do not excite."""
    norms = np.linalg.norm(design, axis=0)
    for name, norm in zip(names, norms, strict=True):
        if not norm > 0.0:
            raise ParameterError(f"the data do not excite the model: the regressor {name} is 0")
    scaled = design / norms
    condition = float(np.linalg.cond(scaled))
    if not condition < _MAX_DESIGN_CONDITION:
        raise ParameterError(
            f"the data cannot identify the parameters: the regressors {', '.join(names)} are "
            f"nearly dependent (condition number {condition:.3g} >= {_MAX_DESIGN_CONDITION:.0e})"
        )
    coef, *_ = np.linalg.lstsq(scaled, target, rcond=None)
    return coef / norms  # type: ignore[no-any-return]


def _initial_guess(
    state: np.ndarray, torque: np.ndarray, next_state: np.ndarray, dt: float, method: str
) -> tuple[np.ndarray, list[str]]:
    """Log-parameter start: a linear fit of the identifiable combinations (deviations 12)."""
    rate = (next_state - state) / dt
    # Euler's residual is linear in the combinations at the start of the step: the linear
    # fit solves it exactly. For the RK4 step, the midpoint makes the difference 2nd order.
    where = state if method == "euler" else 0.5 * (state + next_state)
    u, omega = where[:, 0], where[:, 1]
    b, k = _linear_fit(np.stack([omega**2, -u], axis=1), rate[:, 0], ("omega^2", "u"))
    columns = [torque, -omega * u] + ([] if method == "euler" else [-omega])
    names = ("tau", "omega u", "omega")[: len(columns)]
    coef = _linear_fit(np.stack(columns, axis=1), rate[:, 1], names)
    inv_j, beta = coef[0], coef[1]
    gamma = coef[2] if method == "step" else 0.0
    notes = []
    if min(b, k, inv_j, beta) <= 0.0 or (method == "step" and gamma <= 0.0) or beta * b >= 1.0:
        notes.append("the linear starting estimate had non-physical values; they were clipped")
    b, k, gamma = (max(value, _START_FLOOR) for value in (b, k, gamma))
    inertia_total = 1.0 / inv_j if inv_j > 0.0 else 1.0
    beta = min(max(beta, _START_FLOOR), 0.5 / b)
    mass = beta * inertia_total / b
    start = [mass, inertia_total * (1.0 - beta * b), b, k * mass, gamma * inertia_total]
    return np.log(start[:4] if method == "euler" else start), notes


def _standard_errors(
    x: np.ndarray, jacobian: np.ndarray, deviation: float, dof: int
) -> tuple[dict[str, float | None], float, list[str]]:
    """Delta-method standard errors of the parameters from ``deviation^2 (J^T J)^-1``."""
    errors: dict[str, float | None] = dict.fromkeys(PARAMETER_NAMES)
    condition = float(np.linalg.cond(jacobian))
    if dof <= 0 or not condition < _MAX_JACOBIAN_CONDITION:
        note = f"no standard errors: Jacobian condition number {condition:.3g}, dof {dof}"
        return errors, condition, [note]
    covariance = deviation**2 * np.linalg.inv(jacobian.T @ jacobian)
    log_errors = np.sqrt(np.diag(covariance))
    for name, value, error in zip(PARAMETER_NAMES, np.exp(x), log_errors, strict=False):
        errors[name] = float(value * error)
    return errors, condition, []


def fit_transitions(
    state: np.ndarray,
    torque: np.ndarray,
    next_state: np.ndarray,
    dt: float,
    method: str = "step",
    substeps: int = DEFAULT_SUBSTEPS,
) -> FitResult:
    """Fit ``(m, I, b, c_u, c_w)`` to one-step transitions (eq. 11; module docstring).

    Args:
        state: (T, 2) float64 ``(u, omega)`` at the start of each step.
        torque: (T,) float64 torque held over each step (counter-clockwise on the body).
        next_state: (T, 2) float64 ``(u, omega)`` one ``dt`` later.
        dt: the step [-], > 0.
        method: one of :data:`METHODS`.
        substeps: RK4 substeps of the ``"step"`` map (the sleigh's own default).

    Returns:
        A :class:`FitResult` without the u0 comparison (see :func:`fit_dataset`).

    Raises:
        ParameterError: non-finite or mis-shaped arrays, fewer than :data:`MIN_TRANSITIONS`
            transitions, a constant torque, or regressors the data do not excite.
        SimulationError: the solver failed.
    """
    if method not in METHODS:
        raise ParameterError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    dt = checks.positive("dt", dt)
    state = checks.finite_array("state", state, (None, 2))
    count = state.shape[0]
    torque = checks.finite_array("torque", torque, (count,))
    next_state = checks.finite_array("next_state", next_state, (count, 2))
    _refuse_unidentifiable(torque, count)
    x0, notes = _initial_guess(state, torque, next_state, dt, method)

    def residual(x: np.ndarray) -> np.ndarray:
        predicted = one_step(_params_from_log(x), state, torque, dt, method, substeps)
        error: np.ndarray = (predicted - next_state).ravel()
        return np.asarray(np.nan_to_num(error, nan=1e6, posinf=1e6, neginf=-1e6))

    tol = _SOLVER_TOLERANCE
    solution = least_squares(
        residual, x0, method="trf", ftol=tol, xtol=tol, gtol=tol, max_nfev=200 * (x0.size + 1)
    )
    if solution.status <= 0 or not np.all(np.isfinite(solution.x)):
        raise SimulationError(f"the least-squares fit failed: {solution.message}")
    params = _params_from_log(solution.x)
    errors = (one_step(params, state, torque, dt, method, substeps) - next_state).reshape(-1, 2)
    if not np.all(np.isfinite(errors)):
        raise SimulationError("the fitted sleigh's one-step prediction is not finite")
    dof = errors.size - x0.size
    cost = 0.5 * float(np.sum(errors**2))
    deviation = math.sqrt(2.0 * cost / dof) if dof > 0 else float("nan")
    standard_errors, condition, more = _standard_errors(solution.x, solution.jac, deviation, dof)
    notes += more
    if method == "euler":
        notes.append("eq. (11) has no c_w term: damping_omega is not identified and set to 0")
    rms = np.sqrt(np.mean(errors**2, axis=0))
    return FitResult(
        params,
        method,
        count,
        (float(rms[0]), float(rms[1])),
        cost,
        deviation,
        standard_errors,
        condition,
        None,
        None,
        None,
        None,
        int(solution.nfev),
        tuple(notes),
    )


def predict_trajectory(
    params: SleighParams, dataset: TransitionDataset, substeps: int = DEFAULT_SUBSTEPS
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The sleigh ``params`` under the data's held torque, from the data's first state.

    Returns:
        ``(t, u, omega)``, each (T + 1,) float64, at the data's times.

    Raises:
        SimulationError: the sleigh's state becomes non-finite.
    """
    count = len(dataset)
    state = np.zeros((1, STATE_SIZE))
    state[0, :2] = dataset.state[0]
    states = np.empty((count + 1, 2))
    states[0] = dataset.state[0]
    for k in range(count):
        state = advance(params, state, dataset.torque[k : k + 1], dataset.metadata.dt, substeps)
        states[k + 1] = state[0, :2]
    if not np.all(np.isfinite(states)):
        raise SimulationError("the fitted sleigh diverged under the data's torque")
    t = np.append(dataset.time, dataset.time[-1] + dataset.metadata.dt)
    return t, states[:, 0], states[:, 1]


def analysis_window(span: float) -> float:
    """The u0 window: the whole 2 pi forcing periods in the second half of the run."""
    periods = math.floor(0.5 * span / (2.0 * math.pi))
    return periods * 2.0 * math.pi if periods >= 1 else 0.5 * span


def fit_dataset(
    dataset: TransitionDataset, method: str = "step", substeps: int = DEFAULT_SUBSTEPS
) -> FitResult:
    """Fit a data set, and compare the fitted sleigh's u0 with the data's.

    The u0 of both is the time-mean of u over :func:`analysis_window` at the end of the run,
    the fitted sleigh being driven by the data's own torque from the data's first state.
    The comparison is left out (None) if the transitions are not one trajectory.
    """
    result = fit_transitions(
        dataset.state, dataset.torque, dataset.next_state, dataset.metadata.dt, method, substeps
    )
    if not dataset.is_trajectory:
        return result
    t, u, omega = dataset.trajectory()
    window = analysis_window(float(t[-1] - t[0]))
    data_cycle = analyse(t, u, omega, window)
    model_t, model_u, model_omega = predict_trajectory(result.params, dataset, substeps)
    model_cycle = analyse(model_t, model_u, model_omega, window)
    return dataclasses.replace(
        result,
        u0_data=data_cycle.mean_u,
        u0_model=model_cycle.mean_u,
        u0_error=abs(model_cycle.mean_u - data_cycle.mean_u),
        window=data_cycle.window,
    )
