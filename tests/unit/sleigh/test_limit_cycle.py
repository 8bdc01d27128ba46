"""Limit-cycle analysis, and the steady mean speeds of deviations 4."""

from __future__ import annotations

import numpy as np
import pytest

from kutta.analysis import analyse, settling
from kutta.errors import ParameterError
from kutta.sleigh import SleighParams, simulate

#: The issue's bar for reproducing deviations 4 (tau = A sin t, last 100 s of 400 s).
MEAN_SPEED_TOLERANCE = 2e-3


def test_analysis_of_a_known_signal() -> None:
    t = np.linspace(0.0, 200.0, 20001)
    cycle = analyse(t, 0.5 + 0.2 * np.cos(2 * t), 1.5 * np.sin(t + 0.3), window=100.0)
    assert cycle.mean_u == pytest.approx(0.5, abs=1e-3)
    assert cycle.u_amplitude == pytest.approx(0.2, rel=1e-4)
    assert cycle.omega_amplitude == pytest.approx(1.5, rel=1e-4)
    assert cycle.period == pytest.approx(2 * np.pi, rel=1e-6)
    assert cycle.window == pytest.approx((100.0, 200.0))


def test_period_is_nan_without_oscillation() -> None:
    t = np.linspace(0.0, 10.0, 101)
    assert np.isnan(analyse(t, np.ones_like(t), np.zeros_like(t), window=5.0).period)


def test_settling_is_the_relative_change_between_the_window_halves() -> None:
    t = np.linspace(0.0, 300.0, 3001)
    periodic = 0.6 + 0.04 * np.cos(2 * t)
    # a whole number of periods in each half: a pure oscillation has settled
    assert settling(t, periodic, 32.0 * np.pi) == pytest.approx(0.0, abs=1e-4)
    tau = 50.0
    decaying = 0.6 * (1.0 + np.exp(-t / tau))

    def exact_mean(start: float, end: float) -> float:
        return 0.6 * (1.0 + tau / (end - start) * (np.exp(-start / tau) - np.exp(-end / tau)))

    early, late = exact_mean(200.0, 250.0), exact_mean(250.0, 300.0)
    # trapezoidal means of samples 0.1 s apart: relative error of the difference ~1e-5
    assert settling(t, decaying, 100.0) == pytest.approx((late - early) / early, rel=1e-3)
    with pytest.raises(ParameterError, match="window must be in"):
        settling(t, periodic, 400.0)


def test_bad_window_and_shapes() -> None:
    t = np.linspace(0.0, 10.0, 101)
    with pytest.raises(ParameterError, match="window must be in"):
        analyse(t, t, t, window=20.0)
    with pytest.raises(ParameterError, match="1-D arrays of one length"):
        analyse(t, t[:-1], t, window=5.0)


@pytest.mark.parametrize(
    ("preset", "amplitude", "drop_yaw_damping", "expected"),
    [
        ("low-speed", 1.0, False, 0.794),
        ("high-speed", 1.2, False, 1.862),
        ("high-speed", 1.2, True, 1.896),
    ],
)
def test_steady_mean_speeds_of_paper_notes_item_4(
    preset: str, amplitude: float, drop_yaw_damping: bool, expected: float
) -> None:
    params = SleighParams.preset(preset)
    if drop_yaw_damping:
        params = SleighParams(
            params.mass, params.inertia, params.constraint_distance, params.damping_u, 0.0
        )
    t, states, _ = simulate(params, lambda s: amplitude * np.sin(s), 400.0, dt=0.1)
    cycle = analyse(t, states[:, 0], states[:, 1], window=100.0)
    assert cycle.mean_u == pytest.approx(expected, abs=MEAN_SPEED_TOLERANCE)
    assert cycle.period == pytest.approx(2 * np.pi, rel=1e-3)
    # u oscillates at twice the forcing frequency: the figure 8.
    u = states[t >= 300.0, 0] - cycle.mean_u
    spectrum = np.abs(np.fft.rfft(u))
    frequencies = np.fft.rfftfreq(len(u), d=0.1) * 2 * np.pi
    assert frequencies[np.argmax(spectrum[1:]) + 1] == pytest.approx(2.0, abs=0.1)
