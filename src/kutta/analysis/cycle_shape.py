"""The shape of a forced limit cycle in (u, omega): is it an open figure-8?

Under tau = A sin(f t) the yaw rate oscillates at f and the surge speed u at 2 f. The
(u, omega) curve is an open figure-8 when u's 2f oscillation lags omega^2's by about a
quarter of its period (u integrates a forcing proportional to omega^2, as in the sleigh,
du/dt = b omega^2 - (c_u/m) u), and a folded crescent when u is in phase with omega^2 or
with -omega^2 (docs/panel-method.md, "Limit-cycle shape").

Pure numpy; works on sleigh and swimmer trajectories alike.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from kutta import checks
from kutta.errors import ParameterError


@dataclass(frozen=True)
class CycleShape:
    """Harmonic summary of a steady cycle over its analysis window.

    Attributes:
        mean_u: time-mean of u [BL/s] (the paper's u0).
        omega_amplitude: amplitude of omega's first harmonic [rad/s].
        u_second_amplitude: amplitude of u's second harmonic [BL/s].
        second_harmonic_lag: how far u's second harmonic lags omega^2's, in degrees of
            the 2f oscillation, wrapped to (-180, 180]: about +90 for an open figure-8
            (the sleigh), 0 (in phase with omega^2) or 180 (with -omega^2) for a crescent.
        openness: sin(lag), in [-1, 1]: 1 for a fully open figure-8, 0 for a crescent.
    """

    mean_u: float
    omega_amplitude: float
    u_second_amplitude: float
    second_harmonic_lag: float
    openness: float

    def as_dict(self) -> dict[str, float]:
        """A JSON-ready dictionary."""
        return asdict(self)


def _harmonic(t: np.ndarray, values: np.ndarray, frequency: float) -> complex:
    """Complex amplitude c of values ~ Re(c e^{i frequency t}), least squares with a mean."""
    design = np.column_stack([np.ones_like(t), np.cos(frequency * t), np.sin(frequency * t)])
    coefficients = np.linalg.lstsq(design, values, rcond=None)[0]
    return complex(coefficients[1], -coefficients[2])


def cycle_shape(
    t: np.ndarray, u: np.ndarray, omega: np.ndarray, window: float, frequency: float = 1.0
) -> CycleShape:
    """Fit the first harmonic of omega and the second of u and omega^2 over the last window.

    Args:
        t: (T,) float64 sample times [s], increasing.
        u: (T,) float64 surge speed [BL/s]; omega: (T,) float64 yaw rate [rad/s].
        window: length of the analysis window at the end [s]; a whole number of forcing
            periods 2 pi / frequency is best.
        frequency: forcing frequency f [rad/s].

    >>> t = np.linspace(0.0, 60.0, 6001)
    >>> w = np.sin(t)
    >>> shape = cycle_shape(t, 0.5 - 0.1 * np.sin(2 * t), w, 40.0)  # integrates omega^2
    >>> round(shape.second_harmonic_lag), round(shape.openness, 3)
    (90, 1.0)
    """
    times = checks.finite_array("t", t, (None,))
    span = checks.positive("window", window)
    f = checks.positive("frequency", frequency)
    u_arr = checks.finite_array("u", u, times.shape)
    w_arr = checks.finite_array("omega", omega, times.shape)
    if span > times[-1] - times[0]:
        raise ParameterError(
            f"window must be <= the trajectory's length ({times[-1] - times[0]:g} s), got {span!r}"
        )
    keep = times >= times[-1] - span
    tk = times[keep]
    u_two = _harmonic(tk, u_arr[keep], 2.0 * f)
    w_two = _harmonic(tk, w_arr[keep] ** 2, 2.0 * f)
    w_one = _harmonic(tk, w_arr[keep], f)
    lag = math.degrees(math.remainder(np.angle(w_two) - np.angle(u_two), 2.0 * math.pi))
    return CycleShape(
        mean_u=float(np.mean(u_arr[keep])),
        omega_amplitude=abs(w_one),
        u_second_amplitude=abs(u_two),
        second_harmonic_lag=-180.0 if lag == -180.0 else lag,
        openness=math.sin(math.radians(lag)),
    )
