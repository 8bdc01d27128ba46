"""The unsteady panel solver, one time step at a time: the potential from Green's identity.

Formulation (docs/panel-method.md, "Formulation"). The perturbation potential phi_B of the
body's own flow, written in the body frame, satisfies on the surface Green's third
identity with constant-strength panels collocated at the panel midpoints:

    phi_i / 2 + sum_j D_ij phi_j = sum_j S_ij sigma_j - Gamma_b H_i - Gamma_w' R_i,

where sigma_j = (v_b - U - u_wake) . n_j is the normal velocity the body imposes (the
paper's no-penetration condition), S and D are the exact potentials of unit source and
doublet panels (:mod:`kutta.panel.potentials`) and H, R those of the doublet sheet on the
wake panel behind the trailing edge (TE): it carries the bound circulation Gamma_b at the
TE, falls linearly to Gamma_w' = Gamma_b(previous step) at the panel's end (the vorticity
shed in the step, Kelvin's theorem) and keeps that strength to infinity (the cut of the
older wake). So the potential itself is the unknown, and converges at second order in
the panel count on bodies with sharp trailing edges. The tangential velocity is the
second-order surface derivative of phi_B plus the wake's and stream's own.

1/2 I + D is constant for a rigid body: it is inverted once per geometry, so phi, the
tangential velocities and the pressure of a step are affine in Gamma_b and in the body
velocity. The paper's Kutta condition, equal pressures on the two TE panels (unsteady
Bernoulli, dphi/dt by BDF2), is then one quadratic equation in Gamma_b, solved exactly;
``kutta="velocity"`` uses the linear equal-tangential-speed condition instead.

Pressure at a body-fixed control point (the moving-body form, written with the velocity
relative to the body w = q - v_b, so that the -v_b . grad(phi) term cannot be lost):

    p - p_inf = -rho [ dphi/dt|_body + |w|^2 / 2 - |v_b - U|^2 / 2 ],

phi = phi_B + phi_wake, the wake vortices' potential integrated along the surface from the
TE node (a uniform offset changes neither force, moment nor the Kutta condition).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kutta import checks
from kutta.errors import ParameterError, SimulationError
from kutta.panel import linalg, potentials, pressure
from kutta.panel.geometry import Contour

#: Kutta conditions: the paper's equal TE pressures, or equal TE tangential speeds.
KUTTA_CONDITIONS = ("pressure", "velocity")
#: How the body's potential may vary along a panel in Green's identity (SolverOptions.potential).
POTENTIAL_SHAPES = ("quadratic", "constant")
#: Residual of the discrete Green identity allowed, relative to its largest term (invariant 2:
#: the no-penetration data are imposed exactly; this checks the linear solve).
PENETRATION_TOLERANCE = 1e-10
#: Steps between two checks of that residual (it is round-off unless the solve is broken,
#: and costs two N x N products: a tenth of a step at 200 panels).
PENETRATION_CHECK_EVERY = 25


@dataclass(frozen=True)
class SolverOptions:
    """Numerical settings of the panel method (lengths in BL).

    Attributes:
        density: fluid density rho [mass / BL^2].
        core_radius: Krasny core radius delta of the wake vortices [BL].
        guard_distance: vortices nearer the surface than this are pushed back out [BL].
        shed_exclusion: radius around the TE inside which outside vortices are not
            guarded (where they are shed) [BL].
        min_shed_length, max_shed_length: bounds on the wake-panel length, which is
            otherwise the relative speed of the TE times dt [BL].
        kutta: ``"pressure"`` (paper, p_1 = p_N) or ``"velocity"`` (linear).
        far_field: multipole radius of the body, in units of its radius about the centroid.
        potential: how the body's potential varies along a panel in Green's identity,
            ``"quadratic"`` (the parabola through the neighbouring midpoint values,
            second order also on a cusped trailing edge) or ``"constant"`` (one value per
            panel; docs/panel-method.md, "The cusp").
    """

    density: float = 1.0
    core_radius: float = 0.02
    guard_distance: float = 0.005
    shed_exclusion: float = 0.1
    min_shed_length: float = 0.005
    max_shed_length: float = 1.0
    kutta: str = "pressure"
    far_field: float = 2.5
    potential: str = "constant"

    def __post_init__(self) -> None:
        for name in ("density", "core_radius", "guard_distance", "min_shed_length"):
            object.__setattr__(self, name, checks.positive(name, getattr(self, name)))
        exclusion = checks.non_negative("shed_exclusion", self.shed_exclusion)
        object.__setattr__(self, "shed_exclusion", exclusion)
        top = checks.positive("max_shed_length", self.max_shed_length)
        if top < self.min_shed_length:
            raise ParameterError(
                f"max_shed_length must be >= min_shed_length ({self.min_shed_length}), got {top!r}"
            )
        object.__setattr__(self, "max_shed_length", top)
        if self.kutta not in KUTTA_CONDITIONS:
            raise ParameterError(f"kutta must be one of {KUTTA_CONDITIONS}, got {self.kutta!r}")
        far = checks.positive("far_field", self.far_field)
        if far < 1.5:
            raise ParameterError(f"far_field must be >= 1.5 body radii, got {far!r}")
        object.__setattr__(self, "far_field", far)
        if self.potential not in POTENTIAL_SHAPES:
            raise ParameterError(
                f"potential must be one of {POTENTIAL_SHAPES}, got {self.potential!r}"
            )


class BodySolver:
    """Everything about one rigid contour that does not change in time.

    Args:
        contour: the body in its body frame [BL] (the frame's origin is the reference
            point about which moments and rotation rates are taken).
        options: numerical settings.
    """

    def __init__(self, contour: Contour, options: SolverOptions | None = None) -> None:
        self.contour = contour
        self.options = options or SolverOptions()
        c = contour
        self.count = c.panels
        mid, t, n = c.midpoints, c.tangents, c.normals
        self.nodes = np.ascontiguousarray(c.nodes)
        self.midpoints = np.ascontiguousarray(mid)
        self.cross_normal = mid[:, 0] * n[:, 1] - mid[:, 1] * n[:, 0]
        self.cross_tangent = mid[:, 0] * t[:, 1] - mid[:, 1] * t[:, 0]
        source, doublet = potentials.potential_matrices(self.nodes)
        if self.options.potential == "quadratic":
            doublet = potentials.quadratic_doublet(self.nodes, doublet)
        #: (N, N) (1/2 I + D)^-1 and (1/2 I + D)^-1 S, applied by single-threaded kernels.
        self.inverse = linalg.inverse(0.5 * np.eye(self.count) + doublet)
        self.inverse_source = linalg.matrix_columns(self.inverse, np.ascontiguousarray(source))
        self.source_potential, self.doublet_potential = source, doublet
        self.stencil = potentials.derivative_stencil(c.lengths)
        #: (3, N) normal / tangential components of unit body motions (u, v, omega).
        self.motion_normal = np.vstack([n[:, 0], n[:, 1], self.cross_normal])
        self.motion_tangent = np.vstack([t[:, 0], t[:, 1], self.cross_tangent])
        #: (3, N) phi_B and its surface derivative per unit motion, without circulation.
        self.motion_potential = self.body_potential(self.motion_normal.T).T
        self.motion_derivative = self.derivative(self.motion_potential)
        radius = float(np.max(np.hypot(*(c.nodes - c.centroid).T)))
        self.far_radius = self.options.far_field * radius
        #: Groups of control points, each with its own expansion of near wake vortices.
        self.groups = potentials.point_groups(self.midpoints, self.options.far_field)
        #: Groups of panels, each with its own multipole expansion at near wake vortices.
        self.panel_groups = potentials.panel_groups(self.nodes, self.options.far_field)
        #: (N, 2) and (N,) weights turning pressures into the force and moment on the body.
        self.weights_force = np.ascontiguousarray(-(c.lengths[:, None] * c.normals))
        self.weights_moment = np.ascontiguousarray(-(c.lengths * self.cross_normal))

    def body_potential(self, normal_velocity: np.ndarray) -> np.ndarray:
        """phi_B without circulation for (N,) or (N, K) imposed normal velocities [BL/s]."""
        return self._apply(self.inverse_source, normal_velocity)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """(1/2 I + D)^-1 rhs for (N,) or (N, K) right-hand sides."""
        return self._apply(self.inverse, rhs)

    def _apply(self, matrix: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        columns = np.ascontiguousarray(np.reshape(rhs, (self.count, -1)), dtype=np.float64)
        return linalg.matrix_columns(matrix, columns).reshape(np.shape(rhs))

    def derivative(self, values: np.ndarray) -> np.ndarray:
        """(..., N) surface derivative d/ds of midpoint values (..., N), not across the TE."""
        return potentials.surface_derivative(values, *self.stencil)

    def ray_potentials(self, length: float) -> tuple[np.ndarray, np.ndarray]:
        """(N,) and (N,): potentials at the control points of the wake-panel doublet sheet
        of ``length`` [BL] per unit strength at the TE and per unit strength beyond it."""
        c = self.contour
        return potentials.ray_potentials(
            self.midpoints, c.trailing_edge, c.trailing_edge_direction, length
        )

    def attached_potential(self, velocity: np.ndarray, stream_body: np.ndarray) -> np.ndarray:
        """(N,) phi of the attached flow without circulation or wake (the flow of a body
        started impulsively from rest, just after the start) [BL^2/s]."""
        normal = np.asarray(velocity) @ self.motion_normal - self.contour.normals @ stream_body
        return self.body_potential(normal)

    def shed_length(self, velocity: np.ndarray, stream_body: np.ndarray, dt: float) -> float:
        """Wake-panel length [BL]: the TE's speed relative to the stream times dt, bounded."""
        te = self.contour.trailing_edge
        u, v, w = velocity
        rel = np.array([u - w * te[1] - stream_body[0], v + w * te[0] - stream_body[1]])
        return self.bounded_shed_length(float(np.hypot(rel[0], rel[1])) * dt)

    def bounded_shed_length(self, length: float) -> float:
        """``length`` [BL] held within the options' wake-panel bounds."""
        o = self.options
        return min(max(length, o.min_shed_length), o.max_shed_length)


