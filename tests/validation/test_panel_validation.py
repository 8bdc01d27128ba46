"""Full validation of the panel method and the swimmer (slow: ./dev test-slow)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from kutta.analysis import (
    LIMIT_CYCLE_DURATION,
    LIMIT_CYCLE_WINDOW,
    analyse,
    cycle_shape,
    settling,
)
from kutta.panel import DEFAULT_PANELS
from kutta.panel.forcing import simulate_forced
from kutta.panel.swimmer import Swimmer, default_geometry
from kutta.validation import cases

pytestmark = pytest.mark.slow


def test_full_case_passes(validation_case: Callable[[bool], cases.CaseResult]) -> None:
    result = validation_case(False)
    assert result.passed, result.row()


#: A limit cycle: the mean speed of the window's second half within this of its first half's.
SETTLED = 0.005


def test_swimmer_settles_on_a_figure_eight_limit_cycle() -> None:
    run = simulate_forced(None, 1.0, LIMIT_CYCLE_DURATION)
    cycle = analyse(run.t, run.u, run.omega, LIMIT_CYCLE_WINDOW)
    assert abs(settling(run.t, run.u, LIMIT_CYCLE_WINDOW)) < SETTLED
    assert 0.3 < cycle.mean_u < 1.0
    assert 0.5 < cycle.omega_amplitude < 2.0
    assert abs(cycle.mean_omega) < 0.05
    assert cycle.period == pytest.approx(2 * np.pi, rel=0.02)
    late = run.t >= LIMIT_CYCLE_DURATION - LIMIT_CYCLE_WINDOW
    u = run.u[late] - run.u[late].mean()
    spectrum = np.abs(np.fft.rfft(u))
    frequency = np.fft.rfftfreq(u.size, 0.1) * 2 * np.pi
    # figure 8: u oscillates at twice the forcing frequency
    assert frequency[np.argmax(spectrum)] == pytest.approx(2.0, abs=0.2)


#: The paper's swimmer: u0 = 0.606 BL/s at A = 1.0, 1.90 at A = 1.2 (Fig. 3).
PAPER_SPEEDS = {1.0: 0.606, 1.2: 1.90}
#: On their limit cycle the defaults give 0.6076 and 1.8990 (+0.3 %, -0.1 %;
#: docs/panel-method.md): the re-calibration's bar is 3 %.
SPEED_TOLERANCE = 0.03
#: Measured lags 134.6 deg (A = 1.0) and 119.5 deg (A = 1.2) on the limit cycle; the crescent
#: of an earlier calibration lagged 140.5 and 127.6; an open figure-8 lags about 90.
LARGEST_LAG = {1.0: 135.0, 1.2: 122.0}
#: Converged free swimmer: doubling the panels or halving dt from the default resolution
#: changes u0 by at most this (docs/convergence.md: measured +0.07 % and -1.58 % at A = 1.0,
#: +1.35 % and +1.38 % at A = 1.2).
RESOLUTION_CHANGE = 0.02


@pytest.mark.parametrize("amplitude", [1.0, 1.2])
def test_swimmer_speed_and_open_figure_eight_match_the_paper(amplitude: float) -> None:
    run = simulate_forced(None, amplitude, LIMIT_CYCLE_DURATION)
    shape = cycle_shape(run.t, run.u, run.omega, 12.0 * np.pi)
    assert shape.mean_u == pytest.approx(PAPER_SPEEDS[amplitude], rel=SPEED_TOLERANCE)
    assert 90.0 < shape.second_harmonic_lag < LARGEST_LAG[amplitude]
    late = run.t >= LIMIT_CYCLE_DURATION - 2.0 * np.pi
    deviation = run.u[late] - np.mean(run.u[late])
    half = np.array_split(deviation, 2)
    # u - u0 changes sign within each half stroke (u oscillates at twice the forcing)
    assert all(np.min(h) < 0.0 < np.max(h) for h in half)


def _mean_speed(amplitude: float, panels: int = DEFAULT_PANELS, substeps: int = 1) -> float:
    run = simulate_forced(
        None,
        amplitude,
        LIMIT_CYCLE_DURATION,
        substeps=substeps,
        geometry=default_geometry(panels=panels),
    )
    return analyse(run.t, run.u, run.omega, LIMIT_CYCLE_WINDOW).mean_u


@pytest.mark.parametrize("amplitude", [1.0, 1.2])
def test_doubling_the_panels_changes_the_speed_by_under_two_percent(amplitude: float) -> None:
    default = _mean_speed(amplitude)
    assert _mean_speed(amplitude, panels=2 * DEFAULT_PANELS) == pytest.approx(
        default, rel=RESOLUTION_CHANGE
    )


@pytest.mark.parametrize("amplitude", [1.0, 1.2])
def test_halving_the_time_step_changes_the_speed_by_under_two_percent(amplitude: float) -> None:
    default = _mean_speed(amplitude)
    assert _mean_speed(amplitude, substeps=2) == pytest.approx(default, rel=RESOLUTION_CHANGE)


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_thousand_steps_of_exploration_torques_stay_finite(seed: int) -> None:
    rng = np.random.default_rng(seed)
    steps = 1000
    # RL exploration: epsilon-greedy draws of sd 3 through 4 tanh(a / 4), noise of 0.2
    raw = np.where(
        rng.random(steps) < 0.2, rng.normal(0.0, 3.0, steps), 2.0 * np.sin(0.1 * np.arange(steps))
    )
    torques = np.clip(4.0 * np.tanh(raw / 4.0) + rng.normal(0.0, 0.2, steps), -4.0, 4.0)
    swimmer = Swimmer()
    for torque in torques:
        swimmer.step(float(torque))
        assert np.isfinite(swimmer.u)
        assert np.isfinite(swimmer.omega)
    assert np.all(np.isfinite(swimmer.wake_positions))
    assert swimmer.wake_positions.shape == (1000, 2)
