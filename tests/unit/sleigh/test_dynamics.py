"""The sleigh integrator against closed forms, an independent reference and invariants."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from kutta.errors import ParameterError
from kutta.sleigh import (
    SleighParams,
    advance,
    constraint_point,
    kinetic_energy,
    reduced_velocity_derivative,
    simulate,
    state_derivative,
)
from kutta.sleigh.dynamics import equation_coefficients, rates

#: Agreement with solve_ivp (rtol 1e-11) over 20 s; RK4 at h = 0.01 is ~1e-9 off.
REFERENCE_TOLERANCE = 1e-6
#: Power-balance residual: RK4 at h = 0.01 makes the energy change exact to ~h^4.
POWER_BALANCE_TOLERANCE = 1e-6
#: The compiled eqs. (6)-(10) against the same equations written out: a few ulps apart
#: (the kernel multiplies by 1 / (I + m b^2) where the reference divides).
EQUATION_TOLERANCE = 1e-14
#: Lateral velocity of P from a central difference of the integrated positions at dt = 0.005:
#: the difference's own O(dt^2) error is ~2e-5 on this path.
CONSTRAINT_TOLERANCE = 1e-4


def _written_out(params: SleighParams, state: np.ndarray, tau: float) -> list[float]:
    """Eqs. (6)-(10) written out again independently of kutta.sleigh."""
    m, inertia, b = params.mass, params.inertia, params.constraint_distance
    cu, cw = params.damping_u, params.damping_omega
    u, w, _, _, th = state
    return [
        b * w * w - cu / m * u,
        (tau - m * b * w * u - cw * w) / (inertia + m * b * b),
        u * np.cos(th) - w * b * np.sin(th),
        u * np.sin(th) + w * b * np.cos(th),
        w,
    ]


def _reference_rhs(params: SleighParams, amplitude: float):  # type: ignore[no-untyped-def]
    """The written-out eqs. (6)-(10) under ``tau = amplitude sin t``, for solve_ivp."""

    def rhs(t: float, s: np.ndarray) -> list[float]:
        return _written_out(params, s, amplitude * np.sin(t))

    return rhs


@pytest.mark.parametrize("preset", ["low-speed", "high-speed"])
def test_agrees_with_solve_ivp_over_20_seconds(preset: str) -> None:
    params = SleighParams.preset(preset)
    start = np.array([0.3, -0.2, 1.0, 2.0, 0.5])
    t, states, _ = simulate(params, np.sin, 20.0, dt=0.1, initial_state=start)
    reference = solve_ivp(
        _reference_rhs(params, 1.0),
        (0.0, 20.0),
        start,
        t_eval=t,
        rtol=1e-11,
        atol=1e-12,
        method="DOP853",
    )
    assert np.max(np.abs(states - reference.y.T)) < REFERENCE_TOLERANCE


def test_held_torque_matches_a_piecewise_constant_reference() -> None:
    params = SleighParams.low_speed()
    torque = np.array([0.7, -1.3])
    start = np.array([[0.1, 0.2, 0.0, 0.0, 0.0], [0.5, -0.4, 3.0, -1.0, 2.0]])
    end = advance(params, start, torque, dt=0.5, substeps=50)
    m, b, j = params.mass, params.constraint_distance, params.effective_inertia
    for i in range(2):

        def rhs(t: float, s: np.ndarray, tau: float = torque[i]) -> list[float]:
            u, w, _, _, th = s
            return [
                b * w * w - params.damping_u / m * u,
                (tau - m * b * w * u - params.damping_omega * w) / j,
                u * np.cos(th) - w * b * np.sin(th),
                u * np.sin(th) + w * b * np.cos(th),
                w,
            ]

        ref = solve_ivp(rhs, (0, 0.5), start[i], rtol=1e-12, atol=1e-13, method="DOP853")
        assert np.max(np.abs(end[i] - ref.y[:, -1])) < REFERENCE_TOLERANCE


def test_power_balance_holds_along_a_trajectory() -> None:
    """d/dt[m u^2/2 + (I + m b^2) w^2/2] = tau w - c_u u^2 - c_w w^2, integrated per step."""
    params = SleighParams.high_speed()
    t, states, _ = simulate(params, lambda s: 1.2 * np.sin(s), 30.0, dt=0.1, substeps=10)
    energy = kinetic_energy(params, states[:, 0], states[:, 1])
    # Integrate the power with Simpson's rule on a finer trajectory of the same run.
    t_fine, fine, _ = simulate(params, lambda s: 1.2 * np.sin(s), 30.0, dt=0.005, substeps=1)
    power = (
        1.2 * np.sin(t_fine) * fine[:, 1]
        - params.damping_u * fine[:, 0] ** 2
        - params.damping_omega * fine[:, 1] ** 2
    )
    every = 20  # 0.1 / 0.005
    for k in range(1, len(t)):
        segment = power[(k - 1) * every : k * every + 1]
        work = (
            0.005
            / 3
            * (segment[0] + segment[-1] + 4 * segment[1:-1:2].sum() + 2 * segment[2:-1:2].sum())
        )
        assert energy[k] - energy[k - 1] == pytest.approx(work, abs=POWER_BALANCE_TOLERANCE)


def test_knife_edge_has_no_lateral_velocity() -> None:
    """Eq. (1): the point P, b behind C, moves only along the body axis."""
    params = SleighParams.low_speed()
    _, states, _ = simulate(params, lambda s: 2.0 * np.sin(1.3 * s), 60.0, dt=0.005, substeps=1)
    point = constraint_point(params, states)
    velocity = (point[2:] - point[:-2]) / 0.01
    theta = states[1:-1, 4]
    lateral = -np.sin(theta) * velocity[:, 0] + np.cos(theta) * velocity[:, 1]
    assert np.max(np.abs(lateral)) < CONSTRAINT_TOLERANCE
    assert np.max(np.abs(states[:, 0])) > 0.1  # the sleigh did move


@settings(max_examples=25, deadline=None)
@given(
    state=st.lists(st.floats(-3, 3), min_size=5, max_size=5),
    torque=st.floats(-4, 4),
)
def test_kernel_derivative_matches_numpy_equations(state: list[float], torque: float) -> None:
    """One tiny RK4 step of the compiled kernel equals Euler on eqs. (6)-(10) to O(h^2)."""
    params = SleighParams.high_speed()
    s = np.array([state])
    h = 1e-6
    stepped = advance(params, s, np.array([torque]), dt=h, substeps=1)
    expected = state_derivative(params, s, np.array([torque]))
    np.testing.assert_allclose((stepped - s) / h, expected, rtol=1e-4, atol=1e-4)


@pytest.mark.parametrize("preset", ["low-speed", "high-speed"])
def test_one_definition_of_the_equations_matches_them_written_out(preset: str) -> None:
    """The compiled :func:`rates` (used by the RK4 kernel, the numpy functions and the
    fits) equals eqs. (6)-(10) written independently, on random states and torques."""
    params = SleighParams.preset(preset)
    rng = np.random.default_rng(11)
    states = rng.uniform(-3.0, 3.0, size=(500, 5))
    torques = rng.uniform(-4.0, 4.0, size=500)
    written = np.array([_written_out(params, s, t) for s, t in zip(states, torques, strict=True)])
    np.testing.assert_allclose(
        state_derivative(params, states, torques), written, rtol=EQUATION_TOLERANCE, atol=1e-15
    )
    du, domega = reduced_velocity_derivative(params, states[:, 0], states[:, 1], torques)
    np.testing.assert_array_equal(
        np.stack([du, domega], axis=1), state_derivative(params, states, torques)[:, :2]
    )
    coefficients = equation_coefficients(params)
    scalar = [
        rates(s[0], s[1], s[4], t, coefficients) for s, t in zip(states, torques, strict=True)
    ]
    np.testing.assert_array_equal(np.array(scalar), state_derivative(params, states, torques))


def test_zero_torque_from_rest_stays_at_rest_and_straight_line_decays() -> None:
    params = SleighParams.low_speed()
    rest = advance(params, np.zeros((3, 5)), np.zeros(3), dt=0.1)
    assert np.all(rest == 0.0)
    # Pure surge with omega = 0: u(t) = u0 exp(-c_u t / m), straight along the heading.
    start = np.array([[1.0, 0.0, 0.0, 0.0, 0.3]])
    end = advance(params, start, np.zeros(1), dt=2.0, substeps=200)
    decay = np.exp(-params.damping_u / params.mass * 2.0)
    assert end[0, 0] == pytest.approx(decay, rel=1e-10)
    distance = params.mass / params.damping_u * (1 - decay)
    assert end[0, 2] == pytest.approx(distance * np.cos(0.3), rel=1e-9)
    assert end[0, 3] == pytest.approx(distance * np.sin(0.3), rel=1e-9)


def test_batch_rows_are_independent() -> None:
    params = SleighParams.high_speed()
    rng = np.random.default_rng(3)
    states, torques = rng.normal(size=(6, 5)), rng.normal(size=6)
    together = advance(params, states, torques, dt=0.1)
    for i in range(6):
        alone = advance(params, states[i : i + 1], torques[i : i + 1], dt=0.1)
        np.testing.assert_array_equal(together[i], alone[0])


def test_bad_integrator_input_is_refused() -> None:
    params = SleighParams.low_speed()
    with pytest.raises(ParameterError, match="dt must be finite and > 0"):
        advance(params, np.zeros((1, 5)), np.zeros(1), dt=0.0)
    with pytest.raises(ParameterError, match=r"state must have shape \(B, 5\)"):
        advance(params, np.zeros((1, 4)), np.zeros(1), dt=0.1)
    with pytest.raises(ParameterError, match="torque must have shape"):
        advance(params, np.zeros((2, 5)), np.zeros(3), dt=0.1)
    with pytest.raises(ParameterError, match="substeps must be >= 1"):
        advance(params, np.zeros((1, 5)), np.zeros(1), dt=0.1, substeps=0)
