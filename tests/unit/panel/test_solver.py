"""Solver and loads: steady closed forms, the added-mass force, pressure and Kutta."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kutta.errors import ParameterError
from kutta.panel import geometry
from kutta.panel.flow import UnsteadyFlow
from kutta.panel.loads import added_mass, steady_flow
from kutta.panel.prescribed import HarmonicMotion, simulate_prescribed
from kutta.panel.solver import BodySolver, SolverOptions

#: Translational added mass of an ellipse at 100 panels: within 0.1 % (measured 0.04 %).
ADDED_MASS = 1e-3
#: Backward-difference acceleration over dt = 0.01 of a sinusoid of period 2 pi: 1 %.
ACCELERATION_FORCE = 1e-2
#: Round-off.
ROUND_OFF = 1e-10
#: Steady pressure force on an ellipse at 100 panels (d'Alembert's zero, discretised).
DALEMBERT = 5e-4


def test_steady_flow_past_an_ellipse_without_kutta_has_no_force() -> None:
    # d'Alembert holds in the limit: the pressure force of the discrete flow is a
    # discretisation error, 4e-4 at 100 panels, falling faster than second order
    coarse, fine = (steady_flow(BodySolver(geometry.ellipse(0.5, 0.2, n)), 0.3) for n in (100, 200))
    assert max(abs(coarse.lift_coefficient), abs(coarse.drag_coefficient)) < DALEMBERT
    for name in ("lift_coefficient", "drag_coefficient"):
        assert abs(getattr(fine, name)) < abs(getattr(coarse, name)) / 4.0
    assert coarse.circulation == 0.0


def test_accelerating_ellipse_feels_minus_added_mass_times_acceleration() -> None:
    body = BodySolver(geometry.ellipse(0.5, 0.1, 100))
    mass = added_mass(body)
    assert mass[1, 1] == pytest.approx(math.pi * 0.25, rel=ADDED_MASS)
    flow = UnsteadyFlow(body)
    dt = 0.01
    # sway v = sin t from rest: the pressure force is -m22 dv/dt (no wake, no circulation)
    for k in range(1, 101):
        velocity = np.array([0.0, math.sin(k * dt), 0.0])
        system = flow.prepare(
            np.array([0.0, 1.0 - math.cos(k * dt)]), 0.0, velocity, np.zeros(2), dt
        )
        solution = system.evaluate(velocity)
        flow.commit(system, solution, np.zeros(2), 0.0, np.zeros(2), velocity)
    expected = -mass[1, 1] * math.cos(100 * dt)
    assert solution.force[1] == pytest.approx(expected, rel=ACCELERATION_FORCE)
    assert flow.wake.size == 0


def test_steady_translation_feels_the_munk_moment() -> None:
    body = BodySolver(geometry.ellipse(0.5, 0.1, 200))
    mass = added_mass(body)
    flow = UnsteadyFlow(body)
    velocity = np.array([1.0, 0.3, 0.0])
    flow.reset(body.attached_potential(velocity, np.zeros(2)))
    system = flow.prepare(np.zeros(2), 0.0, velocity, np.zeros(2), 0.1)
    solution = system.evaluate(velocity)
    munk = (mass[0, 0] - mass[1, 1]) * velocity[0] * velocity[1]
    # second order in the panel count: 0.05 % at 200 panels
    assert solution.moment == pytest.approx(munk, rel=ADDED_MASS)
    # no force in steady translation (d'Alembert), to the discretisation: 2e-4 at 200 panels
    np.testing.assert_allclose(solution.force, 0.0, atol=DALEMBERT)


@pytest.mark.parametrize("kutta", ["pressure", "velocity"])
def test_heaving_foil_meets_no_penetration_and_its_kutta_condition(kutta: str) -> None:
    contour = geometry.naca_symmetric(0.12, 80)
    options = SolverOptions(kutta=kutta)
    run = simulate_prescribed(
        contour, HarmonicMotion(1.0, 0.0, 0.2, frequency=2.0), 1.0, 0.05, options
    )
    assert np.all(np.isfinite(run.lift_coefficient))
    assert np.max(np.abs(run.total_circulation)) < ROUND_OFF
    # heave up-down symmetric about the mean: lift changes sign
    assert np.max(run.lift_coefficient) > 0.1 > -0.1 > np.min(run.lift_coefficient)


def test_pressure_kutta_condition_equalises_the_trailing_edge_pressures() -> None:
    body = BodySolver(geometry.naca_symmetric(0.18, 80).moved(np.array([0.25, 0.0]), 0.0))
    flow = UnsteadyFlow(body)
    for k in range(10):
        velocity = np.array([0.0, 0.3 * math.cos(k * 0.1), 0.5])
        system = flow.prepare(np.zeros(2), 0.05 * k, velocity, np.array([1.0, 0.0]), 0.1)
        solution = system.evaluate(velocity)
        scale = float(np.max(np.abs(solution.pressure)))
        assert abs(solution.kutta_residual) < 1e-9 * scale
        flow.commit(system, solution, np.zeros(2), 0.05 * k, np.array([1.0, 0.0]), velocity)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("density", 0.0),
        ("core_radius", -1.0),
        ("kutta", "sharp"),
        ("max_shed_length", 1e-4),
        ("potential", "linear"),
    ],
)
def test_invalid_solver_options_are_refused(field: str, value: object) -> None:
    with pytest.raises(ParameterError, match=field):
        SolverOptions(**{field: value})  # type: ignore[arg-type]


def test_the_quadratic_potential_solves_the_same_problem_more_closely_on_a_cusp() -> None:
    """Both shapes solve Green's identity to round-off; on the Joukowski foil the quadratic
    one's sway potential is nearer the exact added mass (the full check is the validation
    case)."""
    from kutta.validation import reference_cases as rc

    centroid, exact = rc.joukowski_reference()
    contour = geometry.joukowski(rc.JOUKOWSKI_A, rc.JOUKOWSKI_ZETA_C, 100).contour.moved(
        centroid, 0.0
    )
    errors = {}
    for shape in ("constant", "quadratic"):
        body = BodySolver(contour, SolverOptions(potential=shape))
        phi = body.motion_potential[1]
        residual = 0.5 * phi + body.doublet_potential @ phi
        residual -= body.source_potential @ body.motion_normal[1]
        assert np.max(np.abs(residual)) < 1e-12
        errors[shape] = abs(added_mass(body)[1, 1] / exact[1] - 1.0)
    assert errors["quadratic"] < 0.1 * errors["constant"]
