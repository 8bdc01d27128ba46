"""The unsteady source + uniform-vortex (Hess-Smith) panel solver, one time step at a time.

Formulation (docs/panel-method.md): N constant-strength source panels sigma_i and one
vortex strength gamma on all panels, written in the body frame. No penetration at the
panel midpoints (the paper's Neumann condition),

    A sigma + gamma g + Gamma_w h = v_b . n - (U + u_wake) . n,

where A, g are the body's own (constant) influences, h that of the wake panel at the TE of
unit circulation, and Gamma_w = Gamma_b(old) - gamma L the circulation it sheds (Kelvin).
A is LU-factored once per geometry, so sigma, the tangential velocities and the surface
potential are affine in gamma and in the body velocity. The paper's Kutta condition,
equal pressure on the two TE panels (p_1 = p_N, unsteady Bernoulli), is then one quadratic
equation in gamma, solved exactly each step; ``kutta="velocity"`` uses the linear
equal-tangential-speed condition instead.

Pressure at a body-fixed control point (VALIDATION.md invariant 6, written with the
velocity relative to the body w = q - v_b):

    p - p_inf = -rho [ dphi/dt|_body + |w|^2 / 2 - |v_b - U|^2 / 2 ],

phi the perturbation potential, integrated along the surface from the TE node (so the
potential jump sits at the TE, where the wake leaves), dphi/dt by a backward difference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from kutta import checks
from kutta.errors import ParameterError, SimulationError
from kutta.panel import kernels
from kutta.panel.geometry import Contour

#: Kutta conditions: the paper's equal TE pressures, or equal TE tangential speeds.
KUTTA_CONDITIONS = ("pressure", "velocity")
#: No-penetration residual allowed, relative to the largest normal velocity (invariant 2).
PENETRATION_TOLERANCE = 1e-10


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
    """

    density: float = 1.0
    core_radius: float = 0.02
    guard_distance: float = 0.005
    shed_exclusion: float = 0.1
    min_shed_length: float = 0.005
    max_shed_length: float = 0.25
    kutta: str = "pressure"
    far_field: float = 2.5

    def __post_init__(self) -> None:
        for name in ("density", "core_radius", "guard_distance", "min_shed_length"):
            object.__setattr__(self, name, checks.positive(name, getattr(self, name)))
        object.__setattr__(self, "shed_exclusion",
                           checks.non_negative("shed_exclusion", self.shed_exclusion))  # fmt: skip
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


