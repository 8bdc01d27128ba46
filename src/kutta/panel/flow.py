"""The time-stepping state of the flow around one rigid body: wake, potentials, circulation.

A step from t to t + dt, for either driver (prescribed or free motion):

1. :meth:`UnsteadyFlow.prepare` moves a copy of the wake to t + dt (second-order
   Adams-Bashforth with the vortex velocities at t and at the step before, variable-step
   coefficients; a vortex shed one step ago moves by Euler), keeps the copy outside the
   body at its pose at t + dt (the guard), and builds the step's
   :class:`~kutta.panel.solver.StepSystem` with dphi/dt by BDF2;
2. the driver evaluates the system for the body velocity at t + dt (once, or iterating);
3. :meth:`UnsteadyFlow.commit` makes the moved copy the wake, adds the wake panel's
   circulation as a point vortex at the panel's centre (Kelvin: minus the change of bound
   circulation) and stores the vortex velocities at t + dt for the next step.

Nothing changes before the commit, so a step whose driver fails can be retried (with a
smaller dt) from exactly the state before it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from kutta import frames
from kutta.errors import SimulationError
from kutta.panel import potentials, wake
from kutta.panel.solver import BodySolver, PotentialHistory, StepSolution, StepSystem


def adams_bashforth(
    dt: float, rate: np.ndarray, previous_rate: np.ndarray | None, previous_dt: float
) -> np.ndarray:
    """Second-order Adams-Bashforth increment over ``dt`` with variable steps.

    Args:
        rate: (..., K) rates at the current time; previous_rate: (..., K) one step
            earlier (None: Euler), that step having been ``previous_dt`` long.
    """
    if previous_rate is None:
        return np.asarray(dt * rate)
    half_ratio = 0.5 * dt / previous_dt
    return np.asarray(dt * ((1.0 + half_ratio) * rate - half_ratio * previous_rate))


@dataclass(frozen=True)
class FlowState:
    """Everything :class:`UnsteadyFlow` carries from step to step (copies).

    Attributes:
        positions: (M, 2) wake vortices, world [BL]; circulations: (M,) [BL^2/s].
        rates: (M, 2) their velocities at ``time`` [BL/s]; previous_rates: (M', 2), M' <= M,
            those of the first M' vortices one step earlier.
        bound_circulation: [BL^2/s]; potential, previous_potential: (N,) phi at the last
            two steps (previous None after a reset).
        time: [s]; last_dt, previous_dt: sizes of the last two steps [s]; steps: count.
        shed_speed: speed of the last shed vortex relative to the body [BL/s] (None after
            a reset); kutta_fallbacks: steps that used the equal-speed condition.
    """

    positions: np.ndarray
    circulations: np.ndarray
    rates: np.ndarray
    previous_rates: np.ndarray | None
    bound_circulation: float
    potential: np.ndarray
    previous_potential: np.ndarray | None
    time: float
    last_dt: float
    previous_dt: float
    steps: int
    shed_speed: float | None
    kutta_fallbacks: int


def wake_on_body(
    body: BodySolver,
    positions: np.ndarray,
    circulations: np.ndarray,
    position: np.ndarray,
    heading: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Velocity (N, 2) [BL/s] and potential (N,) [BL^2/s] of wake vortices at (M, 2) world
    [BL] at the body's control points, body frame.

    The body sees the vortices as potential flow (no core: the Krasny core smooths the
    vortices' interaction with each other; a core overlapping the body would make the
    potential on the surface path-dependent), so that the surface potential is exact and
    single-valued, consistent with the velocities in Bernoulli's equation.
    """
    if positions.shape[0] == 0:
        return np.zeros((body.count, 2)), np.zeros(body.count)
    local = np.ascontiguousarray(frames.to_body(positions, position, heading))
    gammas = np.ascontiguousarray(circulations)
    centroid = body.contour.centroid
    velocity, potential = potentials.wake_field(
        local, gammas, body.midpoints, centroid, body.far_radius, *body.groups
    )
    return velocity, potential


#: The FlowState fields that are attributes of UnsteadyFlow of the same name.
_CARRIED = tuple(
    name for name in FlowState.__dataclass_fields__ if name not in ("positions", "circulations")
)


def copied(value: Any) -> Any:
    """A copy of an array (for snapshots of state); other values (None, numbers) as they are."""
    return value.copy() if isinstance(value, np.ndarray) else value


class UnsteadyFlow:
    """Flow state around one body: the wake (world frame), potentials and circulation.

    Args:
        body: the geometry's solver (body frame).
    """

    def __init__(self, body: BodySolver) -> None:
        self.body = body
        self.wake = wake.Wake()
        self.reset()

    def reset(self, initial_potential: np.ndarray | None = None) -> None:
        """Clear the wake and circulation; ``initial_potential`` (N,) is phi at t = 0
        (zeros: the fluid at rest, so the first step carries the start's impulse)."""
        self.wake.clear()
        self.bound_circulation = 0.0
        self.potential = (
            np.zeros(self.body.count)
            if initial_potential is None
            else np.array(initial_potential, dtype=np.float64)
        )
        self.previous_potential: np.ndarray | None = None
        self.rates = np.zeros((0, 2))
        self.previous_rates: np.ndarray | None = None
        self.time = 0.0
        self.last_dt = 0.0
        self.previous_dt = 0.0
        #: speed of the last shed vortex relative to the body where it was shed (None after
        #: a reset) [BL/s]: the shed vorticity travels at it, so it sets the next wake panel.
        self.shed_speed: float | None = None
        self.steps = 0
        self.guarded = 0
        self.kutta_fallbacks = 0

    def state(self) -> FlowState:
        """A copy of the state that the next steps depend on."""
        carried = {name: copied(getattr(self, name)) for name in _CARRIED}
        return FlowState(
            positions=self.wake.positions.copy(),
            circulations=self.wake.circulations.copy(),
            **carried,
        )

    def moved_wake(self, dt: float) -> np.ndarray:
        """(M, 2) the wake vortices moved to t + dt (a new array; the wake is unchanged)."""
        positions = self.wake.positions.copy()
        if positions.shape[0] == 0:
            return positions
        increment = dt * self.rates
        old = self.previous_rates
        if old is not None and old.shape[0]:
            count = old.shape[0]
            increment[:count] = adams_bashforth(dt, self.rates[:count], old, self.last_dt)
        return positions + increment

    def prepare(
        self,
        position: np.ndarray,
        heading: float,
        shed_velocity: np.ndarray,
        stream_world: np.ndarray,
        dt: float,
    ) -> StepSystem:
        """The step's system for the body at ``position`` (2,) world [BL], ``heading``
        [rad] at t + dt; ``shed_velocity`` (3,) body velocity that sets the wake-panel
        length. Changes nothing: the moved wake travels in the system to :meth:`commit`."""
        body, options = self.body, self.body.options
        shed = body.contour.sharp_trailing_edge
        trial = self.moved_wake(dt)
        guarded = wake.guard(
            trial, body.nodes, position, heading, options.guard_distance, options.shed_exclusion
        )
        stream_body = frames.rotation(heading).T @ np.asarray(stream_world, dtype=np.float64)
        induced, potential = wake_on_body(body, trial, self.wake.circulations, position, heading)
        if self.shed_speed is None:
            length = body.shed_length(np.asarray(shed_velocity, dtype=np.float64), stream_body, dt)
        else:
            length = body.bounded_shed_length(self.shed_speed * dt)
        history = PotentialHistory.build(dt, self.potential, self.previous_potential, self.last_dt)
        system = StepSystem(
            body, induced, potential, stream_body, self.bound_circulation, history, dt, length, shed
        )
        system.trial_wake = trial
        system.trial_guarded = guarded
        return system

    def commit(
        self,
        system: StepSystem,
        solution: StepSolution,
        position: np.ndarray,
        heading: float,
        stream_world: np.ndarray,
        velocity: np.ndarray,
    ) -> None:
        """Accept ``solution`` as the flow at the end of the step; shed the wake panel.

        ``velocity`` (3,) is the body's (u, v, omega) at the end of the step, body frame.
        """
        if not np.isfinite(solution.bound_circulation):
            raise SimulationError(f"step {self.steps + 1}: non-finite bound circulation")
        body = self.body
        positions, circulations = system.trial_wake, self.wake.circulations
        if system.shed:
            centre_body = 0.5 * (system.shed_start + system.shed_end)
            centre = frames.to_world(centre_body[None, :], position, heading)
            positions = np.vstack([positions, centre])
            circulations = np.append(circulations, solution.shed_circulation)
        rates = wake.velocities(
            positions,
            circulations,
            body.nodes,
            solution.sigma,
            solution.vorticity,
            position,
            heading,
            np.asarray(stream_world, dtype=np.float64),
            body.options.core_radius,
            body.contour.centroid,
            body.far_radius,
            body.panel_groups,
        )
        if not np.all(np.isfinite(rates)):
            raise SimulationError(f"step {self.steps + 1}: non-finite wake velocity")
        self.wake.replace_positions(system.trial_wake)
        if system.shed:
            self.wake.append(positions[-1], solution.shed_circulation)
            u, v, w = np.asarray(velocity, dtype=np.float64)
            local = np.array([u - w * centre_body[1], v + w * centre_body[0]])
            relative = rates[-1] - frames.rotation(heading) @ local
            self.shed_speed = float(np.hypot(relative[0], relative[1]))
        self.previous_rates, self.rates = self.rates, rates
        self.bound_circulation = solution.bound_circulation
        self.previous_potential, self.potential = self.potential, solution.potential
        self.previous_dt, self.last_dt = self.last_dt, system.dt
        self.time += system.dt
        self.steps += 1
        self.guarded += system.trial_guarded
        self.kutta_fallbacks += int(solution.kutta_fallback)

    @property
    def total_circulation(self) -> float:
        """Bound plus wake circulation (Kelvin: stays 0 from rest) [BL^2/s]."""
        return self.bound_circulation + self.wake.total_circulation
