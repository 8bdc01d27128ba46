"""Figures of the reference validation cases (:mod:`kutta.validation.reference_cases`)."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from kutta.plotting.validation import case_figure, summary_figure
from kutta.validation.cases import CaseResult

#: Entry labels, in the cases' column order.
ENTRY_LABELS = ("m11", "m22", "m66", "m26 / |m22|")
#: Bars drawn on the Theodorsen figure (reference_cases: 3 %, 2 deg at dt 0.05, 3 deg at 0.1).
AMPLITUDE_BAR = 0.03
PHASE_BARS = (2.0, 3.0)


def theodorsen_figure(result: CaseResult) -> Figure:
    """Lift amplitude ratio and phase error against k, one line per time step, with bars.

    Uses arrays reduced_frequency (K,), time_step (S,), amplitude_error and phase_error
    (S, K) [relative, deg].
    """
    a = result.arrays
    k, steps = a["reduced_frequency"], a["time_step"]
    figure = Figure(figsize=(6.0, 6.0), layout="constrained")
    top, bottom = figure.subplots(2, 1, sharex=True)
    for i, dt in enumerate(steps):
        top.plot(k, 1.0 + a["amplitude_error"][i], "o-", label=f"kutta, dt = {dt:g}")
        bottom.plot(k, a["phase_error"][i], "o-", label=f"kutta, dt = {dt:g}")
    top.axhspan(1.0 - AMPLITUDE_BAR, 1.0 + AMPLITUDE_BAR, color="0.9", label="bar (3 %)")
    top.axhline(1.0, color="0.3", linewidth=0.8)
    for bar, style in zip(PHASE_BARS, ("--", ":"), strict=True):
        bottom.axhline(bar, color="0.5", linestyle=style, label=f"bar +-{bar:g} deg")
        bottom.axhline(-bar, color="0.5", linestyle=style)
    bottom.axhline(0.0, color="0.3", linewidth=0.8)
    top.set_xscale("log")
    top.set_ylabel("|CL| / |CL Theodorsen|")
    bottom.set_ylabel("phase error [deg]")
    bottom.set_xlabel("reduced frequency k = omega c / 2U")
    top.legend(loc="best", fontsize="small")
    bottom.legend(loc="best", fontsize="small")
    top.set_title(result.name)
    return figure


def _error_axes(axes: Axes, panels: np.ndarray, errors: np.ndarray, title: str) -> None:
    """|errors| (K, 4) against panels (K,) on log-log axes, with 1/N and 1/N^2 guides."""
    size = np.maximum(np.abs(errors), 1e-16)
    for column, label in enumerate(ENTRY_LABELS):
        axes.loglog(panels, size[:, column], "o-", label=label)
    top = float(np.max(size[0]))
    axes.loglog(panels, top * panels[0] / panels, "--", color="0.5", label="1 / N")
    axes.loglog(panels, top * (panels[0] / panels) ** 2, ":", color="0.5", label="1 / N^2")
    axes.set_xlabel("panels N")
    axes.set_ylabel("|relative error|")
    axes.set_title(title)
    axes.legend(loc="best", fontsize="small")


def added_mass_convergence_figure(result: CaseResult) -> Figure:
    """Relative errors of m11, m22, m66, m26 against the panel count, with the tolerance.

    Uses arrays panels (K,) and relative_error (K, 4), or joukowski_error and naca_error
    (K, 4) for the order case (one panel each).
    """
    a = result.arrays
    panels = np.asarray(a["panels"], dtype=np.float64)
    if "relative_error" in a:
        figure = Figure(figsize=(6.0, 4.0))
        axes = figure.add_subplot()
        _error_axes(axes, panels, a["relative_error"], result.name)
        axes.axhline(result.tolerance, color="tab:red", linewidth=0.8)
        return figure
    figure = Figure(figsize=(10.0, 4.0), layout="constrained")
    left, right = figure.subplots(1, 2)
    _error_axes(left, panels, a["joukowski_error"], "Joukowski 12 % (exact)")
    _error_axes(right, panels, a["naca_error"], "NACA 0018 (Richardson)")
    return figure


def reference_case_figure(result: CaseResult) -> Figure:
    """The figure of one reference case (a summary bar for an unknown layout)."""
    a = result.arrays
    if "reduced_frequency" in a:
        return theodorsen_figure(result)
    if "relative_error" in a or "joukowski_error" in a:
        return added_mass_convergence_figure(result)
    return summary_figure(result)


def any_case_figure(result: CaseResult) -> Figure:
    """The figure of any validation case: the reference layouts here, the others'
    from :func:`kutta.plotting.validation.case_figure`."""
    a = result.arrays
    if "reduced_frequency" in a or "relative_error" in a or "joukowski_error" in a:
        return reference_case_figure(result)
    return case_figure(result)
