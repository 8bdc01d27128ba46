"""The paper's Fig. 9: pure-pursuit path tracking, one column per path.

Each column has three panels, as in the paper: (p) the swum path against the reference
path, (v) the speed against the reference speed (dashed), (T) the actor's raw output
before the attenuation (what the paper plots) and the torque applied after it. Several
traces (e.g. policies trained with and without the heading curriculum) overlay in one
column. Functions take arrays and return :class:`matplotlib.figure.Figure` objects (no
pyplot); save them with :func:`kutta.plotting.common.save_png`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from kutta.plotting.common import finish_figure
from kutta.plotting.learning import COLOURS


@dataclass(frozen=True)
class TrackingTrace:
    """One tracked trajectory of T control steps.

    Attributes:
        label: legend entry.
        times: (T,) float64 time after each step [s].
        position: (T, 2) float64 world-frame position of the body's centre [BL].
        u: (T,) float64 body-frame forward speed [BL/s].
        u_reference: (T,) float64 reference speed of the schedule [BL/s].
        torque: (T,) float64 torque applied on the body during each step [-].
        raw_action: (T,) float64 actor output ``a`` before ``tau_m tanh(a / tau_m)``, or
            None (then only the applied torque is drawn).
    """

    label: str
    times: np.ndarray
    position: np.ndarray
    u: np.ndarray
    u_reference: np.ndarray
    torque: np.ndarray
    raw_action: np.ndarray | None = None


@dataclass(frozen=True)
class TrackingCase:
    """One column of the figure: a reference path and the traces that tracked it.

    Attributes:
        name: column title (e.g. ``"line"``).
        reference: (N, 2) float64 world-frame points of the reference path [BL].
        traces: the trajectories drawn over it.
    """

    name: str
    reference: np.ndarray
    traces: Sequence[TrackingTrace]


def tracking_figure(cases: Sequence[TrackingCase], title: str = "") -> Figure:
    """Fig. 9 panels: per case a column of path (p), speed (v) and torque (T) panels."""
    columns = max(len(cases), 1)
    figure = Figure(figsize=(4.6 * columns, 10.0))
    panels: list[Axes] = []
    for column, case in enumerate(cases):
        path, speed, torque = (
            figure.add_subplot(3, columns, row * columns + column + 1) for row in range(3)
        )
        path.plot(
            case.reference[:, 0],
            case.reference[:, 1],
            color="0.5",
            ls="--",
            lw=1.2,
            label="reference",
        )
        for index, trace in enumerate(case.traces):
            colour = COLOURS[index % len(COLOURS)]
            _draw_trace(path, speed, torque, trace, colour, first=index == 0)
        path.set(xlabel="x [BL]", ylabel="y [BL]", title=f"(p) {case.name}: path")
        path.set_aspect("equal", adjustable="datalim")
        speed.set(xlabel="t [s]", ylabel="u [BL/s]", title="(v) speed, reference dashed")
        torque.set(
            xlabel="t [s]",
            ylabel="torque [-]",
            title="(T) raw output a (solid), applied torque (thin)",
        )
        panels += (path, speed, torque)
    return finish_figure(figure, panels, title, 7)


def _draw_trace(
    path: Axes, speed: Axes, torque: Axes, trace: TrackingTrace, colour: str, first: bool
) -> None:
    """Draw one trace on the three panels of its column."""
    path.plot(trace.position[:, 0], trace.position[:, 1], color=colour, lw=0.9, label=trace.label)
    speed.plot(trace.times, trace.u, color=colour, lw=0.8, label=trace.label)
    speed.plot(
        trace.times,
        trace.u_reference,
        color=colour if not first else "0.3",
        ls="--",
        lw=1.0,
        label="reference" if first else None,
    )
    if trace.raw_action is not None:
        torque.plot(trace.times, trace.raw_action, color=colour, lw=0.8, label=f"{trace.label}: a")
    torque.plot(
        trace.times, trace.torque, color=colour, lw=0.5, alpha=0.6, label=f"{trace.label}: torque"
    )
