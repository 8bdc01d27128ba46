"""The free wake: cored point vortices kept in the inertial (world) frame.

The wake is stored in the world frame whatever the body does (a wake stored in a moving
frame is a known failure mode of panel codes). Body-induced velocities are evaluated in
the body frame and rotated back.
"""

from __future__ import annotations

import numpy as np

from kutta.errors import SimulationError
from kutta.frames import rotation, to_body, to_world
from kutta.panel import kernels
from kutta.panel.potentials import PointGroups

#: Initial number of vortex slots; the storage doubles when full.
_INITIAL_CAPACITY = 1024


class Wake:
    """Point vortices of the wake: positions (M, 2) world [BL], circulations (M,) [BL^2/s].

    Circulation is counter-clockwise positive.
    """

    def __init__(self, capacity: int = _INITIAL_CAPACITY) -> None:
        self._positions = np.zeros((max(capacity, 1), 2))
        self._circulations = np.zeros(max(capacity, 1))
        self._size = 0

    @property
    def size(self) -> int:
        """M, the number of vortices."""
        return self._size

    @property
    def positions(self) -> np.ndarray:
        """(M, 2) float64 vortex positions, world frame [BL] (a view; do not keep it)."""
        return self._positions[: self._size]

    @property
    def circulations(self) -> np.ndarray:
        """(M,) float64 vortex circulations [BL^2/s] (a view)."""
        return self._circulations[: self._size]

    @property
    def total_circulation(self) -> float:
        """Sum of the circulations [BL^2/s]."""
        return float(np.sum(self.circulations))

    def clear(self) -> None:
        """Remove every vortex."""
        self._size = 0

    def append(self, position: np.ndarray, circulation: float) -> None:
        """Add one vortex at ``position`` (2,) world [BL]."""
        if self._size == self._positions.shape[0]:
            grown = 2 * self._positions.shape[0]
            self._positions = np.resize(self._positions, (grown, 2))
            self._circulations = np.resize(self._circulations, grown)
        self._positions[self._size] = position
        self._circulations[self._size] = circulation
        self._size += 1

    def impulse(self) -> np.ndarray:
        """(2,) sum of Gamma_k (y_k, -x_k) [BL^3/s], the wake's fluid impulse per density."""
        p, g = self.positions, self.circulations
        return np.array([float(np.sum(g * p[:, 1])), -float(np.sum(g * p[:, 0]))])

    def replace_positions(self, positions: np.ndarray) -> None:
        """Set every vortex position to ``positions`` (M, 2) world [BL]; refuse non-finite."""
        if positions.shape != (self._size, 2) or not np.all(np.isfinite(positions)):
            raise SimulationError("wake convection produced a non-finite vortex position")
        self._positions[: self._size] = positions


def guard(
    positions_world: np.ndarray,
    nodes_body: np.ndarray,
    position: np.ndarray,
    heading: float,
    min_distance: float,
    exclusion_radius: float,
) -> int:
    """Keep vortices (M, 2) world [BL] outside the body at its pose; they are moved in place.

    Vortices inside the contour, or nearer than ``min_distance`` [BL] to it (except within
    ``exclusion_radius`` of the trailing edge, node 0, where they are shed), are put back at
    ``min_distance`` along the nearest panel's outward normal. Returns how many moved.
    """
    if positions_world.shape[0] == 0:
        return 0
    body_points = np.ascontiguousarray(to_body(positions_world, position, heading))
    moved = kernels.guard_points(
        nodes_body, body_points, min_distance, nodes_body[0], exclusion_radius
    )
    if moved:
        positions_world[:] = to_world(body_points, position, heading)
    return int(moved)


def velocities(
    positions: np.ndarray,
    circulations: np.ndarray,
    nodes_body: np.ndarray,
    sigma: np.ndarray,
    gamma: np.ndarray,
    position: np.ndarray,
    heading: float,
    stream_world: np.ndarray,
    core_radius: float,
    center_body: np.ndarray,
    far_radius: float,
    groups: PointGroups,
) -> np.ndarray:
    """(M, 2) world velocity [BL/s] of vortices (M, 2) world [BL] with circulations (M,):
    body panels + the vortices themselves + free stream.

    ``sigma`` and ``gamma`` (N,) are the body panels' source and vortex strengths [BL/s];
    the body sits at ``position`` (2,) world with ``heading`` [rad]; ``groups`` are its
    panels' groups (:func:`~kutta.panel.potentials.panel_groups`).
    """
    if positions.shape[0] == 0:
        return np.zeros((0, 2))
    body_points = np.ascontiguousarray(to_body(positions, position, heading))
    from_body = kernels.body_velocity(
        nodes_body, sigma, gamma, body_points, center_body, far_radius, *groups
    )
    world = from_body @ rotation(heading).T
    world += kernels.vortex_self_velocity(
        np.ascontiguousarray(positions), np.ascontiguousarray(circulations), core_radius**2
    )
    return np.asarray(world + stream_world)
