"""Figures of the panel method's validation cases, from :class:`CaseResult` arrays."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from kutta.validation.cases import CaseResult


def wagner_figure(
    s: np.ndarray, ratio: np.ndarray, s_exact: np.ndarray, phi_exact: np.ndarray
) -> Figure:
    """Lift after an impulsive start / steady lift against reduced time, with Wagner's.

    Args: s (T,) reduced time 2 U t / c; ratio (T,) L / L_steady; s_exact, phi_exact (K,).
    """
    figure = Figure(figsize=(6.0, 4.0))
    axes = figure.add_subplot()
    axes.plot(s, ratio, "-", color="tab:blue", label="kutta panel method")
    fine = np.linspace(0.0, float(s.max()), 400)
    jones = 1.0 - 0.165 * np.exp(-0.0455 * fine) - 0.335 * np.exp(-0.3 * fine)
    axes.plot(fine, jones, "--", color="0.4", label="Jones' approximation")
    keep = s_exact <= s.max()
    axes.plot(s_exact[keep], phi_exact[keep], "ko", label="Wagner (exact)")
    axes.set_ylim(0.4, 1.1)
    axes.set_xlabel("reduced time s = 2Ut/c")
    axes.set_ylabel("L / L_steady")
    axes.legend(loc="lower right")
    axes.set_title("Impulsive start at 5 deg")
    return figure


def pressure_figure(
    x: np.ndarray, cp: np.ndarray, x_exact: np.ndarray, cp_exact: np.ndarray
) -> Figure:
    """Cp of the panel method (N,) at x/c (N,) against the exact Joukowski distribution."""
    figure = Figure(figsize=(6.0, 4.0))
    axes = figure.add_subplot()
    axes.plot(x_exact, cp_exact, "-", color="0.3", label="exact (conformal map)")
    axes.plot(x, cp, ".", color="tab:red", markersize=3, label="kutta panel method")
    axes.invert_yaxis()
    axes.set_xlabel("x / c")
    axes.set_ylabel("Cp")
    axes.legend()
    axes.set_title("Joukowski foil at 5 deg")
    return figure


def added_mass_figure(panels: np.ndarray, values: np.ndarray, exact: np.ndarray) -> Figure:
    """Rotational added mass m66 (K,) of the ellipse against panel count (K,), and exact."""
    figure = Figure(figsize=(6.0, 4.0))
    axes = figure.add_subplot()
    error = np.abs(values / exact - 1.0)
    axes.loglog(panels, error, "o-", label="|m66 / exact - 1|")
    axes.loglog(panels, error[0] * panels[0] / panels, "--", color="0.5", label="1 / N")
    axes.set_xlabel("panels N")
    axes.set_ylabel("relative error")
    axes.legend()
    axes.set_title("Ellipse rotational added mass")
    return figure


def summary_figure(result: CaseResult) -> Figure:
    """A bar of |error| against the tolerance, for cases with no curve to draw."""
    figure = Figure(figsize=(4.0, 3.0))
    axes = figure.add_subplot()
    values = [max(abs(result.error), 1e-18), result.tolerance]
    axes.bar(
        ["|error|", "tolerance"], values, color=["tab:green" if result.passed else "tab:red", "0.6"]
    )
    axes.set_yscale("log")
    axes.set_title(result.name)
    return figure


def case_figure(result: CaseResult) -> Figure:
    """The figure of one validation case."""
    a = result.arrays
    if "ratio" in a:
        return wagner_figure(a["s"], a["ratio"], a["s_exact"], a["phi_exact"])
    if "cp" in a:
        return pressure_figure(a["x"], a["cp"], a["x_exact"], a["cp_exact"])
    if "m66" in a:
        return added_mass_figure(a["panels"], a["m66"], a["exact"])
    return summary_figure(result)
