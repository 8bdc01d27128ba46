"""Kernels: analytic limits of the panel formulas, far-field expansion, wake sums, guard."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kutta.panel import geometry, kernels, potentials

#: A panel seen from 100 panel lengths away equals a point singularity to (1/100)^2.
POINT_LIMIT = 1e-4
#: The multipole (16 terms, ratio <= 0.4) and Gauss quadrature match exact panel sums.
FAR_FIELD = 1e-5


def test_a_tiny_panel_is_a_point_source_and_vortex() -> None:
    start, end = np.array([0.0, 0.0]), np.array([0.01, 0.0])
    point = np.array([[0.3, 0.7]])
    r = point[0] - 0.5 * (start + end)
    source = 0.01 * r / (2 * math.pi * (r @ r))
    swirl = 0.01 * np.array([-r[1], r[0]]) / (2 * math.pi * (r @ r))
    np.testing.assert_allclose(
        kernels.panel_velocity(point, start, end, 1.0, 0.0)[0], source, rtol=POINT_LIMIT
    )
    np.testing.assert_allclose(
        kernels.panel_velocity(point, start, end, 0.0, 1.0)[0], swirl, rtol=POINT_LIMIT
    )


def test_panel_velocity_jumps_by_half_the_strengths_across_the_panel() -> None:
    start, end = np.array([0.0, 0.0]), np.array([1.0, 0.0])
    # outward normal of a panel running +x is -y: the outer side is below
    below = kernels.panel_velocity(np.array([[0.5, -1e-9]]), start, end, 2.0, 3.0)[0]
    np.testing.assert_allclose(below, [1.5, -1.0], atol=1e-8)


def test_multipole_and_quadrature_match_the_exact_panel_sum() -> None:
    contour = geometry.naca_symmetric(0.18, 60)
    sigma = np.random.default_rng(3).normal(size=60)
    points = np.array([[3.0, 0.5], [-1.5, 1.0], [0.5, 0.4], [1.2, -0.05]])
    groups = potentials.panel_groups(contour.nodes, 2.5)
    fast = kernels.body_velocity(
        contour.nodes, sigma, np.full(60, 0.4), points, contour.centroid, 1.5, *groups
    )
    exact = sum(
        kernels.panel_velocity(points, contour.nodes[j], contour.nodes[j + 1], sigma[j], 0.4)
        for j in range(60)
    )
    np.testing.assert_allclose(fast, exact, atol=FAR_FIELD * np.max(np.abs(exact)))


@pytest.mark.parametrize("thickness", [0.18, 0.01])
def test_panel_groups_match_the_exact_panel_sum_near_the_body(thickness: float) -> None:
    """Points within the body's far radius, where each group of panels is seen through its
    own multipole when far from it: the exact sum of every panel, on the NACA 0018 and on
    a plate of 1 % thickness."""
    contour = geometry.naca_symmetric(thickness, 200)
    rng = np.random.default_rng(5)
    sigma, gamma = rng.normal(size=200), rng.normal(size=200)
    angle = rng.uniform(0.0, 2.0 * np.pi, 200)
    radius = rng.uniform(0.53, 1.2, 200)
    points = contour.centroid + np.column_stack(
        [radius * np.cos(angle), 0.4 * radius * np.sin(angle)]
    )
    groups = potentials.panel_groups(contour.nodes, 2.5)
    fast = kernels.body_velocity(
        contour.nodes, sigma, gamma, points, contour.centroid, 1e9, *groups
    )
    exact = sum(
        kernels.panel_velocity(points, contour.nodes[j], contour.nodes[j + 1], sigma[j], gamma[j])
        for j in range(200)
    )
    np.testing.assert_allclose(fast, exact, atol=FAR_FIELD * np.max(np.abs(exact)))


def test_wake_self_induction_conserves_impulse_and_skips_itself() -> None:
    rng = np.random.default_rng(0)
    positions = rng.normal(size=(50, 2))
    circulations = rng.normal(size=50)
    velocity = kernels.vortex_self_velocity(positions, circulations, 1e-3)
    # sum Gamma_k u_k = 0 for mutual induction (impulse conserved)
    np.testing.assert_allclose(circulations @ velocity, 0.0, atol=1e-12)
    direct = kernels.vortex_velocity(positions[1:], circulations[1:], 1e-3, positions[:1])
    np.testing.assert_allclose(velocity[0], direct[0], rtol=1e-12)


def test_guard_pushes_points_out_of_the_body() -> None:
    contour = geometry.ellipse(0.5, 0.1, 80)
    points = np.array([[0.0, 0.0], [0.0, 0.1005], [0.0, 0.5], [0.499, 0.0]])
    moved = kernels.guard_points(contour.nodes, points, 0.01, contour.nodes[0], 0.0)
    assert moved == 3
    assert points[0, 1] < -0.1 or points[0, 1] > 0.1
    np.testing.assert_array_equal(points[2], [0.0, 0.5])
    assert abs(points[1, 1]) > 0.105
