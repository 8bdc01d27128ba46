"""The free-swimming hydrofoil: a rigid foil driven by an internal rotor's torque.

Three degrees of freedom (x, y, theta) of the body's centre of mass C, on the chord at
``SwimmerParams.center_of_mass`` (docs/panel-method.md, "Swimmer"). Body frame: origin at C,
X_b along the chord towards the leading edge, Y_b to its left. State and units:

- u, v: velocity of C along X_b, Y_b [BL/s] (u is the paper's surge speed; for a rigid
  body the velocity along X_b is the same at every point of the chord line);
- omega: yaw rate [rad/s]; x, y: position of C, world [BL]; theta: heading [rad];
- tau: the rotor's torque on the body, a pure moment, counter-clockwise positive.

Equations (body frame, C the centre of mass), with the fluid force F and moment M from
the pressure and linear dissipation on each degree of freedom (the paper's):

    m (du/dt - omega v) = F_x - c_u u,   m (dv/dt + omega u) = F_y - c_v v,
    I domega/dt = M + tau - c_omega omega.

The body mass is well below its sway added mass, so the fluid force is coupled
implicitly: each step solves the equations above (backward Euler in the velocities, the
fluid force of the same step) by Newton iteration with a finite-difference Jacobian,
reused while it converges; the pose is advanced by second-order Adams-Bashforth.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from kutta import checks
from kutta.errors import ParameterError, SimulationError
from kutta.fileio import read_toml_table
from kutta.frames import rotation, to_world
from kutta.panel import DEFAULT_PANELS, geometry, newton
from kutta.panel.flow import UnsteadyFlow, adams_bashforth, copied
from kutta.panel.geometry import Contour
from kutta.panel.solver import BodySolver, SolverOptions, backward_difference

#: Foil shapes selectable by name (besides any NACA 4-digit code "naca" + MPTT and a
#: Selig/Lednicer ``.dat`` file, see :func:`default_geometry`).
FOILS = ("naca0018", "joukowski")
#: Times a solver step whose body-fluid iteration fails is halved before giving up.
_MAX_HALVINGS = 3


def default_geometry(
    foil: str | os.PathLike[str] | Contour = "naca0018", panels: int = DEFAULT_PANELS
) -> Contour:
    """The swimmer's foil in its chord frame.

    ``foil`` is ``"naca0018"`` (the paper's), ``"joukowski"`` (12 % thick), any NACA
    4-digit code such as ``"naca0012"`` or ``"naca2412"`` (:func:`geometry.naca4`), a
    Selig or Lednicer coordinate file ending in ``.dat`` (:func:`geometry.read_airfoil`,
    repanelled to ``panels``), or a :class:`Contour` (used as it is; ``panels`` ignored).
    """
    if isinstance(foil, Contour):
        return foil
    if not isinstance(foil, str | os.PathLike):
        raise ParameterError(f"foil must be a name, a .dat file or a Contour, got {foil!r}")
    if foil == "naca0018":
        return geometry.naca_symmetric(0.18, panels)
    if foil == "joukowski":
        return geometry.joukowski(1.0, -0.1, panels).contour
    allowed = (
        f"foil must be one of {FOILS}, a NACA 4-digit code such as 'naca0012', a .dat "
        f"coordinate file or a Contour, got {foil!r}"
    )
    if os.fspath(foil).lower().endswith(".dat"):
        return geometry.read_airfoil(foil, panels)
    if isinstance(foil, str) and foil.lower().startswith("naca"):
        try:
            return geometry.naca4(foil[4:], panels)
        except ParameterError as error:
            if "panels" in str(error):
                raise
            raise ParameterError(f"{allowed} ({error})") from None
    raise ParameterError(allowed)


@dataclass(frozen=True)
class SwimmerParams:
    """Physical and numerical parameters of the free swimmer (lengths BL, times s).

    Defaults (chosen in docs/panel-method.md, "Swimmer defaults") give, under
    tau = sin t from rest, a figure-8 limit cycle with a mean speed near the paper's.

    Attributes:
        mass: m [mass]; inertia: I about C [mass BL^2] (body plus rotor housing).
        damping_u, damping_v: linear surge / sway dissipation [mass/s].
        damping_omega: linear yaw dissipation [mass BL^2/s].
        density: fluid density rho [mass/BL^2].
        core_radius: wake vortex core [BL].
        tolerance: Newton stops when the velocity correction is below this [BL/s].
        max_iterations: Newton iterations allowed per step.
        kutta: ``"pressure"`` (paper) or ``"velocity"``.
        potential: the potential's shape along a panel, ``"quadratic"`` or ``"constant"``
            (:class:`~kutta.panel.solver.SolverOptions`).
        center_of_mass: chord station of the centre of mass C, as a fraction of the
            chord from the leading edge, in (0, 1); None puts C at the area centroid
            (0.42 for a NACA 0018). C is the body frame's origin.
    """

    mass: float = 0.4
    inertia: float = 1.08
    damping_u: float = 0.0297
    damping_v: float = 0.1
    damping_omega: float = 0.05
    density: float = 1.0
    core_radius: float = 0.02
    tolerance: float = 1e-9
    max_iterations: int = 30
    kutta: str = "pressure"
    potential: str = "constant"
    center_of_mass: float | None = None
    solver: SolverOptions = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("mass", "inertia", "density", "core_radius", "tolerance"):
            object.__setattr__(self, name, checks.positive(name, getattr(self, name)))
        for name in ("damping_u", "damping_v", "damping_omega"):
            object.__setattr__(self, name, checks.non_negative(name, getattr(self, name)))
        object.__setattr__(
            self, "max_iterations", checks.positive_int("max_iterations", self.max_iterations)
        )
        if self.center_of_mass is not None:
            station = checks.finite("center_of_mass", self.center_of_mass)
            if not 0.0 < station < 1.0:
                raise ParameterError(
                    f"center_of_mass must be in (0, 1) chords from the "
                    f"leading edge, got {station!r}"
                )
            object.__setattr__(self, "center_of_mass", station)
        options = SolverOptions(
            density=self.density,
            core_radius=self.core_radius,
            kutta=self.kutta,
            potential=self.potential,
        )
        object.__setattr__(self, "solver", options)

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> SwimmerParams:
        """Read parameters from the ``[swimmer]`` table of a TOML file (field names as keys)."""
        table = read_toml_table(
            path, "swimmer", "swimmer parameter file", "of SwimmerParams fields"
        )
        try:
            return cls(**table)
        except TypeError as error:
            raise ParameterError(f"{os.fspath(path)}: {error}") from None


class Swimmer:
    """A free-swimming foil in still water, advanced one control interval at a time.

    Args:
        params: physical and numerical parameters.
        geometry: the foil in its chord frame (LE at 0, TE at 1); NACA 0018 with 100
            panels if omitted.
        control_dt: control interval [s]; the torque is held over it.
        substeps: solver steps per control interval (dt = control_dt / substeps).
    """

    def __init__(
        self,
        params: SwimmerParams | None = None,
        geometry: Contour | None = None,
        control_dt: float = 0.1,
        substeps: int = 1,
    ) -> None:
        self.params = params or SwimmerParams()
        chord = geometry if geometry is not None else default_geometry()
        if not chord.sharp_trailing_edge:
            raise ParameterError("the swimmer's geometry must have a sharp trailing edge")
        self.chord_contour = chord
        station = self.params.center_of_mass
        origin = chord.centroid if station is None else np.array([station, 0.0])
        self.body = BodySolver(chord.moved(origin, math.pi), self.params.solver)
        self.control_dt = checks.positive("control_dt", control_dt)
        self.substeps = checks.positive_int("substeps", substeps)
        self.flow = UnsteadyFlow(self.body)
        p = self.params
        self._mass_diagonal = np.array([p.mass, p.mass, p.inertia])
        self._damping_diagonal = np.array([p.damping_u, p.damping_v, p.damping_omega])
        self.iterations = 0
        self.reset()

    def reset(self, initial_state: np.ndarray | None = None) -> None:
        """Start from ``initial_state`` (5,) = (u, omega, x, y, theta) with v = 0 and the
        attached flow of that motion (no circulation); None is rest at the origin,
        heading 0. Clears the wake."""
        if initial_state is None:
            state = np.zeros(5)
        else:
            state = checks.finite_array("initial_state", initial_state, (5,))
        self._velocity = np.array([state[0], 0.0, state[1]])
        self._previous_velocity: np.ndarray | None = None
        self._position = np.array([state[2], state[3]])
        self._heading = float(state[4])
        self._last_rate: np.ndarray | None = None
        self._jacobian: np.ndarray | None = None
        self._jacobian_key = (0.0, 0.0)
        self.flow.reset(self.body.attached_potential(self._velocity, np.zeros(2)))
        self._force = np.zeros(2)
        self._moment = 0.0
        self.retries = 0

    def set_params(self, params: SwimmerParams) -> None:
        """Take new body parameters (mass, inertia, dissipation) for the next steps.

        The fluid's and the solver's settings and the centre of mass fix the flow solver
        and the body frame, so they must stay as they are; typically called before
        :meth:`reset` (per-episode randomisation).
        """
        if not isinstance(params, SwimmerParams):
            raise ParameterError(f"params must be a SwimmerParams, got {params!r}")
        fixed = ("density", "core_radius", "kutta", "potential", "center_of_mass")
        changed = [name for name in fixed if getattr(params, name) != getattr(self.params, name)]
        if changed:
            raise ParameterError(
                f"set_params can change the body's mass, inertia, damping and solver "
                f"tolerances, not {', '.join(changed)} (build a new Swimmer)"
            )
        self.params = params
        self._mass_diagonal = np.array([params.mass, params.mass, params.inertia])
        self._damping_diagonal = np.array(
            [params.damping_u, params.damping_v, params.damping_omega]
        )

    def state(self) -> dict[str, object]:
        """A copy of everything the next steps depend on (body, history, flow), for
        checking that a failed step changes nothing."""
        return {
            "velocity": self._velocity.copy(),
            "previous_velocity": copied(self._previous_velocity),
            "position": self._position.copy(),
            "heading": self._heading,
            "last_rate": copied(self._last_rate),
            "jacobian": copied(self._jacobian),
            "jacobian_key": self._jacobian_key,
            "force": self._force.copy(),
            "moment": self._moment,
            "flow": self.flow.state(),
        }

    # --- state -------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated time since reset [s]."""
        return self.flow.time

    @property
    def u(self) -> float:
        """Surge velocity of C along X_b [BL/s]."""
        return float(self._velocity[0])

    @property
    def v(self) -> float:
        """Sway velocity of C along Y_b [BL/s]."""
        return float(self._velocity[1])

    @property
    def omega(self) -> float:
        """Yaw rate [rad/s]."""
        return float(self._velocity[2])

    @property
    def x(self) -> float:
        """World x of C [BL]."""
        return float(self._position[0])

    @property
    def y(self) -> float:
        """World y of C [BL]."""
        return float(self._position[1])

    @property
    def theta(self) -> float:
        """Heading [rad] (not wrapped)."""
        return self._heading

    @property
    def force_body(self) -> np.ndarray:
        """(2,) fluid force on the body at the last step, body frame [mass BL/s^2]."""
        return self._force.copy()

    @property
    def moment(self) -> float:
        """Fluid moment about C at the last step, CCW positive [mass BL^2/s^2]."""
        return self._moment

    @property
    def wake_positions(self) -> np.ndarray:
        """(M, 2) wake vortex positions, world [BL] (a copy)."""
        return self.flow.wake.positions.copy()

    @property
    def wake_circulations(self) -> np.ndarray:
        """(M,) wake vortex circulations, CCW positive [BL^2/s] (a copy)."""
        return self.flow.wake.circulations.copy()

    @property
    def bound_circulation(self) -> float:
        """Bound circulation gamma L [BL^2/s]."""
        return self.flow.bound_circulation

    def outline_world(self) -> np.ndarray:
        """(N + 1, 2) body outline in the world frame [BL] (closed)."""
        return to_world(self.body.contour.nodes, self._position, self._heading)

    def body_momentum(self) -> np.ndarray:
        """(2,) m times the velocity of C, world frame."""
        return np.asarray(self.params.mass * (rotation(self._heading) @ self._velocity[:2]))

    # --- stepping ---------------------------------------------------------------------
    def step(self, torque: float) -> None:
        """Advance one control interval with ``torque`` held; SimulationError on failure."""
        tau = checks.finite("torque", torque)
        h = self.control_dt / self.substeps
        for _ in range(self.substeps):
            self.solver_step(tau, h)

    def solver_step(self, torque: float, h: float, halvings: int = _MAX_HALVINGS) -> None:
        """One solver step of ``h`` [s]; if its body-fluid iteration fails, two of ``h / 2``.

        A failed step changes nothing (its state is committed only once it converged), so
        it is retried from exactly the state before it, down to ``h / 2**halvings``; the
        error of the last attempt is raised if even that fails.
        """
        try:
            self._attempt(torque, h)
        except SimulationError:
            if halvings == 0:
                raise
            self.retries += 1
            for _ in range(2):
                self.solver_step(torque, h / 2.0, halvings - 1)

    def _pose_rate(self) -> np.ndarray:
        """(3,) world-frame rate of (x, y, theta) at the last committed step."""
        return np.append(rotation(self._heading) @ self._velocity[:2], self._velocity[2])

    def _history(self, h: float) -> tuple[float, np.ndarray, np.ndarray]:
        """(rate, history, guess): dV/dt = rate V - history (BDF2, or backward Euler after
        a reset), and the extrapolated first guess of the new velocity."""
        previous = self._previous_velocity
        rate, history = backward_difference(h, self._velocity, previous, self.flow.last_dt)
        if previous is None:
            return rate, history, self._velocity.copy()
        ratio = h / self.flow.last_dt
        return rate, history, self._velocity + ratio * (self._velocity - previous)

    def _attempt(self, tau: float, h: float) -> None:
        """One solver step of ``h``; raises SimulationError, changing nothing, on failure."""
        step = self.flow.steps + 1
        rate_now = self._pose_rate()
        increment = adams_bashforth(h, rate_now, self._last_rate, self.flow.last_dt)
        position = self._position + increment[:2]
        heading = self._heading + float(increment[2])
        system = self.flow.prepare(position, heading, self._velocity, np.zeros(2), h)
        rate, history, guess = self._history(h)
        key = (h, rate)
        start = self._jacobian if self._jacobian is not None else np.zeros((3, 3))
        reuse = self._jacobian is not None and key == self._jacobian_key
        body = (
            self._mass_diagonal,
            self._damping_diagonal,
            float(self.params.mass),
            float(tau),
            float(rate),
            np.ascontiguousarray(history, dtype=np.float64),
        )
        velocity, jacobian, iterations, status, correction_size = newton.solve_body(
            system.kernel_arguments(),
            body,
            np.ascontiguousarray(guess, dtype=np.float64),
            start,
            reuse,
            float(self.params.tolerance),
            int(self.params.max_iterations),
        )
        self.iterations += iterations
        if status == newton.NOT_CONVERGED:
            raise SimulationError(
                f"step {step}: added-mass iteration did not converge in "
                f"{self.params.max_iterations} iterations, velocity residual "
                f"{correction_size:.3e} > tolerance {self.params.tolerance:.1e}"
            )
        if status == newton.NON_FINITE:
            raise SimulationError(f"step {step}: non-finite residual in the body equations")
        solution = system.evaluate(velocity)
        system.check(solution, velocity, step)
        self.flow.commit(system, solution, position, heading, np.zeros(2), velocity)
        self._previous_velocity, self._velocity = self._velocity, velocity
        self._last_rate = rate_now
        self._position, self._heading = position, heading
        self._jacobian, self._jacobian_key = jacobian, key
        self._force, self._moment = solution.force.copy(), solution.moment
        self.last_solution = solution
        self.last_system = system
