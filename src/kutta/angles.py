"""Angle helpers. Angles are radians inside kutta; degrees appear only at the CLI."""

from __future__ import annotations

from typing import overload

import numpy as np


@overload
def wrap_angle(angle: float) -> float: ...
@overload
def wrap_angle(angle: np.ndarray) -> np.ndarray: ...
def wrap_angle(angle: float | np.ndarray) -> float | np.ndarray:
    """Wrap an angle [rad] into the half-open interval (-pi, pi].

    >>> wrap_angle(np.pi), wrap_angle(-np.pi), round(wrap_angle(3 * np.pi / 2), 6)
    (3.141592653589793, 3.141592653589793, -1.570796)
    """
    wrapped = np.pi - np.mod(np.pi - np.asarray(angle, dtype=np.float64), 2.0 * np.pi)
    if np.ndim(wrapped) == 0:
        return float(wrapped)
    return wrapped