def backward_difference(
    dt: float, current: np.ndarray, previous: np.ndarray | None, previous_dt: float
) -> tuple[float, np.ndarray]:
    """(rate, history) with d/dt at the new time = ``rate * new - history``.

    BDF2 with variable-step coefficients c0 = (1 + 2 r) / (1 + r), (1 + r), r^2 / (1 + r),
    r = dt / previous_dt, over the values ``current`` (the last step, ``previous_dt`` long)
    and ``previous`` (the one before); backward Euler when ``previous`` is None.
    """
    if previous is None:
        return 1.0 / dt, current / dt
    ratio = dt / previous_dt
    c0 = (1.0 + 2.0 * ratio) / (1.0 + ratio)
    old = (1.0 + ratio) * current - (ratio * ratio / (1.0 + ratio)) * previous
    return c0 / dt, old / dt


@dataclass(frozen=True)
class PotentialHistory:
    """The backward-difference formula of dphi/dt for the step to come (variable step).

    dphi/dt at the new time = ``rate * phi_new - history``: BDF2 with the step ratio
    omega = dt / dt_previous when two earlier potentials exist, backward Euler otherwise.

    Attributes:
        rate: c0 / dt [1/s]; history: (N,) the old potentials' part [BL^2/s^2].
    """

    rate: float
    history: np.ndarray

    @staticmethod
    def build(
        dt: float, current: np.ndarray, previous: np.ndarray | None, previous_dt: float
    ) -> PotentialHistory:
        """The formula for a step of ``dt`` after potentials ``current`` (last step, whose
        size was ``previous_dt``) and ``previous`` (the one before, or None)."""
        return PotentialHistory(*backward_difference(dt, current, previous, previous_dt))


