"""The paper's Fig. 9: pure-pursuit path tracking, one column per path.

Each column has three panels, as in the paper: (p) the swum path against the reference
path, (v) the speed against the reference speed (dashed), (T) the actor's raw output
before the attenuation (what the paper plots) and the torque applied after it, in two
colours, with the limits +-tau_m dashed. Beyond the paper, a column may also show the ideal
pursuer's path (the pursuit-geometry floor, dotted) and a trace its progress speed along the
path (dotted, beside the body-frame u), and the column's title names pure pursuit's d.
Torques are in the model's nondimensional units: the sleigh's dimensionless torque, or on
the swimmer mass BL^2 / s^2 per unit span with the fluid density 1 mass / BL^2
(``docs/panel-method.md``), the units ``tau_m = 4`` is given in.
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
        progress_speed: (T,) float64 speed along the path [BL/s]
            (:func:`kutta.tracking.progress_speed`), drawn dotted, or None.
    """

    label: str
    times: np.ndarray
    position: np.ndarray
    u: np.ndarray
    u_reference: np.ndarray
    torque: np.ndarray
    raw_action: np.ndarray | None = None
    torque_limit: float | None = None
    progress_speed: np.ndarray | None = None


@dataclass(frozen=True)
class TrackingCase:
    """One column of the figure: a reference path and the traces that tracked it.

    Attributes:
        name: column title (e.g. ``"line"``).
        reference: (N, 2) float64 world-frame points of the reference path [BL].
        traces: the trajectories drawn over it.
        sight_horizon: pure pursuit's d [BL], named in the title, or None.
        ideal: (M, 2) float64 world-frame path of the ideal pursuer [BL]
            (:func:`kutta.tracking.ideal_pursuit`), drawn dotted, or None.
    """

    name: str
    reference: np.ndarray
    traces: Sequence[TrackingTrace]
    sight_horizon: float | None = None
    ideal: np.ndarray | None = None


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
        if case.ideal is not None:
            path.plot(
                case.ideal[:, 0],
                case.ideal[:, 1],
                color="0.2",
                ls=":",
                lw=1.0,
                label="ideal pursuer (floor)",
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
        horizon = f", d = {case.sight_horizon:g} BL" if case.sight_horizon is not None else ""
        path.set(xlabel="x [BL]", ylabel="y [BL]", title=f"(p) {case.name}: path{horizon}")
        path.set_aspect("equal", adjustable="datalim")
        speed.set(
            xlabel="t [s]",
            ylabel="u [BL/s]",
            title="(v) speed, reference dashed"
            + (", along the path dotted" if any(_along(t) for t in case.traces) else ""),
        )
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
    if trace.progress_speed is not None:
        speed.plot(
            trace.times,
            trace.progress_speed,
            color=colour,
            ls=":",
            lw=1.2,
            label=f"{trace.label}: along the path",
        )
    speed.plot(
        trace.times,
        trace.u_reference,
        color=colour if not first else "0.3",
        ls="--",
        lw=1.0,
        label="reference" if first else None,
    )


def _along(trace: TrackingTrace) -> bool:
    """Whether ``trace`` carries its progress speed."""
    return trace.progress_speed is not None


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


@dataclass(frozen=True)
class StationTrace:
    """One station-keeping run of T control steps (beyond the paper).

    Attributes:
        label: legend entry.
        times: (T,) float64 time after each step [s].
        position: (T, 2) float64 world-frame position of the body's centre [BL].
        distance: (T,) float64 distance from the station point [BL].
        heading_error: (T,) float64 wrap(psi - theta) [rad], psi the station heading.
        torque: (T,) float64 torque applied during each step [-].
    """

    label: str
    times: np.ndarray
    position: np.ndarray
    distance: np.ndarray
    heading_error: np.ndarray
    torque: np.ndarray


def station_figure(
    trace: StationTrace,
    point: tuple[float, float],
    heading: float,
    near_radius: float,
    transient: float,
    ideal: np.ndarray | None = None,
) -> Figure:
    """Station keeping in four panels: (p) the swum path about the station point (its
    heading an arrow, its near radius a circle, the ideal keeper dotted), (r) the distance
    from the point, (h) the heading error [deg], (T) the applied torque; the transient
    [s] is shaded on the time panels."""
    figure = Figure(figsize=(10.0, 8.0))
    plane, distance, error, torque = (figure.add_subplot(2, 2, k) for k in range(1, 5))
    plane.plot(*trace.position.T, color=COLOURS[0], lw=0.9, label=trace.label)
    if ideal is not None:
        plane.plot(*ideal.T, color="0.2", ls=":", lw=1.0, label="ideal keeper (floor)")
    angles = np.linspace(0.0, 2.0 * np.pi, 121)
    plane.plot(
        point[0] + near_radius * np.cos(angles),
        point[1] + near_radius * np.sin(angles),
        color="0.5",
        ls="--",
        lw=1.0,
        label=f"near radius {near_radius:g} BL",
    )
    plane.plot(*point, marker="x", color="k", ls="none", label="station")
    arrow = max(near_radius, 1.0)
    plane.annotate(
        "",
        xy=(point[0] + arrow * np.cos(heading), point[1] + arrow * np.sin(heading)),
        xytext=point,
        arrowprops={"arrowstyle": "->", "color": "k"},
    )
    plane.set(xlabel="x [BL]", ylabel="y [BL]", title="(p) path about the station")
    plane.set_aspect("equal", adjustable="datalim")
    distance.plot(trace.times, trace.distance, color=COLOURS[0], lw=0.8, label=trace.label)
    distance.set(xlabel="t [s]", ylabel="distance [BL]", title="(r) distance from the point")
    error.plot(
        trace.times, np.degrees(trace.heading_error), color=COLOURS[0], lw=0.8, label=trace.label
    )
    error.set(xlabel="t [s]", ylabel="psi - theta [deg]", title="(h) heading error")
    torque.plot(trace.times, trace.torque, color=COLOURS[0], lw=0.8, label=trace.label)
    torque.set(xlabel="t [s]", ylabel=TORQUE_LABEL, title="(T) applied torque")
    for axes in (distance, error, torque):
        axes.axvspan(0.0, transient, color="0.9", label=f"transient ({transient:g} s)")
    return finish_figure(figure, (plane, distance, error, torque), "station keeping", 7)