def surface_integral(values: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """(..., N) potential at the control points from tangential velocities (..., N).

    phi_i = sum_{j<i} q_j l_j + q_i l_i / 2, from the TE node (phi = 0 there).
    """
    steps = values * lengths
    return np.asarray(np.cumsum(steps, axis=-1) - 0.5 * steps)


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
        self.cross_normal = mid[:, 0] * n[:, 1] - mid[:, 1] * n[:, 0]
        self.cross_tangent = mid[:, 0] * t[:, 1] - mid[:, 1] * t[:, 0]
        nodes = np.ascontiguousarray(c.nodes)
        an, at, gn, gt = kernels.influence_matrices(nodes)
        self.source_normal, self.source_tangent = an, at
        self.vortex_normal, self.vortex_tangent = gn, gt
        lu = scipy.linalg.lu_factor(an)
        #: A^-1 from the LU factors, applied with a single-threaded kernel each step.
        self.inverse = np.ascontiguousarray(scipy.linalg.lu_solve(lu, np.eye(self.count)))
        #: (3, N) normal / tangential components of unit body motions (u, v, omega).
        self.motion_normal = np.vstack([n[:, 0], n[:, 1], self.cross_normal])
        self.motion_tangent = np.vstack([t[:, 0], t[:, 1], self.cross_tangent])
        #: (3, N) source strengths and absolute tangential fluid velocity per unit motion.
        self.motion_sigma = self.solve(self.motion_normal.T).T
        self.motion_flow_tangent = self.motion_sigma @ at.T
        self.gamma_sigma = -self.solve(gn)
        self.gamma_flow_tangent = at @ self.gamma_sigma + gt
        radius = float(np.max(np.hypot(*(c.nodes - c.centroid).T)))
        self.far_radius = self.options.far_field * radius
        self.midpoints = np.ascontiguousarray(c.midpoints)
        #: (N, 2) and (N,) weights turning pressures into the force and moment on the body.
        self.weights_force = np.ascontiguousarray(-(c.lengths[:, None] * c.normals))
        self.weights_moment = np.ascontiguousarray(-(c.lengths * self.cross_normal))
        self.nodes = nodes

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """A^-1 rhs for (N,) or (N, K) right-hand sides."""
        columns = np.ascontiguousarray(np.reshape(rhs, (self.count, -1)), dtype=np.float64)
        out = kernels.matrix_columns(self.inverse, columns)
        return out.reshape(np.shape(rhs))

    def motion_velocity(self, velocity: np.ndarray, stream_body: np.ndarray) -> np.ndarray:
        """(N, 2) v_b - U at the control points, body frame [BL/s]."""
        mid = self.contour.midpoints
        u, v, w = velocity
        return np.column_stack([u - w * mid[:, 1] - stream_body[0],
                                v + w * mid[:, 0] - stream_body[1]])  # fmt: skip

    def attached_potential(self, velocity: np.ndarray, stream_body: np.ndarray) -> np.ndarray:
        """(N,) phi of the attached flow without circulation or wake (the flow of a body
        started impulsively from rest, just after the start) [BL^2/s]."""
        c = self.contour
        stream_n = c.normals @ stream_body
        sigma_stream = -self.solve(stream_n)
        perturbation = np.asarray(velocity) @ self.motion_flow_tangent
        perturbation = perturbation + self.source_tangent @ sigma_stream
        return surface_integral(perturbation, c.lengths)

    def shed_length(self, velocity: np.ndarray, stream_body: np.ndarray, dt: float) -> float:
        """Wake-panel length [BL]: the TE's speed relative to the stream times dt, bounded."""
        te = self.contour.trailing_edge
        u, v, w = velocity
        rel = np.array([u - w * te[1] - stream_body[0], v + w * te[0] - stream_body[1]])
        length = float(np.hypot(rel[0], rel[1])) * dt
        o = self.options
        return min(max(length, o.min_shed_length), o.max_shed_length)


@dataclass(frozen=True)
class StepSolution:
    """The flow at the end of one step (body frame; arrays (N,) at the control points).

    Attributes:
        sigma: source strengths [BL/s]; gamma: vortex strength [BL/s].
        bound_circulation: gamma L [BL^2/s]; shed_circulation: on the wake panel [BL^2/s].
        tangential_velocity: w, fluid velocity relative to the body along the tangent.
        potential: phi, perturbation potential from the TE node [BL^2/s].
        pressure: p - p_inf [mass / s^2]; force: (2,) fluid force on the body, body frame;
        moment: about the body-frame origin, counter-clockwise positive.
        kutta_residual: p_1 - p_N (0 for the pressure condition, to round-off).
        kutta_fallback: True when the quadratic had no real root and the linear
            condition was used for this step.
    """

    sigma: np.ndarray
    gamma: float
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
    """The linear algebra of one time step, affine in the body velocity and in gamma.

    Built for one body pose, one wake and one dt; :meth:`evaluate` returns the flow for any
    body velocity (u, v, omega) in a few vector operations, so a free body can iterate.

    Args:
        body: the geometry's solver.
        wake_velocity: (N, 2) velocity induced by the wake vortices at the control points,
            body frame [BL/s].
        stream_body: (2,) free stream in body-frame components [BL/s].
        previous_bound: bound circulation gamma L at the previous step [BL^2/s].
        previous_potential: (N,) phi at the previous step [BL^2/s].
        dt: time step [s].
        shed_length: wake-panel length [BL] (along the TE bisector).
        shed: False for bodies without a sharp TE (no Kutta condition, no wake, gamma 0).
    """

    def __init__(self, body: BodySolver, wake_velocity: np.ndarray, stream_body: np.ndarray,
                 previous_bound: float, previous_potential: np.ndarray, dt: float,
                 shed_length: float, shed: bool = True) -> None:  # fmt: skip
        c = body.contour
        self.body, self.dt, self.shed = body, dt, shed
        self.stream_body = np.asarray(stream_body, dtype=np.float64)
        self.previous_potential = previous_potential
        self.previous_bound = previous_bound
        external = wake_velocity + self.stream_body
        ext_n = np.einsum("ij,ij->i", external, c.normals)
        ext_t = np.einsum("ij,ij->i", external, c.tangents)
        te = c.trailing_edge
        self.shed_start = te
        self.shed_end = te + shed_length * c.trailing_edge_direction
        if shed:
            panel = kernels.vortex_panel_velocity(
                np.ascontiguousarray(c.midpoints), te, self.shed_end, 1.0 / shed_length
            )
            h_n = np.einsum("ij,ij->i", panel, c.normals)
            h_t = np.einsum("ij,ij->i", panel, c.tangents)
        else:
            h_n = h_t = np.zeros(body.count)
        sol = -body.solve(np.column_stack([ext_n, h_n]))
        sigma_ext, sigma_h = sol[:, 0], sol[:, 1]
        flows = kernels.matrix_columns(body.source_tangent, sol)
        flow_ext = flows[:, 0] + ext_t
        flow_h = flows[:, 1] + h_t
        perimeter = c.perimeter if shed else 0.0
        # sigma = V . motion_sigma + sigma0 + gamma sigma1 (Gamma_w eliminated by Kelvin)
        self.sigma0 = sigma_ext + previous_bound * sigma_h
        self.sigma1 = body.gamma_sigma - perimeter * sigma_h
        flow0 = flow_ext + previous_bound * flow_h  # absolute tangential fluid velocity
        self.flow1 = body.gamma_flow_tangent - perimeter * flow_h
        stream_t = c.tangents @ self.stream_body
        self.relative_basis = body.motion_flow_tangent - body.motion_tangent
        self.potential_basis = surface_integral(body.motion_flow_tangent, c.lengths)
        self.potential0 = surface_integral(flow0 - stream_t, c.lengths)
        self.potential1 = surface_integral(self.flow1, c.lengths)
        self.flow0 = flow0
        self.perimeter = perimeter
        self.weights_force = body.weights_force
        self.weights_moment = body.weights_moment
        self._external_normal = ext_n
        self._shed_normal = h_n
        self.mode = (1 if body.options.kutta == "pressure" else 2) if shed else 0

    def evaluate(self, velocity: np.ndarray) -> StepSolution:
        """The flow and loads for body velocity (u, v, omega) [BL/s, BL/s, rad/s], body frame."""
        vel = np.ascontiguousarray(velocity, dtype=np.float64)
        body = self.body
        gamma, fallback, w, phi, pressure, fx, fy, moment = kernels.evaluate_step(
            vel, self.relative_basis, self.flow0, self.flow1, self.potential_basis,
            self.potential0, self.potential1, self.previous_potential, body.midpoints,
            self.stream_body, self.dt, body.options.density, self.weights_force,
            self.weights_moment, self.mode,
        )  # fmt: skip
        bound = gamma * self.perimeter
        return StepSolution(
            sigma=vel @ body.motion_sigma + self.sigma0 + gamma * self.sigma1,
            gamma=gamma,
            bound_circulation=bound,
            shed_circulation=self.previous_bound - bound if self.shed else 0.0,
            tangential_velocity=w,
            potential=phi,
            pressure=pressure,
            force=np.array([fx, fy]),
            moment=moment,
            kutta_residual=float(pressure[0] - pressure[-1]),
            kutta_fallback=bool(fallback),
        )

    def penetration_residual(self, solution: StepSolution, velocity: np.ndarray) -> float:
        """Largest |normal relative velocity| at the control points / largest normal term."""
        body = self.body
        vb_n = np.asarray(velocity) @ body.motion_normal
        lhs = kernels.matrix_columns(body.source_normal, solution.sigma[:, None])[:, 0]
        lhs = lhs + solution.gamma * body.vortex_normal
        lhs = lhs + self._external_normal + solution.shed_circulation * self._shed_normal
        scale = max(float(np.max(np.abs(vb_n - self._external_normal))), 1e-12)
        return float(np.max(np.abs(lhs - vb_n))) / scale

    def check(self, solution: StepSolution, velocity: np.ndarray, step: int) -> None:
        """Raise SimulationError if the solution is non-finite or violates no-penetration."""
        if not (np.all(np.isfinite(solution.pressure)) and math.isfinite(solution.gamma)):
            raise SimulationError(f"step {step}: non-finite flow solution")
        residual = self.penetration_residual(solution, velocity)
        if not residual <= PENETRATION_TOLERANCE:
            raise SimulationError(
                f"step {step}: no-penetration residual {residual:.3e} exceeds "
                f"{PENETRATION_TOLERANCE:.0e}"
            )
