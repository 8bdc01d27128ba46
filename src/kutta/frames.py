"""Frames and angles: the body frame, the world frame, and angles wrapped to (-pi, pi].

Every body in kutta (the sleigh, the swimming foil) has a body frame with its origin at
the body's reference point and X_b along its axis, turned by the heading ``theta`` [rad]
(counter-clockwise from the world X axis). A vector with body-frame components ``p_b``
has world-frame components ``R(theta) p_b``; a point at body-frame coordinates ``p_b``
of a body at world position ``c`` is at ``c + R(theta) p_b`` in the world.

Pure numpy, no state: the physics, the environments and the analyses share these.
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np


def rotation(heading: float) -> np.ndarray:
    """(2, 2) float64 rotation R(heading): body-frame components -> world-frame components.

    >>> rotation(math.pi / 2).round(12)
    array([[ 0., -1.],
           [ 1.,  0.]])
    """
    c, s = math.cos(heading), math.sin(heading)
    return np.array([[c, -s], [s, c]])


def to_world(points_body: np.ndarray, position: np.ndarray, heading: float) -> np.ndarray:
    """(P, 2) float64 world coordinates [BL] of (P, 2) body-frame points [BL].

    Args:
        points_body: (P, 2) coordinates in the body frame.
        position: (2,) world position of the body frame's origin.
        heading: heading of the body frame [rad].
    """
    return np.asarray(points_body @ rotation(heading).T + position)


def to_body(points_world: np.ndarray, position: np.ndarray, heading: float) -> np.ndarray:
    """(P, 2) float64 body-frame coordinates [BL] of (P, 2) world points [BL].

    The inverse of :func:`to_world`: ``to_body(to_world(p, c, h), c, h) == p`` up to
    round-off.
    """
    return np.asarray((points_world - position) @ rotation(heading))


@overload
def wrap_angle(angle: float) -> float: ...
@overload
def wrap_angle(angle: np.ndarray) -> np.ndarray: ...
def wrap_angle(angle: float | np.ndarray) -> float | np.ndarray:
    """Wrap an angle [rad] (a float or an array of any shape) into (-pi, pi].

    >>> wrap_angle(np.pi), wrap_angle(-np.pi), round(wrap_angle(3 * np.pi / 2), 6)
    (3.141592653589793, 3.141592653589793, -1.570796)
    """
    wrapped = np.pi - np.mod(np.pi - np.asarray(angle, dtype=np.float64), 2.0 * np.pi)
    if np.ndim(wrapped) == 0:
        return float(wrapped)
    return wrapped
