"""The paper's Fig. 2b: the swimmer's path, its wake, and the (u, omega) limit cycle."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure


def swimmer_figure(
    x: np.ndarray,
    y: np.ndarray,
    u: np.ndarray,
    omega: np.ndarray,
    wake_positions: np.ndarray,
    wake_circulations: np.ndarray,
    outline: np.ndarray | None = None,
    window_start: int = 0,
) -> Figure:
    """Path (black), wake vortices coloured by sign, limit cycle in (u, omega) as an inset.

    Args:
        x, y: (T,) path of the reference point, world [BL].
        u, omega: (T,) surge speed [BL/s] and yaw rate [rad/s].
        wake_positions: (M, 2) world [BL]; wake_circulations: (M,) CCW positive.
        outline: (K, 2) body outline at the end, world [BL], optional.
        window_start: first sample of the inset's (u, omega) curve (the settled part).
    """
    figure = Figure(figsize=(8.0, 6.0))
    axes = figure.add_subplot()
    positive = wake_circulations > 0.0
    strength = np.abs(wake_circulations)
    size = 2.0 + 30.0 * strength / max(float(strength.max(initial=0.0)), 1e-12)
    axes.scatter(
        wake_positions[positive, 0],
        wake_positions[positive, 1],
        s=size[positive],
        color="tab:red",
        alpha=0.6,
        linewidths=0,
        label="CCW vortices",
    )
    axes.scatter(
        wake_positions[~positive, 0],
        wake_positions[~positive, 1],
        s=size[~positive],
        color="tab:blue",
        alpha=0.6,
        linewidths=0,
        label="CW vortices",
    )
    axes.plot(x, y, "k-", linewidth=1.0, label="path")
    if outline is not None:
        axes.fill(outline[:, 0], outline[:, 1], color="0.2")
    axes.set_aspect("equal", adjustable="datalim")
    axes.set_xlabel("x [BL]")
    axes.set_ylabel("y [BL]")
    axes.legend(loc="upper left", fontsize="small")
    inset = axes.inset_axes((0.62, 0.62, 0.36, 0.36))
    inset.plot(u[window_start:], omega[window_start:], "-", color="tab:purple", linewidth=0.8)
    inset.set_xlabel("u [BL/s]", fontsize="small")
    inset.set_ylabel("omega [rad/s]", fontsize="small")
    inset.tick_params(labelsize="x-small")
    return figure
