"""The time-stepping state of the flow around one rigid body: wake, potential, circulation.

A step from t to t + dt, for either driver (prescribed or free motion):

1. the body is placed at its pose at t + dt; the guard keeps the wake outside it;
2. :meth:`UnsteadyFlow.prepare` builds the step's :class:`~kutta.panel.solver.StepSystem`
   (wake-induced velocities at the control points, the wake panel at the TE);
3. the driver evaluates the system for the body velocity at t + dt (once, or iterating);
4. :meth:`UnsteadyFlow.commit` turns the wake panel into a point vortex at its centre
   (Kelvin: its circulation is minus the change of bound circulation) and convects every
   wake vortex by the total velocity (body panels + wake + stream), explicit Euler.
"""

from __future__ import annotations

import numpy as np

from kutta.errors import SimulationError
from kutta.panel import kernels, wake
from kutta.panel.solver import BodySolver, StepSolution, StepSystem


class UnsteadyFlow:
    """Flow state around one body: the wake (world frame), last potential and circulation.

    Args:
        body: the geometry's solver (body frame).
    """

    def __init__(self, body: BodySolver) -> None:
        self.body = body
        self.wake = wake.Wake()
        self.bound_circulation = 0.0
        self.previous_potential = np.zeros(body.count)
        self.time = 0.0
        self.steps = 0
        self.guarded = 0
        self.kutta_fallbacks = 0

    def reset(self, initial_potential: np.ndarray | None = None) -> None:
        """Clear the wake and circulation; ``initial_potential`` (N,) is phi at t = 0
        (zeros: the fluid at rest, so the first step carries the start's impulse)."""
        self.wake.clear()
        self.bound_circulation = 0.0
        self.previous_potential = (
            np.zeros(self.body.count) if initial_potential is None
            else np.array(initial_potential, dtype=np.float64)
        )  # fmt: skip
        self.time = 0.0
        self.steps = 0
        self.guarded = 0
        self.kutta_fallbacks = 0

    def prepare(self, position: np.ndarray, heading: float, shed_velocity: np.ndarray,
                stream_world: np.ndarray, dt: float) -> StepSystem:  # fmt: skip
        """The step's linear system for the body at ``position`` (2,) world [BL], ``heading``
        [rad]; ``shed_velocity`` (3,) body velocity that sets the wake-panel length."""
        body, options = self.body, self.body.options
        shed = body.contour.sharp_trailing_edge
        self.guarded += wake.guard(self.wake, body.nodes, position, heading,
                                   options.guard_distance, options.shed_exclusion)  # fmt: skip
        stream_body = wake.rotation(heading).T @ np.asarray(stream_world, dtype=np.float64)
        if self.wake.size:
            vortices_body = np.ascontiguousarray(wake.to_body(self.wake.positions, position,
                                                              heading))  # fmt: skip
            induced = kernels.vortex_velocity(
                vortices_body, np.ascontiguousarray(self.wake.circulations),
                options.core_radius**2, np.ascontiguousarray(body.contour.midpoints),
            )  # fmt: skip
        else:
            induced = np.zeros((body.count, 2))
        length = body.shed_length(np.asarray(shed_velocity, dtype=np.float64), stream_body, dt)
        return StepSystem(body, induced, stream_body, self.bound_circulation,
                          self.previous_potential, dt, length, shed)  # fmt: skip

    def commit(self, system: StepSystem, solution: StepSolution, position: np.ndarray,
               heading: float, stream_world: np.ndarray) -> None:  # fmt: skip
        """Accept ``solution`` as the flow at the end of the step; shed and convect."""
        body = self.body
        if system.shed:
            centre_body = 0.5 * (system.shed_start + system.shed_end)
            centre = wake.to_world(centre_body[None, :], position, heading)[0]
            self.wake.append(centre, solution.shed_circulation)
        velocity = wake.velocities(
            self.wake, body.nodes, solution.sigma, solution.gamma, position, heading,
            np.asarray(stream_world, dtype=np.float64), body.options.core_radius,
            body.contour.centroid, body.far_radius,
        )  # fmt: skip
        self.wake.displace(system.dt * velocity)
        self.bound_circulation = solution.bound_circulation
        self.previous_potential = solution.potential
        self.time += system.dt
        self.steps += 1
        self.kutta_fallbacks += int(solution.kutta_fallback)
        if not np.isfinite(self.bound_circulation):
            raise SimulationError(f"step {self.steps}: non-finite bound circulation")

    @property
    def total_circulation(self) -> float:
        """Bound plus wake circulation (Kelvin: stays 0 from rest) [BL^2/s]."""
        return self.bound_circulation + self.wake.total_circulation
