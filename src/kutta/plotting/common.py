"""Shared figure helpers: atomic PNG saving, the finish of a figure, period averaging."""

from __future__ import annotations

import io
import os
from collections.abc import Iterable

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from kutta.fileio import write_bytes

#: Resolution of saved figures [dots per inch].
FIGURE_DPI = 150


def png_bytes(figure: Figure, tight: bool = True) -> bytes:
    """``figure`` rendered as PNG (Agg); ``tight`` crops it to what is drawn."""
    FigureCanvasAgg(figure)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=FIGURE_DPI, bbox_inches="tight" if tight else None)
    return buffer.getvalue()


def save_png(figure: Figure, path: str | os.PathLike[str]) -> None:
    """Render ``figure`` to PNG and write it to ``path`` atomically."""
    write_bytes(path, png_bytes(figure))


def finish_figure(figure: Figure, panels: Iterable[Axes], title: str, legend_size: int) -> Figure:
    """A grid and a legend (font size ``legend_size`` [pt]) on each of ``panels``,
    ``title`` over the figure if not empty, and a tight layout; returns ``figure``."""
    for axes in panels:
        axes.grid(alpha=0.3)
        axes.legend(fontsize=legend_size)
    if title:
        figure.suptitle(title)
    figure.tight_layout()
    return figure


def moving_average(values: np.ndarray, samples: int) -> np.ndarray:
    """Centred moving average over ``samples`` samples along axis 0 (valid part only).

    Args:
        values: (T, ...) float64 samples.
        samples: window length, 1 <= samples <= T.

    Returns:
        (T - samples + 1, ...) float64 averages.
    """
    cumulative = np.cumsum(np.concatenate([np.zeros_like(values[:1]), values]), axis=0)
    return np.asarray((cumulative[samples:] - cumulative[:-samples]) / samples)
