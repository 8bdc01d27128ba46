"""The paper's Fig. 9: pure-pursuit path tracking, one column per path.

Each column has three panels, as in the paper: (p) the swum path against the reference
path, (v) the speed against the reference speed (dashed), (T) the actor's raw output
before the attenuation (what the paper plots) and the torque applied after it, in two
colours, with the limits +-tau_m dashed. Torques are in the model's nondimensional units:
the sleigh's dimensionless torque, or on the swimmer mass BL^2 / s^2 per unit span with the
fluid density 1 mass / BL^2 (``docs/panel-method.md``), the units ``tau_m = 4`` is given in.
Several traces (e.g. policies trained with and without the heading curriculum) overlay in
one column. Functions take arrays and return :class:`matplotlib.figure.Figure` objects (no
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

#: Colours of the actor's raw output, trace by trace: none equals the trace's own colour in
#: :data:`~kutta.plotting.learning.COLOURS`, which the applied torque is drawn in.
RAW_COLOURS = ("tab:orange", "0.55", "tab:pink", "tab:olive", "tab:cyan", "tab:brown")
#: Label of the torque axis.
TORQUE_LABEL = "torque tau [nondimensional model units]"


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
        torque_limit: ``tau_m`` [-], drawn as dashed lines at +-tau_m, or None (not drawn).
    """

    label: str
    times: np.ndarray
    position: np.ndarray
    u: np.ndarray
    u_reference: np.ndarray
    torque: np.ndarray
    raw_action: np.ndarray | None = None
    torque_limit: float | None = None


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
            _draw_torque(torque, trace, colour, RAW_COLOURS[index % len(RAW_COLOURS)])
        limits = sorted({trace.torque_limit for trace in case.traces if trace.torque_limit})
        for limit in limits:
            for sign in (1.0, -1.0):
                torque.axhline(
                    sign * limit,
                    color="0.3",
                    ls="--",
                    lw=0.9,
                    label=f"+-tau_m = {limit:g}" if sign > 0 else None,
                )
        path.set(xlabel="x [BL]", ylabel="y [BL]", title=f"(p) {case.name}: path")
        path.set_aspect("equal", adjustable="datalim")
        speed.set(xlabel="t [s]", ylabel="u [BL/s]", title="(v) speed, reference dashed")
        torque.set(
            xlabel="t [s]", ylabel=TORQUE_LABEL, title="(T) raw actor output a, applied torque"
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


def _draw_torque(torque: Axes, trace: TrackingTrace, colour: str, raw_colour: str) -> None:
    """The raw actor output (``raw_colour``) and the applied torque (``colour``) of a trace."""
    if trace.raw_action is not None:
        torque.plot(
            trace.times,
            trace.raw_action,
            color=raw_colour,
            lw=0.8,
            label=f"{trace.label}: raw output a",
        )
    torque.plot(
        trace.times, trace.torque, color=colour, lw=0.8, label=f"{trace.label}: applied torque"
    )
