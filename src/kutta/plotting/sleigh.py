"""The paper's Fig. 2a: the serpentine path with its mean, and the figure-8 limit cycle."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from kutta.analysis import LimitCycle
from kutta.plotting.common import moving_average


def serpentine_and_limit_cycle(
    t: np.ndarray,
    states: np.ndarray,
    cycle: LimitCycle,
    forcing_period: float,
    title: str = "",
    length_unit: str = "-",
) -> Figure:
    """Path in the plane with its period-averaged mean, and (u, omega) with the cycle.

    Args:
        t: (T,) float64 times.
        states: (T, 5) float64 (u, omega, x, y, theta).
        cycle: the limit-cycle summary; its window is drawn in colour.
        forcing_period: period of the torque, for the mean path's moving average.
        title: figure title.
        length_unit: unit label of positions and speeds.
    """
    figure = Figure(figsize=(10.0, 4.2))
    path_axes, cycle_axes = figure.subplots(1, 2, gridspec_kw={"width_ratios": [1.6, 1.0]})
    x, y = states[:, 2], states[:, 3]
    path_axes.plot(x, y, color="black", lw=1.0, label="path")
    samples = max(1, round(forcing_period / (t[1] - t[0])))
    if samples < len(t):
        mean_path = moving_average(np.stack([x, y], axis=1), samples)
        path_axes.plot(
            mean_path[:, 0],
            mean_path[:, 1],
            "--",
            color="tab:red",
            lw=1.5,
            label="mean over one period",
        )
    path_axes.set_aspect("equal", adjustable="datalim")
    path_axes.set_xlabel(f"x [{length_unit}]")
    path_axes.set_ylabel(f"y [{length_unit}]")
    path_axes.legend(loc="best", fontsize="small")
    in_window = t >= cycle.window[0]
    u, omega = states[:, 0], states[:, 1]
    cycle_axes.plot(omega[~in_window], u[~in_window], color="0.75", lw=0.8, label="transient")
    cycle_axes.plot(omega[in_window], u[in_window], color="tab:blue", lw=1.2, label="limit cycle")
    cycle_axes.axhline(
        cycle.mean_u, color="tab:red", ls=":", lw=1.0, label=f"u0 = {cycle.mean_u:.3f}"
    )
    cycle_axes.set_xlabel("omega [rad/s]" if length_unit == "BL" else "omega [-]")
    cycle_axes.set_ylabel(f"u [{length_unit}/s]" if length_unit == "BL" else "u [-]")
    cycle_axes.legend(loc="best", fontsize="small")
    if title:
        figure.suptitle(title)
    return figure
