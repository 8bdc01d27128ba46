"""Potential kernels, the surface derivative, the fixed-order inverse and the time formulas:
each against an independent evaluation (quadrature, numpy, polynomials)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kutta.panel import geometry, linalg, potentials
from kutta.panel.flow import adams_bashforth
from kutta.panel.solver import backward_difference

#: Gauss-Legendre quadrature of a smooth integrand, 200 points: round-off level.
QUADRATURE = 1e-10


def _doublet_kernel(
    point: np.ndarray, start: np.ndarray, end: np.ndarray, s: np.ndarray
) -> np.ndarray:
    """dG/dn_Q at ``point`` for Q = start + s (end - start) / |end - start|, G = log r / 2 pi,
    n the segment's tangent turned clockwise (kutta's outward-normal convention)."""
    tangent = (end - start) / np.linalg.norm(end - start)
    normal = np.array([tangent[1], -tangent[0]])
    q = start[None, :] + s[:, None] * tangent[None, :]
    d = q - point[None, :]
    return np.asarray((d @ normal) / (2.0 * math.pi * np.sum(d * d, axis=1)))


def test_ray_potentials_equal_quadrature_of_the_doublet_sheet() -> None:
    start, direction, length = np.array([1.0, 0.0]), np.array([1.0, 0.0]), 0.3
    points = np.array([[0.5, 0.05], [0.9, -0.02], [1.2, 0.4]])
    head, rest = potentials.ray_potentials(points, start, direction, length)
    nodes, weights = np.polynomial.legendre.leggauss(200)
    s = 0.5 * length * (nodes + 1.0)
    for k, point in enumerate(points):
        kernel = _doublet_kernel(point, start, start + length * direction, s)
        head_q = 0.5 * length * np.sum(weights * (1.0 - s / length) * kernel)
        ramp_q = 0.5 * length * np.sum(weights * (s / length) * kernel)
        # the tail beyond the panel to infinity, mapped to t in [0, 1): s = l + t / (1 - t)
        t = 0.5 * (nodes + 1.0)
        far = length + t / (1.0 - t)
        tail_kernel = _doublet_kernel(point, start, start + length * direction, far)
        tail = 0.5 * np.sum(weights * tail_kernel / (1.0 - t) ** 2)
        assert head[k] == pytest.approx(head_q, abs=QUADRATURE)
        assert rest[k] == pytest.approx(ramp_q + tail, abs=QUADRATURE)


def test_panel_potentials_equal_quadrature() -> None:
    contour = geometry.ellipse(0.5, 0.2, 12)
    source, doublet = potentials.potential_matrices(np.ascontiguousarray(contour.nodes))
    nodes, weights = np.polynomial.legendre.leggauss(200)
    i, j = 3, 7
    start, end = contour.nodes[j], contour.nodes[j + 1]
    length = float(np.linalg.norm(end - start))
    s = 0.5 * length * (nodes + 1.0)
    q = start[None, :] + s[:, None] * ((end - start) / length)[None, :]
    r = np.linalg.norm(q - contour.midpoints[i][None, :], axis=1)
    source_q = 0.5 * length * np.sum(weights * np.log(r)) / (2.0 * math.pi)
    doublet_q = (
        0.5 * length * np.sum(weights * _doublet_kernel(contour.midpoints[i], start, end, s))
    )
    assert source[i, j] == pytest.approx(source_q, abs=QUADRATURE)
    assert doublet[i, j] == pytest.approx(doublet_q, abs=QUADRATURE)
    # a closed contour's unit doublet has the principal value 1/2 on its own surface, so
    # 1/2 I + D maps a constant to itself doubled and the exterior problem is solvable
    np.testing.assert_allclose(doublet.sum(axis=1), 0.5, atol=1e-12)


def test_doublet_moments_equal_quadrature() -> None:
    contour = geometry.ellipse(0.5, 0.2, 12)
    ramp, square = potentials.doublet_moments(np.ascontiguousarray(contour.nodes))
    nodes, weights = np.polynomial.legendre.leggauss(200)
    for i, j in ((3, 7), (3, 4), (0, 11)):  # far, and the two neighbours across a node
        start, end = contour.nodes[j], contour.nodes[j + 1]
        length = float(np.linalg.norm(end - start))
        s = 0.5 * length * (nodes + 1.0)
        kernel = _doublet_kernel(contour.midpoints[i], start, end, s)
        ramp_q = 0.5 * length * np.sum(weights * (s / length) * kernel)
        square_q = 0.5 * length * np.sum(weights * (s / length) ** 2 * kernel)
        assert ramp[i, j] == pytest.approx(ramp_q, abs=QUADRATURE)
        assert square[i, j] == pytest.approx(square_q, abs=QUADRATURE)
    assert np.all(np.diag(ramp) == 0.0)
    assert np.all(np.diag(square) == 0.0)


def test_the_quadratic_doublet_integrates_a_parabola_in_arc_length_exactly() -> None:
    """Midpoint samples of phi = a + b s + c s^2 (s the arc length from the TE, once round
    the contour, so phi jumps across the edge): D' phi equals quadrature of phi on every
    panel, the two trailing-edge panels included."""
    contour = geometry.naca_symmetric(0.18, 40)
    nodes = np.ascontiguousarray(contour.nodes)
    _, doublet = potentials.potential_matrices(nodes)
    matrix = potentials.quadratic_doublet(nodes, doublet)
    lengths = contour.lengths
    offsets = np.concatenate([[0.0], np.cumsum(lengths)])
    phi = lambda s: 0.3 - 1.1 * s + 0.45 * s**2  # noqa: E731
    gauss, weights = np.polynomial.legendre.leggauss(200)
    expected = np.zeros(len(lengths))
    for j, length in enumerate(lengths):
        local = 0.5 * length * (gauss + 1.0)
        values = phi(offsets[j] + local)
        for i, point in enumerate(contour.midpoints):
            if i != j:  # on its own panel the principal value is 0
                kernel = _doublet_kernel(point, nodes[j], nodes[j + 1], local)
                expected[i] += 0.5 * length * np.sum(weights * values * kernel)
    midpoints = phi(offsets[:-1] + 0.5 * lengths)
    np.testing.assert_allclose(matrix @ midpoints, expected, atol=1e-9)
    # the constant-panel matrix misses the slope and curvature: the check can fail
    assert np.max(np.abs(doublet @ midpoints - expected)) > 1e-4


def test_surface_derivative_is_exact_for_parabolas_and_does_not_cross_the_edge() -> None:
    lengths = np.random.default_rng(4).uniform(0.5, 2.0, 20)
    s = np.cumsum(lengths) - 0.5 * lengths
    values = 3.0 + 2.0 * s - 0.7 * s**2
    derivative = potentials.surface_derivative(values, *potentials.derivative_stencil(lengths))
    np.testing.assert_allclose(derivative, 2.0 - 1.4 * s, atol=1e-11)
    columns, _ = potentials.derivative_stencil(lengths)
    assert set(columns[0]) == {0, 1, 2}
    assert set(columns[-1]) == {17, 18, 19}


#: The far expansions' truncation at 2.5 body (or group) radii: 0.4^20 / 0.6 ~ 2e-8.
EXPANSION = 3e-8


def _direct_groups(points: np.ndarray) -> potentials.PointGroups:
    """Groups that never expand: every vortex summed point by point."""
    groups = potentials.point_groups(points, 2.5)
    return groups._replace(far_radii=np.full(groups.far_radii.shape, np.inf))


def test_wake_field_local_expansion_agrees_with_the_direct_sum() -> None:
    contour = geometry.naca_symmetric(0.18, 60)
    rng = np.random.default_rng(0)
    vortices = np.vstack([rng.uniform(-6.0, 6.0, (200, 2)), [[1.05, 0.01], [1.3, -0.1]]])
    strengths = rng.normal(size=vortices.shape[0])
    points, centroid = contour.midpoints, contour.centroid
    direct = potentials.wake_field(
        vortices, strengths, points, centroid, 1e9, *_direct_groups(points)
    )
    groups = potentials.point_groups(points, 2.5)  # the solver's default
    local = potentials.wake_field(vortices, strengths, points, centroid, 1.5, *groups)
    scale = float(np.max(np.abs(direct[0])))
    np.testing.assert_allclose(local[0], direct[0], atol=1e-8 * scale)
    offset = local[1] - direct[1]
    # each vortex's potential is defined up to a constant: the two differ by one
    np.testing.assert_allclose(offset, offset.mean(), atol=1e-8 * scale)
    # the velocity is the gradient of the potential: compare along the surface
    tangents = contour.tangents
    along = np.einsum("ij,ij->i", direct[0], tangents)
    steps = np.diff(direct[1])
    mid = (
        0.5 * (along[1:] + along[:-1]) * np.linalg.norm(np.diff(contour.midpoints, axis=0), axis=1)
    )
    np.testing.assert_allclose(steps[10:20], mid[10:20], rtol=2e-2)


@pytest.mark.parametrize("thickness", [0.18, 0.01])
def test_group_expansions_of_near_vortices_agree_with_the_direct_sum(thickness: float) -> None:
    """Vortices near the body, where the group expansions act: the same velocity and the
    same potential (no 2 pi jump of any vortex's angle), on the NACA 0018 and on a plate
    of 1 % thickness with vortices just above its chord between the groups' centres and the
    centroid (where the two angles of a group expansion add up to nearly pi)."""
    contour = geometry.naca_symmetric(thickness, 200)
    points, centroid = contour.midpoints, contour.centroid
    rng = np.random.default_rng(1)
    angle = rng.uniform(0.0, 2.0 * np.pi, 300)
    radius = rng.uniform(0.52, 1.2, 300)  # the chord runs over [-0.5, 0.5] about the centroid
    ring = centroid + np.column_stack([radius * np.cos(angle), 0.3 * radius * np.sin(angle)])
    above = np.column_stack([rng.uniform(-0.45, 0.45, 60), rng.uniform(0.03, 0.2, 60)])
    vortices = np.vstack([ring, above, above * [1.0, -1.0]])
    strengths = rng.normal(size=vortices.shape[0])
    direct = potentials.wake_field(
        vortices, strengths, points, centroid, 1e9, *_direct_groups(points)
    )
    groups = potentials.point_groups(points, 2.5)
    grouped = potentials.wake_field(vortices, strengths, points, centroid, 1e9, *groups)
    scale = float(np.max(np.abs(direct[0])))
    np.testing.assert_allclose(grouped[0], direct[0], atol=EXPANSION * scale)
    potential_scale = float(np.sum(np.abs(strengths))) / (2.0 * np.pi)
    np.testing.assert_allclose(grouped[1], direct[1], atol=EXPANSION * potential_scale)


def test_fixed_order_inverse_matches_numpy() -> None:
    matrix = np.random.default_rng(2).normal(size=(40, 40)) + 40.0 * np.eye(40)
    np.testing.assert_allclose(
        linalg.inverse(matrix), np.linalg.inv(matrix), rtol=1e-12, atol=1e-15
    )
    with pytest.raises(ZeroDivisionError):
        linalg.inverse(np.zeros((3, 3)))


def test_time_formulas_are_exact_on_their_polynomials_with_variable_steps() -> None:
    f = lambda t: 1.0 + 3.0 * t - 2.0 * t**2  # noqa: E731
    t0, t1, t2 = 0.0, 0.1, 0.15  # a halved step
    rate, history = backward_difference(t2 - t1, np.array(f(t1)), np.array(f(t0)), t1 - t0)
    assert rate * f(t2) - float(history) == pytest.approx(3.0 - 4.0 * t2, abs=1e-12)
    # backward Euler after a reset
    rate, history = backward_difference(0.1, np.array(2.0), None, 0.0)
    assert (rate, float(history)) == (pytest.approx(10.0), pytest.approx(20.0))
    # Adams-Bashforth 2 integrates a linear rate exactly over an unequal step
    g = lambda t: 0.5 + 4.0 * t  # noqa: E731
    increment = adams_bashforth(t2 - t1, np.array(g(t1)), np.array(g(t0)), t1 - t0)
    exact = 0.5 * (t2 - t1) + 2.0 * (t2**2 - t1**2)
    assert float(increment) == pytest.approx(exact, abs=1e-14)
