"""The paper's Fig. 3: the fitted surrogate against its data, from arrays.

Fig. 3a: limit cycles in the reduced velocity space ``(u, omega)`` of the data (the
swimmer, blue) and of the fitted sleigh (red), one panel per forcing amplitude. Fig. 3b:
the vector field ``(du/dt, domega/dt)`` of both along the cycle, against time.

Axes carry units: u [BL/s], omega [rad/s], t [s] for the swimmer's and measured robots'
data (and the sleigh fitted to them, which inherits their units), ``[-]`` for data recorded
from the dimensionless sleigh (:data:`SLEIGH_UNITS`).

The functions build :class:`matplotlib.figure.Figure` objects directly (no pyplot, no
backend selection); :func:`kutta.plotting.common.png_bytes` renders them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from kutta.errors import ParameterError

#: Colours of the paper's Fig. 3: the swimmer (data) blue, the surrogate red.
DATA_COLOUR = "tab:blue"
MODEL_COLOUR = "tab:red"


@dataclass(frozen=True)
class Units:
    """Units of the axes, as written in the labels: u, omega, t, du/dt and domega/dt."""

    speed: str = "BL/s"
    rate: str = "rad/s"
    time: str = "s"
    acceleration: str = "BL/s^2"
    angular_acceleration: str = "rad/s^2"


#: The swimmer's (and a robot's) units: BL/s, rad/s, s.
SWIMMER_UNITS = Units()
#: The dimensionless sleigh.
SLEIGH_UNITS = Units("-", "-", "-", "-", "-")


@dataclass(frozen=True)
class CyclePanel:
    """One panel of Fig. 3a: the last part of the data's and the model's trajectories.

    Attributes:
        title: panel title, e.g. ``"tau = 1.0 sin t"``.
        data_u, data_omega: (N,) float64 u and omega of the data (swimmer [BL/s, rad/s] or
            sleigh [-]).
        model_u, model_omega: (M,) float64 u and omega of the fitted sleigh (the data's units).
        units: units of the axes.
    """

    title: str
    data_u: np.ndarray
    data_omega: np.ndarray
    model_u: np.ndarray
    model_omega: np.ndarray
    units: Units = SWIMMER_UNITS


@dataclass(frozen=True)
class VectorFieldPanel:
    """One column of Fig. 3b: ``du/dt`` and ``domega/dt`` of data and model over time.

    Attributes:
        title: column title.
        data_t, data_du, data_domega: (N,) float64 time and derivatives of the data.
        model_t, model_du, model_domega: (M,) float64 time and derivatives of the model.
        units: units of u, omega and t (the derivatives' follow).
    """

    title: str
    data_t: np.ndarray
    data_du: np.ndarray
    data_domega: np.ndarray
    model_t: np.ndarray
    model_du: np.ndarray
    model_domega: np.ndarray
    units: Units = SWIMMER_UNITS


def _check_pair(title: str, first: np.ndarray, second: np.ndarray, names: str) -> None:
    """Refuse arrays that are not 1-D and of one length."""
    a, b = np.asarray(first), np.asarray(second)
    if a.ndim != 1 or a.shape != b.shape or a.size == 0:
        raise ParameterError(
            f"{title!r}: {names} must be non-empty 1-D arrays of one length, got {a.shape} "
            f"and {b.shape}"
        )


def limit_cycle_figure(panels: Sequence[CyclePanel]) -> Figure:
    """Fig. 3a: one ``(u, omega)`` panel per amplitude, data blue and model red."""
    if not panels:
        raise ParameterError("limit_cycle_figure needs at least one panel")
    figure = Figure(figsize=(4.5 * len(panels), 4.0), layout="constrained")
    axes = figure.subplots(1, len(panels), squeeze=False)[0]
    for ax, panel in zip(axes, panels, strict=True):
        _check_pair(panel.title, panel.data_u, panel.data_omega, "data_u, data_omega")
        _check_pair(panel.title, panel.model_u, panel.model_omega, "model_u, model_omega")
        ax.plot(panel.data_u, panel.data_omega, color=DATA_COLOUR, label="data")
        ax.plot(panel.model_u, panel.model_omega, color=MODEL_COLOUR, label="fitted sleigh")
        ax.set_xlabel(f"u [{panel.units.speed}]")
        ax.set_ylabel(f"omega [{panel.units.rate}]")
        ax.set_title(panel.title)
        ax.legend(loc="best")
    return figure


def vector_field_figure(panels: Sequence[VectorFieldPanel]) -> Figure:
    """Fig. 3b: ``du/dt`` (top) and ``domega/dt`` (bottom) against time, one column each."""
    if not panels:
        raise ParameterError("vector_field_figure needs at least one panel")
    figure = Figure(figsize=(5.0 * len(panels), 5.0), layout="constrained")
    axes = figure.subplots(2, len(panels), squeeze=False, sharex="col")
    for column, panel in enumerate(panels):
        for name, t, values in (
            ("data du", panel.data_t, panel.data_du),
            ("data domega", panel.data_t, panel.data_domega),
            ("model du", panel.model_t, panel.model_du),
            ("model domega", panel.model_t, panel.model_domega),
        ):
            _check_pair(panel.title, t, values, f"t and {name}")
        top, bottom = axes[0, column], axes[1, column]
        top.plot(panel.data_t, panel.data_du, color=DATA_COLOUR, label="data")
        top.plot(panel.model_t, panel.model_du, color=MODEL_COLOUR, label="fitted sleigh")
        bottom.plot(panel.data_t, panel.data_domega, color=DATA_COLOUR)
        bottom.plot(panel.model_t, panel.model_domega, color=MODEL_COLOUR)
        units = panel.units
        top.set_ylabel(f"du/dt [{units.acceleration}]")
        bottom.set_ylabel(f"domega/dt [{units.angular_acceleration}]")
        bottom.set_xlabel(f"t [{units.time}]")
        top.set_title(panel.title)
        top.legend(loc="best")
    return figure
