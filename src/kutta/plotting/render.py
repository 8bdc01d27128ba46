"""Frames for ``render_mode="rgb_array"``: the path so far, the body and its wake."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

#: Frame size [pixels] and resolution.
FRAME_INCHES = (4.0, 4.0)
FRAME_DPI = 100
#: Half-width of the view around the body [BL].
VIEW_HALF_WIDTH = 4.0


def render_frame(
    track: np.ndarray,
    outline: np.ndarray,
    wake: tuple[np.ndarray, np.ndarray] | None,
    title: str = "",
) -> np.ndarray:
    """Draw one frame and return it as (H, W, 3) uint8 RGB.

    Args:
        track: (T, 2) float64 world positions visited so far [BL].
        outline: (K, 2) float64 body outline in the world frame [BL].
        wake: world positions (M, 2) [BL] and circulations (M,) of the wake, or None.
        title: text above the axes.
    """
    figure = Figure(figsize=FRAME_INCHES, dpi=FRAME_DPI)
    canvas = FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    axes.plot(track[:, 0], track[:, 1], color="0.5", lw=1.0)
    if wake is not None and len(wake[1]) > 0:
        positions, circulation = wake
        colours = np.where(circulation > 0.0, "tab:red", "tab:blue")
        axes.scatter(positions[:, 0], positions[:, 1], s=2.0, c=colours)
    axes.fill(outline[:, 0], outline[:, 1], color="black")
    centre = outline.mean(axis=0)
    axes.set_xlim(centre[0] - VIEW_HALF_WIDTH, centre[0] + VIEW_HALF_WIDTH)
    axes.set_ylim(centre[1] - VIEW_HALF_WIDTH, centre[1] + VIEW_HALF_WIDTH)
    axes.set_aspect("equal")
    axes.set_xlabel("x [BL]")
    axes.set_ylabel("y [BL]")
    axes.set_title(title)
    canvas.draw()  # type: ignore[no-untyped-call]
    rgba = np.asarray(canvas.buffer_rgba())  # type: ignore[no-untyped-call]
    return rgba[:, :, :3].copy()
