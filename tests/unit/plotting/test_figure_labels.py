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
from kutta.plotting.tracking import (
    StationTrace,
    TrackingCase,
    TrackingTrace,
    station_figure,
    tracking_figure,
)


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


def test_the_path_panel_names_d_and_draws_the_ideal_pursuer_and_progress_speed() -> None:
    reference = np.column_stack([np.linspace(0, 10, 20), np.zeros(20)])
    base = _trace("swimmer")
    along = np.full(base.times.size, 0.9)
    trace = TrackingTrace(
        base.label,
        base.times,
        base.position,
        base.u,
        base.u_reference,
        base.torque,
        base.raw_action,
        base.torque_limit,
        along,
    )
    ideal = np.column_stack([np.linspace(0, 10, 50), np.full(50, 0.3)])
    figure = tracking_figure([TrackingCase("square", reference, [trace], 10.0, ideal)])
    path = next(ax for ax in figure.axes if ax.get_title().startswith("(p)"))
    assert path.get_title() == "(p) square: path, d = 10 BL"
    lines = {line.get_label(): line for line in path.get_lines()}
    assert lines["ideal pursuer (floor)"].get_linestyle() == ":"
    np.testing.assert_array_equal(lines["ideal pursuer (floor)"].get_ydata(), ideal[:, 1])
    speed = next(ax for ax in figure.axes if ax.get_title().startswith("(v)"))
    assert speed.get_title().endswith("along the path dotted")
    progress = {line.get_label(): line for line in speed.get_lines()}["swimmer: along the path"]
    assert progress.get_linestyle() == ":"
    # Without d, the ideal or the progress speed, the figure is the paper's.
    plain = tracking_figure([TrackingCase("line", reference, [base])])
    assert {ax.get_title() for ax in plain.axes} >= {
        "(p) line: path",
        "(v) speed, reference dashed",
    }


def test_station_figure_panels_carry_units_and_the_station() -> None:
    t = np.linspace(0.1, 20.0, 200)
    trace = StationTrace(
        "sleigh", t, np.column_stack([t, np.sin(t)]), np.abs(np.sin(t)), 0.1 * np.sin(t), t
    )
    figure = station_figure(trace, (5.0, 0.0), 0.5, 2.0, 4.0, np.zeros((3, 2)))
    titles = {ax.get_title(): ax for ax in figure.axes}
    assert set(titles) == {
        "(p) path about the station",
        "(r) distance from the point",
        "(h) heading error",
        "(T) applied torque",
    }
    assert titles["(r) distance from the point"].get_ylabel() == "distance [BL]"
    assert titles["(h) heading error"].get_ylabel() == "psi - theta [deg]"
    heading = titles["(h) heading error"].get_lines()[0]
    np.testing.assert_allclose(heading.get_ydata(), np.degrees(0.1 * np.sin(t)))
    plane = {line.get_label() for line in titles["(p) path about the station"].get_lines()}
    assert {"station", "near radius 2 BL", "ideal keeper (floor)", "sleigh"} <= plane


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
