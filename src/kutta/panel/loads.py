"""Loads from the panel solution: steady flow, added mass, fluid impulse.

Pressures come from the unsteady Bernoulli equation for a moving body (docs/panel-method.md,
"Pressure and loads"), implemented in :mod:`kutta.panel.pressure`; this module holds the
quantities built on them that the validation and the free body need.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kutta import checks, frames
from kutta.panel.solver import BodySolver


@dataclass(frozen=True)
class SteadyFlow:
    """Steady flow past a fixed body with the Kutta condition and no wake (chord frame).

    Attributes:
        angle_of_attack: alpha [rad]; the stream is U (cos alpha, sin alpha).
        pressure_coefficient: (N,) Cp = 1 - (q/U)^2 at the control points.
        lift_coefficient: from pressure integration, L / (rho U^2 c / 2), c = 1.
        drag_coefficient: from pressure integration (tends to 0, d'Alembert).
        circulation_lift_coefficient: Kutta-Joukowski, -2 Gamma / (U c) (CCW Gamma).
        moment_coefficient: about the frame origin, CCW positive, / (rho U^2 c^2 / 2).
        circulation: bound circulation Gamma = gamma L [BL^2/s].
        tangential_velocity: (N,) q along the panel tangents [BL/s].
    """

    angle_of_attack: float
    pressure_coefficient: np.ndarray
    lift_coefficient: float
    drag_coefficient: float
    circulation_lift_coefficient: float
    moment_coefficient: float
    circulation: float
    tangential_velocity: np.ndarray


def steady_flow(body: BodySolver, angle_of_attack: float, speed: float = 1.0) -> SteadyFlow:
    """Solve the steady Kutta flow past ``body`` (its frame with chord along +x, c = 1).

    The wake is the doublet sheet of constant strength Gamma on the ray behind the TE (a
    steady wake). The Kutta condition is equal tangential speeds on the two TE panels,
    which in steady flow is the paper's equal-pressure condition (its physical root).
    """
    alpha = checks.finite("angle_of_attack", angle_of_attack)
    speed = checks.positive("speed", speed)
    c = body.contour
    stream = speed * np.array([math.cos(alpha), math.sin(alpha)])
    flow0 = body.derivative(body.body_potential(-(c.normals @ stream))) + c.tangents @ stream
    if c.sharp_trailing_edge:
        head, rest = body.ray_potentials(1.0)
        flow1 = body.derivative(body.solve(-(head + rest)))
        circulation = -(flow0[0] + flow0[-1]) / (flow1[0] + flow1[-1])
    else:
        flow1, circulation = np.zeros(body.count), 0.0
    q = flow0 + circulation * flow1
    cp = 1.0 - (q / speed) ** 2
    dynamic = 0.5 * speed**2
    force = -(cp * dynamic * c.lengths) @ c.normals / dynamic
    moment = -float(np.sum(cp * c.lengths * body.cross_normal))
    lift = float(force @ np.array([-math.sin(alpha), math.cos(alpha)]))
    drag = float(force @ np.array([math.cos(alpha), math.sin(alpha)]))
    lift_kj = -2.0 * circulation / speed
    return SteadyFlow(alpha, cp, lift, drag, lift_kj, moment, circulation, q)


def added_mass(body: BodySolver) -> np.ndarray:
    """(3, 3) added-mass tensor of the body in its frame, about its origin.

    M_ij = -rho oint phi_i n_j ds for unit motions i, j in (u, v, omega), no circulation,
    phi_i from Green's identity (second order in the panel count); units [mass],
    [mass BL], [mass BL^2] by entry.
    """
    weights = body.motion_normal * body.contour.lengths  # (3, N)
    return np.asarray(-body.options.density * body.motion_potential @ weights.T)


def bound_impulse(
    body: BodySolver,
    potential: np.ndarray,
    bound_circulation: float,
    position: np.ndarray,
    heading: float,
) -> np.ndarray:
    """(2,) -rho oint phi n ds + rho Gamma_b (y_TE, -x_TE), world frame: the body-bound
    part of the fluid impulse, consistent with the pressure force.

    Args:
        potential: (N,) phi at the control points, the one the pressure used (cut at the
            TE node) [BL^2/s].
        bound_circulation: Gamma_b = gamma L [BL^2/s], Kelvin's bound circulation.
        position: (2,) body origin, world [BL]; heading: [rad].

    Integrating rho oint u_t (y, -x) ds by parts gives this with the jump of phi at the TE
    in place of Gamma_b. The two differ in the discrete method: the midpoint tangential
    velocities of constant-strength source panels carry a spurious circulation (4 % of
    gamma L at 100 panels on a NACA 0018), so the sum of the "circulations" is not zero
    and :func:`surface_impulse` depends on the origin and drifts as the body travels. With
    Gamma_b, bound plus wake circulation is zero (Kelvin) and the impulse is
    origin-independent (docs/panel-method.md, "Pressure and loads").
    """
    c = body.contour
    turn = frames.rotation(heading)
    surface = -body.options.density * (np.asarray(potential) * c.lengths) @ c.normals
    te = turn @ c.trailing_edge + np.asarray(position, dtype=np.float64)
    edge = body.options.density * bound_circulation * np.array([te[1], -te[0]])
    return np.asarray(turn @ surface + edge)
