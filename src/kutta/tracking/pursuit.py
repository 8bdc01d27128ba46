"""Pure pursuit of a polyline path, as the paper describes it (section "Reinforcement learning").

The pursuer keeps a target index i, initialised at 0. At every control interval the vector
``r_i`` from the pursuer's centre to the path point ``(X_i, Y_i)`` is rebuilt at the current
position; while ``|r_i| < d`` (``d``, the sight horizon) and ``i`` is not the last point, ``i``
is increased. The angle of ``r_i`` in the world frame is ``theta_target``, and the heading
error is ``theta_e = theta_target - theta``, wrapped to (-pi, pi] (``docs/deviations.md``
item 1: the paper's definition is kept; the controllers built on it use the stabilising sign).

The index never decreases, so a path that crosses itself is followed in order, and a point
once passed is never chased again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from kutta import checks
from kutta.frames import wrap_angle
from kutta.tracking.paths import Path

#: The paper's sight horizon, "d = 10 body lengths" [BL].
DEFAULT_SIGHT_HORIZON = 10.0


@dataclass(frozen=True)
class PursuitParams:
    """Validated settings of the pure pursuit.

    Attributes:
        sight_horizon: d [BL], finite and > 0; path points nearer than d are passed over.
    """

    sight_horizon: float = DEFAULT_SIGHT_HORIZON

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "sight_horizon", checks.positive("sight_horizon", self.sight_horizon)
        )


class PurePursuit:
    """The paper's pure pursuit: a target index on a path, advanced past the sight horizon.

    Args:
        path: the reference path (world frame [BL]).
        sight_horizon: d [BL], > 0; the paper uses 10 BL.

    >>> pursuer = PurePursuit(Path.line(length=50.0, spacing=1.0), sight_horizon=10.0)
    >>> pursuer.target_heading(0.0, 5.0), pursuer.target_index
    (-0.507098504392337, 9)
    """

    def __init__(self, path: Path, sight_horizon: float = DEFAULT_SIGHT_HORIZON) -> None:
        self.path = path
        self.params = PursuitParams(sight_horizon)
        self._index = 0
        self._finished = False

    def reset(self) -> None:
        """Start again from the first point (i = 0)."""
        self._index = 0
        self._finished = False

    @property
    def sight_horizon(self) -> float:
        """d [BL]."""
        return self.params.sight_horizon

    @property
    def target_index(self) -> int:
        """The current target index i, in 0 .. N - 1; it never decreases until :meth:`reset`."""
        return self._index

    @property
    def finished(self) -> bool:
        """True once the pursuer has come within d of the last point (until :meth:`reset`)."""
        return self._finished

    @property
    def fraction_completed(self) -> float:
        """Arc length [-] of the target point over the path length, in [0, 1].

        The target is about d ahead of the pursuer, so this leads the pursuer's progress;
        for the pursuer's own progress use :meth:`Path.fraction_completed`.
        """
        return float(self.path.arc_length()[self._index] / self.path.length)

    def target_heading(self, x: float, y: float) -> float:
        """theta_target [rad] in (-pi, pi] for a pursuer centred at world ``(x, y)`` [BL].

        Advances the target index first (the paper's rule, see the module docstring).
        A pursuer exactly on the last point gets theta_target = 0.
        """
        px, py = checks.finite("x", x), checks.finite("y", y)
        points = self.path.points
        last = points.shape[0] - 1
        d = self.params.sight_horizon
        dx, dy = points[self._index, 0] - px, points[self._index, 1] - py
        while self._index < last and math.hypot(dx, dy) < d:
            self._index += 1
            dx, dy = points[self._index, 0] - px, points[self._index, 1] - py
        if self._index == last and math.hypot(dx, dy) < d:
            self._finished = True
        return float(math.atan2(dy, dx))

    def heading_error(self, x: float, y: float, theta: float) -> float:
        """theta_e = wrap(theta_target - theta) [rad] in (-pi, pi]; advances the target index.

        Args:
            x, y: world position of the pursuer's centre [BL].
            theta: heading of the pursuer's body axis [rad], counter-clockwise, any value.
        """
        heading = checks.finite("theta", theta)
        return wrap_angle(self.target_heading(x, y) - heading)
