"""Fig. 9's torque panel and Fig. 3's axes: labels, legends, line colours (no images)."""

from __future__ import annotations

import numpy as np
from matplotlib.colors import to_rgba

from kutta.plotting.identify import (
    SLEIGH_UNITS,
    CyclePanel,
    VectorFieldPanel,
    limit_cycle_figure,
    vector_field_figure,
)
from kutta.plotting.tracking import TrackingCase, TrackingTrace, tracking_figure


def _trace(label: str, limit: float | None = 4.0) -> TrackingTrace:
    times = np.linspace(0.1, 10.0, 100)
    raw = 6.0 * np.sin(times)
    return TrackingTrace(
        label,
        times,
        np.column_stack([times, 0.1 * times]),
        np.full(times.size, 1.0),
        np.full(times.size, 1.2),
        4.0 * np.tanh(raw / 4.0),
        raw,
        limit,
    )


def _torque_axes(figure: object, column: int = 0) -> object:
    axes = figure.axes  # type: ignore[attr-defined]
    return [ax for ax in axes if ax.get_title().startswith("(T)")][column]


def test_torque_panel_shows_raw_and_applied_in_two_colours_with_limits() -> None:
    reference = np.column_stack([np.linspace(0, 10, 20), np.zeros(20)])
    figure = tracking_figure([TrackingCase("line", reference, [_trace("swimmer")])])
    torque = _torque_axes(figure)
    assert "torque" in torque.get_ylabel()
    assert "nondimensional" in torque.get_ylabel()
    assert torque.get_xlabel() == "t [s]"
    lines = {line.get_label(): line for line in torque.get_lines()}
    raw, applied = lines["swimmer: raw output a"], lines["swimmer: applied torque"]
    assert to_rgba(raw.get_color()) != to_rgba(applied.get_color())
    limits = [line for line in torque.get_lines() if line.get_linestyle() == "--"]
    assert sorted(float(line.get_ydata()[0]) for line in limits) == [-4.0, 4.0]
    legend = [text.get_text() for text in torque.get_legend().get_texts()]
    assert legend == ["swimmer: raw output a", "swimmer: applied torque", "+-tau_m = 4"]
    assert np.max(np.abs(applied.get_ydata())) <= 4.0 < np.max(np.abs(raw.get_ydata()))


def test_torque_panel_colours_stay_distinct_across_traces() -> None:
    reference = np.column_stack([np.linspace(0, 10, 20), np.zeros(20)])
    traces = [_trace("with"), _trace("without")]
    figure = tracking_figure([TrackingCase("line", reference, traces)])
    torque = _torque_axes(figure)
    solid = [line for line in torque.get_lines() if line.get_linestyle() == "-"]
    assert len(solid) == 4
    assert len({to_rgba(line.get_color()) for line in solid}) == 4
    assert len([line for line in torque.get_lines() if line.get_linestyle() == "--"]) == 2


def test_torque_panel_without_a_limit_draws_no_dashed_lines() -> None:
    reference = np.column_stack([np.linspace(0, 10, 20), np.zeros(20)])
    figure = tracking_figure([TrackingCase("line", reference, [_trace("sleigh", None)])])
    assert all(line.get_linestyle() == "-" for line in _torque_axes(figure).get_lines())


def test_fig3_axes_carry_units() -> None:
    t = np.linspace(0.0, 6.0, 30)
    cycle = CyclePanel("swimmer", np.sin(t), np.cos(t), np.sin(t), np.cos(t))
    (ax,) = limit_cycle_figure([cycle]).axes
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("u [BL/s]", "omega [rad/s]")
    field = VectorFieldPanel("sleigh", t, t, t, t, t, t, SLEIGH_UNITS)
    top, bottom = vector_field_figure([field]).axes
    assert top.get_ylabel() == "du/dt [-]"
    assert (bottom.get_ylabel(), bottom.get_xlabel()) == ("domega/dt [-]", "t [-]")
    swimmer = VectorFieldPanel("swimmer", t, t, t, t, t, t)
    top, bottom = vector_field_figure([swimmer]).axes
    assert top.get_ylabel() == "du/dt [BL/s^2]"
    assert (bottom.get_ylabel(), bottom.get_xlabel()) == ("domega/dt [rad/s^2]", "t [s]")
