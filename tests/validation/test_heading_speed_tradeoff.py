"""The sleigh's heading swing at a given speed under |tau| <= 4 (the RL issue's heading bar).

For the low-speed surrogate, gaits of maximal torque (a square wave, the bang-bang
strategy that turns fastest) and sine gaits of amplitude 4 are scanned over stroke
frequency. The scan shows the trade-off the reward of eq. (13) faces: a mean speed within
20 % of u_t = 1.5 or 2.5 cannot come with a mean |theta_e| below 0.15 rad.
"""

from __future__ import annotations

import numpy as np
import pytest

from kutta.sleigh import SleighParams, simulate

TORQUE_LIMIT = 4.0
FREQUENCIES = np.linspace(1.0, 10.0, 37)  # stroke frequency [rad/s]
HEADING_BAR = 0.15  # [rad], the RL issue's bar for mean |theta_e|


def _gait(params: SleighParams, frequency: float, square: bool) -> tuple[float, float]:
    def torque(t: np.ndarray) -> np.ndarray:
        wave = np.sin(frequency * t)
        return TORQUE_LIMIT * (np.sign(wave) if square else wave)

    t, states, _ = simulate(params, torque, 250.0, dt=0.02, substeps=2)
    keep = t >= 150.0
    heading = states[keep, 4] - np.mean(states[keep, 4])
    return float(np.mean(states[keep, 0])), float(np.mean(np.abs(heading)))


@pytest.mark.slow
@pytest.mark.parametrize("u_target", [1.5, 2.5])
def test_speed_within_20_percent_costs_more_heading_swing_than_the_bar(u_target: float) -> None:
    params = SleighParams.low_speed()
    swings = [
        swing
        for frequency in FREQUENCIES
        for square in (True, False)
        for speed, swing in [_gait(params, frequency, square)]
        if speed >= 0.8 * u_target
    ]
    assert swings, "some gait reaches the speed"
    assert min(swings) > HEADING_BAR