@dataclass(frozen=True)
class StepSolution:
    """The flow at the end of one step (body frame; arrays (N,) at the control points).

    Attributes:
        sigma: normal velocity imposed on phi_B, the body's source strengths [BL/s].
        vorticity: tangential velocity of phi_B, the body's vortex-sheet strengths [BL/s]
            (made to sum to the bound circulation).
        bound_circulation: Gamma_b [BL^2/s]; shed_circulation: on the wake panel [BL^2/s].
        tangential_velocity: w, fluid velocity relative to the body along the tangent.
        potential: phi, perturbation potential [BL^2/s].
        pressure: p - p_inf [mass / s^2]; force: (2,) fluid force on the body, body frame;
        moment: about the body-frame origin, counter-clockwise positive.
        kutta_residual: p_1 - p_N (0 for the pressure condition, to round-off).
        kutta_fallback: True when the quadratic had no real root and the linear
            condition was used for this step.
    """

    sigma: np.ndarray
    vorticity: np.ndarray
    bound_circulation: float
    shed_circulation: float
    tangential_velocity: np.ndarray
    potential: np.ndarray
    pressure: np.ndarray
    force: np.ndarray
    moment: float
    kutta_residual: float
    kutta_fallback: bool


class StepSystem:
    """The linear algebra of one time step, affine in the body velocity and in Gamma_b.

    Built for one body pose, one wake and one dt; :meth:`evaluate` returns the flow for any
    body velocity (u, v, omega) in a few vector operations, so a free body can iterate.

    Args:
        body: the geometry's solver.
        wake_velocity: (N, 2) velocity induced by the wake vortices at the control points,
            body frame [BL/s]; wake_potential: (N,) their potential there [BL^2/s].
        stream_body: (2,) free stream in body-frame components [BL/s].
        previous_bound: bound circulation Gamma_b at the previous step [BL^2/s].
        history: the step's formula for dphi/dt.
        dt: time step [s].
        shed_length: wake-panel length [BL] (along the TE bisector).
        shed: False for bodies without a sharp TE (no Kutta condition, no wake, Gamma_b 0).
    """

    def __init__(
        self,
        body: BodySolver,
        wake_velocity: np.ndarray,
        wake_potential: np.ndarray,
        stream_body: np.ndarray,
        previous_bound: float,
        history: PotentialHistory,
        dt: float,
        shed_length: float,
        shed: bool = True,
    ) -> None:
        c = body.contour
        self.body, self.dt, self.shed = body, dt, shed
        self.stream_body = np.asarray(stream_body, dtype=np.float64)
        self.history = history
        self.previous_bound = previous_bound if shed else 0.0
        wake_n = np.einsum("ij,ij->i", wake_velocity, c.normals)
        wake_t = np.einsum("ij,ij->i", wake_velocity, c.tangents)
        external_n = wake_n + c.normals @ self.stream_body
        self.external_tangent = wake_t + c.tangents @ self.stream_body
        self.shed_start = c.trailing_edge
        self.shed_end = c.trailing_edge + shed_length * c.trailing_edge_direction
        if shed:
            head, rest = body.ray_potentials(shed_length)
        else:
            head = rest = np.zeros(body.count)
        solved = body.solve(np.column_stack([head, rest]))
        # phi_B = V . motion_potential + body0 + Gamma_b body1
        self.body0 = -self.previous_bound * solved[:, 1] - body.body_potential(external_n)
        self.body1 = -solved[:, 0]
        self.flow0 = body.derivative(self.body0) + self.external_tangent
        self.flow1 = body.derivative(self.body1)
        self.relative_basis = body.motion_derivative - body.motion_tangent
        self.potential0 = self.body0 + wake_potential
        self._external_normal = external_n
        self._ray = (head, rest)
        self.mode = (1 if body.options.kutta == "pressure" else 2) if shed else 0
        #: (M, 2) the wake moved to the end of the step, world [BL], and how many of its
        #: vortices the guard moved (set by UnsteadyFlow.prepare, used at its commit).
        self.trial_wake = np.zeros((0, 2))
        self.trial_guarded = 0

    def loads(self, velocity: np.ndarray) -> tuple[float, float, float]:
        """(F_x, F_y, moment) on the body for body velocity (u, v, omega), body frame: what a
        free body's iteration needs, without building the whole solution."""
        result = self._kernel(np.ascontiguousarray(velocity, dtype=np.float64))
        return float(result[5]), float(result[6]), float(result[7])

    def kernel_arguments(self) -> tuple[Any, ...]:
        """The arrays and numbers :func:`kutta.panel.pressure.evaluate_step` takes after the
        velocity, in its order (what :func:`kutta.panel.newton.solve_body` iterates on)."""
        body = self.body
        return (
            self.relative_basis,
            self.flow0,
            self.flow1,
            body.motion_potential,
            self.potential0,
            self.body1,
            self.history.history,
            self.history.rate,
            body.midpoints,
            self.stream_body,
            body.options.density,
            body.weights_force,
            body.weights_moment,
            self.mode,
        )

    def _kernel(
        self, vel: np.ndarray
    ) -> tuple[float, bool, np.ndarray, np.ndarray, np.ndarray, float, float, float]:
        return pressure.evaluate_step(vel, *self.kernel_arguments())

    def evaluate(self, velocity: np.ndarray) -> StepSolution:
        """The flow and loads for body velocity (u, v, omega) [BL/s, BL/s, rad/s], body frame."""
        vel = np.ascontiguousarray(velocity, dtype=np.float64)
        body = self.body
        circulation, fallback, w, phi, pressure, fx, fy, moment = self._kernel(vel)
        sheet = w - self.external_tangent + vel @ body.motion_tangent
        lengths = body.contour.lengths
        sheet += (circulation - float(sheet @ lengths)) / body.contour.perimeter
        return StepSolution(
            sigma=vel @ body.motion_normal - self._external_normal,
            vorticity=sheet,
            bound_circulation=circulation,
            shed_circulation=self.previous_bound - circulation if self.shed else 0.0,
            tangential_velocity=w,
            potential=phi,
            pressure=pressure,
            force=np.array([fx, fy]),
            moment=moment,
            kutta_residual=float(pressure[0] - pressure[-1]),
            kutta_fallback=bool(fallback),
        )

    def body_part(self, solution: StepSolution, velocity: np.ndarray) -> np.ndarray:
        """(N,) phi_B of a solution, the body's own potential (without the wake's)."""
        return np.asarray(
            np.asarray(velocity) @ self.body.motion_potential
            + self.body0
            + solution.bound_circulation * self.body1
        )

    def penetration_residual(self, solution: StepSolution, velocity: np.ndarray) -> float:
        """Residual of the discrete Green identity (the no-penetration problem that
        phi_B solves), relative to its largest term."""
        body = self.body
        phi_b = self.body_part(solution, velocity)
        lhs = 0.5 * phi_b + body.doublet_potential @ phi_b
        head, rest = self._ray
        rhs = body.source_potential @ solution.sigma
        rhs = rhs - solution.bound_circulation * head - self.previous_bound * rest
        scale = max(float(np.max(np.abs(rhs))), float(np.max(np.abs(lhs))), 1e-12)
        return float(np.max(np.abs(lhs - rhs))) / scale

    def check(self, solution: StepSolution, velocity: np.ndarray, step: int) -> None:
        """Raise SimulationError if the solution is non-finite or violates no-penetration.

        Finiteness is checked every step; the residual of the linear solve (two N x N
        products) on step 1 and every PENETRATION_CHECK_EVERY steps.
        """
        finite = np.all(np.isfinite(solution.pressure))
        if not (finite and math.isfinite(solution.bound_circulation)):
            raise SimulationError(f"step {step}: non-finite flow solution")
        if step % PENETRATION_CHECK_EVERY != 1 % PENETRATION_CHECK_EVERY:
            return
        residual = self.penetration_residual(solution, velocity)
        if not residual <= PENETRATION_TOLERANCE:
            raise SimulationError(
                f"step {step}: no-penetration residual {residual:.3e} exceeds "
                f"{PENETRATION_TOLERANCE:.0e}"
            )
