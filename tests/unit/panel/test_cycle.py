"""The figure-8 metric: phase of u's second harmonic against omega^2's."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kutta.analysis import cycle_shape
from kutta.errors import ParameterError
from kutta.panel import geometry
from kutta.panel.forcing import simulate_forced

#: Least-squares harmonics of exact sinusoids sampled at 100 per second: round-off.
EXACT = 1e-6
#: The sleigh-like integrator du/dt = omega^2 - 0.05 u lags by atan(2 / 0.05) = 88.6 deg.
INTEGRATOR_LAG = math.degrees(math.atan2(2.0, 0.05))
#: The explicit update below is half a sample (0.005 s) late: 2 f dt / 2 = 0.6 deg.
UPDATE_DELAY = 1.0


def test_an_integrator_of_omega_squared_is_an_open_figure_eight() -> None:
    t = np.linspace(0.0, 200.0, 20001)
    omega = np.sin(t)
    u = np.zeros_like(t)
    dt = t[1] - t[0]
    for k in range(1, t.size):  # du/dt = omega^2 - 0.05 u, exact exponential update
        u[k] = u[k - 1] * math.exp(-0.05 * dt) + omega[k] ** 2 * dt
    shape = cycle_shape(t, u, omega, 20.0 * math.pi)
    assert shape.second_harmonic_lag == pytest.approx(INTEGRATOR_LAG, abs=UPDATE_DELAY)
    assert shape.openness > 0.99


@pytest.mark.parametrize(("sign", "lag"), [(1.0, 0.0), (-1.0, 180.0)])
def test_u_in_phase_with_plus_or_minus_omega_squared_is_a_crescent(sign: float, lag: float) -> None:
    t = np.linspace(0.0, 60.0, 6001)
    omega = 0.8 * np.sin(t)
    shape = cycle_shape(t, 0.6 + sign * 0.1 * omega**2, omega, 12.0 * math.pi)
    assert abs(math.remainder(shape.second_harmonic_lag - lag, 360.0)) < EXACT
    assert abs(shape.openness) < EXACT
    assert shape.omega_amplitude == pytest.approx(0.8, abs=EXACT)
    assert shape.u_second_amplitude == pytest.approx(0.1 * 0.64 / 2.0, abs=EXACT)


def test_a_window_longer_than_the_trajectory_is_refused() -> None:
    t = np.linspace(0.0, 10.0, 101)
    with pytest.raises(ParameterError, match="window"):
        cycle_shape(t, np.zeros_like(t), np.sin(t), 20.0)


def test_short_swim_already_shows_an_open_figure_eight() -> None:
    # fast proxy of the slow 100 s check: 40 s at 60 panels (0.3 s); measured lag 121 deg
    # (the crescent of a heavier, less sway-damped body, m = 1, c_v = 0.025: 142 deg)
    run = simulate_forced(None, 1.0, 40.0, geometry=geometry.naca_symmetric(0.18, 60))
    shape = cycle_shape(run.t, run.u, run.omega, 4.0 * math.pi)
    assert 90.0 < shape.second_harmonic_lag < 135.0
    assert 0.8 < shape.omega_amplitude < 1.2
