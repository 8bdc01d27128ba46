"""Limit-cycle summary of a periodically forced trajectory in reduced velocity space.

Works on any trajectory given as samples of ``(t, u, omega)`` (sleigh or swimmer), so the
same numbers describe both.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from kutta.errors import ParameterError

#: Length of a run from rest whose end is taken as a limit cycle [s]: the default swimmer's
#: slowest transient (its surge, time constant about 20 s at A = 1.0, after an overshoot to
#: nearly twice the final speed) is still 6 % above the cycle at 60-100 s and below 0.2 %
#: after 200 s (docs/panel-method.md, "Swimmer defaults").
LIMIT_CYCLE_DURATION = 300.0
#: Analysis window at the end of such a run [s]: about 16 forcing periods of 2 pi s.
LIMIT_CYCLE_WINDOW = 100.0


@dataclass(frozen=True)
class LimitCycle:
    """Steady-state summary of a trajectory over its analysis window.

    Attributes:
        mean_u: time-mean of u over the window, the paper's u0.
        mean_omega: time-mean of omega over the window.
        u_amplitude: half the peak-to-peak range of u.
        omega_amplitude: half the peak-to-peak range of omega.
        period: median interval between upward zero crossings of omega - mean_omega
            (the stroke period; u oscillates at twice this frequency). NaN if omega
            crosses its mean fewer than twice in the window.
        window: (start, end) time of the analysis window.
    """

    mean_u: float
    mean_omega: float
    u_amplitude: float
    omega_amplitude: float
    period: float
    window: tuple[float, float]

    def as_dict(self) -> dict[str, object]:
        """A JSON-ready dictionary of the summary (an unmeasurable period is None)."""
        summary = asdict(self)
        if not math.isfinite(self.period):
            summary["period"] = None
        return summary


def _check_window(t: np.ndarray, window: float) -> None:
    """Refuse an analysis window that is not in (0, the trajectory's span]."""
    span = t[-1] - t[0]
    if not 0.0 < window <= span + 1e-9:
        raise ParameterError(f"window must be in (0, {span}], got {window!r}")


def settling(t: np.ndarray, u: np.ndarray, window: float) -> float:
    """Relative change of the mean of u from the first to the second half of the last
    ``window`` of a trajectory (t, u: (T,) evenly spaced samples): near 0 on a limit cycle.

    >>> t = np.linspace(0.0, 100.0, 10001)
    >>> round(settling(t, 1.0 + np.exp(-t / 20.0), 40.0), 4)
    -0.0193
    """
    t, u = np.asarray(t, dtype=np.float64), np.asarray(u, dtype=np.float64)
    _check_window(t, window)
    middle = t[-1] - 0.5 * window
    first = (t >= t[-1] - window - 1e-9) & (t <= middle + 1e-9)
    second = t >= middle - 1e-9
    early, late = _time_mean(t[first], u[first]), _time_mean(t[second], u[second])
    return (late - early) / abs(early) if early != 0.0 else math.inf


def analyse(t: np.ndarray, u: np.ndarray, omega: np.ndarray, window: float) -> LimitCycle:
    """Summarise the last ``window`` time units of a trajectory.

    Args:
        t: (T,) float64 sample times, increasing, evenly spaced.
        u: (T,) float64 longitudinal velocity.
        omega: (T,) float64 yaw rate.
        window: length of the analysis window at the end of the trajectory, > 0 and no
            longer than the trajectory.

    Returns:
        The :class:`LimitCycle` of the window.

    >>> t = np.linspace(0.0, 100.0, 10001)
    >>> cycle = analyse(t, 1.0 + 0.1 * np.cos(2 * t), np.sin(t), window=50.0)
    >>> round(cycle.mean_u, 3), round(cycle.omega_amplitude, 3), round(cycle.period, 3)
    (1.0, 1.0, 6.283)
    """
    t, u, omega = (np.asarray(a, dtype=np.float64) for a in (t, u, omega))
    if not (t.ndim == u.ndim == omega.ndim == 1 and t.shape == u.shape == omega.shape):
        raise ParameterError(
            f"t, u and omega must be 1-D arrays of one length, got {t.shape}, {u.shape}, "
            f"{omega.shape}"
        )
    _check_window(t, window)
    keep = t >= t[-1] - window - 1e-9
    tw, uw, ww = t[keep], u[keep], omega[keep]
    mean_u = _time_mean(tw, uw)
    mean_omega = _time_mean(tw, ww)
    return LimitCycle(
        mean_u=mean_u,
        mean_omega=mean_omega,
        u_amplitude=0.5 * float(np.ptp(uw)),
        omega_amplitude=0.5 * float(np.ptp(ww)),
        period=_period(tw, ww - mean_omega),
        window=(float(tw[0]), float(tw[-1])),
    )


def _time_mean(t: np.ndarray, values: np.ndarray) -> float:
    """Trapezoidal time-mean of samples."""
    return float(np.trapezoid(values, t) / (t[-1] - t[0]))


def _period(t: np.ndarray, signal: np.ndarray) -> float:
    """Median interval between linearly interpolated upward zero crossings."""
    below, above = signal[:-1], signal[1:]
    idx = np.nonzero((below < 0.0) & (above >= 0.0))[0]
    if idx.size < 2:
        return float("nan")
    frac = -below[idx] / (above[idx] - below[idx])
    crossings = t[idx] + frac * (t[idx + 1] - t[idx])
    return float(np.median(np.diff(crossings)))
