"""Figures of the RL stages: learning curves (Fig. 5a/5b, 6a, 7a, 8a) and evaluations of a
policy (Fig. 5c/5d, 6, 7, 8b-d): limit cycles, u(t) against u_t, theta(t), reward per step.

Functions take arrays and return :class:`matplotlib.figure.Figure` objects (no pyplot);
save them with :func:`kutta.plotting.common.save_png`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from kutta.plotting.common import finish_figure

#: Colours of successive curves (the paper's blue, black, red first).
COLOURS = ("tab:blue", "black", "tab:red", "tab:green", "tab:purple", "tab:orange")


@dataclass(frozen=True)
class EvaluationTrace:
    """One deterministic episode of a policy.

    Attributes:
        u_target: target speed u_t [BL/s].
        times: (T + 1,) float64 [s].
        u: (T + 1,) float64 body-frame forward speed [BL/s].
        omega: (T + 1,) float64 yaw rate [rad/s].
        theta: (T + 1,) float64 world-frame heading [rad].
        theta_target: target heading [rad].
        rewards: (T,) float64 eq. (13) reward of each step.
        torque: (T,) float64 torque on the body [-].
    """

    u_target: float
    times: np.ndarray
    u: np.ndarray
    omega: np.ndarray
    theta: np.ndarray
    theta_target: float
    rewards: np.ndarray
    torque: np.ndarray


def learning_curves(
    curves: Mapping[str, tuple[np.ndarray, np.ndarray]],
    ylabel: str = "epoch reward",
    title: str = "",
    band: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None,
) -> Figure:
    """Reward against iteration, one line per label (Fig. 5a/5b style).

    Args:
        curves: label -> ((N,) iterations, (N,) rewards).
        ylabel: axis label.
        title: figure title.
        band: label -> ((N,) low, (N,) high) shaded spread (e.g. across seeds).
    """
    figure = Figure(figsize=(6.0, 4.0))
    axes = figure.add_subplot()
    for index, (label, (iterations, rewards)) in enumerate(curves.items()):
        colour = COLOURS[index % len(COLOURS)]
        axes.plot(iterations, rewards, color=colour, lw=1.0, label=label)
        if band is not None and label in band:
            low, high = band[label]
            axes.fill_between(iterations, low, high, color=colour, alpha=0.2, lw=0)
    axes.set_xlabel("iteration (epoch)")
    axes.set_ylabel(ylabel)
    axes.set_title(title)
    axes.grid(alpha=0.3)
    if curves:
        axes.legend()
    return figure


def policy_evaluation(
    traces: Sequence[EvaluationTrace], transient: float, title: str = ""
) -> Figure:
    """Four panels: (u, omega) after ``transient`` [s], u(t) with u_t, theta(t), reward.

    The limit-cycle panel drops the first ``transient`` seconds (the paper drops 50 s).
    """
    figure = Figure(figsize=(11.0, 8.0))
    cycle, speed, heading, reward = (figure.add_subplot(2, 2, k) for k in range(1, 5))
    for index, trace in enumerate(traces):
        colour = COLOURS[index % len(COLOURS)]
        label = f"u_t = {trace.u_target:g}"
        keep = trace.times >= transient
        cycle.plot(trace.omega[keep], trace.u[keep], color=colour, lw=0.8, label=label)
        speed.plot(trace.times, trace.u, color=colour, lw=0.8, label=label)
        speed.axhline(trace.u_target, color=colour, ls="--", lw=0.8)
        heading.plot(trace.times, trace.theta, color=colour, lw=0.8, label=label)
        heading.axhline(trace.theta_target, color="0.5", ls="--", lw=0.8)
        reward.plot(trace.times[1:], trace.rewards, color=colour, lw=0.8, label=label)
    cycle.set(
        xlabel="omega [rad/s]", ylabel="u [BL/s]", title=f"limit cycles (t >= {transient:g} s)"
    )
    speed.set(xlabel="t [s]", ylabel="u [BL/s]", title="speed and target (dashed)")
    heading.set(xlabel="t [s]", ylabel="theta [rad]", title="heading")
    reward.set(xlabel="t [s]", ylabel="reward per step", title="reward, eq. (13)")
    return finish_figure(figure, (cycle, speed, heading, reward), title, 8)
