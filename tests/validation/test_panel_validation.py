"""Full validation of the panel method and the swimmer (slow: ./dev test-slow)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from kutta.panel.swimmer import Swimmer, simulate_forced
from kutta.sleigh.limit_cycle import analyse
from kutta.validation import cases

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("case", cases.CASES, ids=lambda c: c.__name__)
def test_full_case_passes(case: Callable[[bool], cases.CaseResult]) -> None:
    result = case(False)
    assert result.passed, result.row()


def test_swimmer_settles_on_a_figure_eight_limit_cycle() -> None:
    run = simulate_forced(None, 1.0, 100.0)
    cycle = analyse(run.t, run.u, run.omega, 40.0)
    # the paper's swimmer: u0 = 0.606 BL/s; the defaults give about 0.5 (docs)
    assert 0.3 < cycle.mean_u < 1.0
    assert 0.5 < cycle.omega_amplitude < 2.0
    assert abs(cycle.mean_omega) < 0.05
    assert cycle.period == pytest.approx(2 * np.pi, rel=0.02)
    late = run.t >= 60.0
    u = run.u[late] - run.u[late].mean()
    spectrum = np.abs(np.fft.rfft(u))
    frequency = np.fft.rfftfreq(u.size, 0.1) * 2 * np.pi
    # figure 8: u oscillates at twice the forcing frequency
    assert frequency[np.argmax(spectrum)] == pytest.approx(2.0, abs=0.2)


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_thousand_steps_of_exploration_torques_stay_finite(seed: int) -> None:
    rng = np.random.default_rng(seed)
    steps = 1000
    # RL exploration: epsilon-greedy draws of sd 3 through 4 tanh(a / 4), noise of 0.2
    raw = np.where(rng.random(steps) < 0.2, rng.normal(0.0, 3.0, steps),
                   2.0 * np.sin(0.1 * np.arange(steps)))  # fmt: skip
    torques = np.clip(4.0 * np.tanh(raw / 4.0) + rng.normal(0.0, 0.2, steps), -4.0, 4.0)
    swimmer = Swimmer()
    for torque in torques:
        swimmer.step(float(torque))
        assert np.isfinite(swimmer.u)
        assert np.isfinite(swimmer.omega)
    assert np.all(np.isfinite(swimmer.wake_positions))
    assert swimmer.wake_positions.shape == (1000, 2)
