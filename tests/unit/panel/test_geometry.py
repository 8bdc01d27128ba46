"""Geometry: closed counter-clockwise contours, shapes, the Joukowski constant b."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kutta.errors import ParameterError
from kutta.panel import geometry

#: Thickness of a NACA section is exact at the nodes up to the cosine spacing's sampling.
THICKNESS_SAMPLING = 2e-3
#: The exact polygon area of a 400-gon inscribed in an ellipse is within 1e-4 relative.
POLYGON_AREA = 1e-4


@pytest.mark.parametrize("spacing", geometry.SPACINGS)
def test_naca_contour_is_closed_counter_clockwise_with_the_requested_panels(spacing: str) -> None:
    contour = geometry.naca_symmetric(0.18, 60, spacing)
    assert contour.panels == 60
    np.testing.assert_array_equal(contour.nodes[0], contour.nodes[-1])
    np.testing.assert_allclose(contour.trailing_edge, [1.0, 0.0], atol=1e-15)
    assert contour.area > 0.0
    # upper surface first: the second node lies above the chord
    assert contour.nodes[1, 1] > 0.0
    assert 2 * np.max(contour.nodes[:, 1]) == pytest.approx(0.18, abs=THICKNESS_SAMPLING)


def test_normals_point_out_of_the_body() -> None:
    contour = geometry.ellipse(0.5, 0.2, 40)
    outward = np.einsum("ij,ij->i", contour.normals, contour.midpoints - contour.centroid)
    assert np.all(outward > 0.0)


def test_ellipse_area_and_moved_frame() -> None:
    contour = geometry.ellipse(0.5, 0.1, 400)
    assert contour.area == pytest.approx(math.pi * 0.05, rel=POLYGON_AREA)
    moved = contour.moved(np.array([0.5, 0.0]), math.pi)
    np.testing.assert_allclose(moved.trailing_edge, [0.0, 0.0], atol=1e-15)
    assert moved.area == pytest.approx(contour.area)


def test_joukowski_constant_b_tends_to_a_quarter_chord_for_a_thin_foil() -> None:
    for offset, tolerance in ((-1e-3, 1e-5), (-1e-2, 1e-3)):
        foil = geometry.joukowski(1.0, offset, 40)
        b = geometry.joukowski_constraint_distance(1.0, offset)
        assert b / foil.scale == pytest.approx(0.25, abs=tolerance)
    # a thick foil moves the constraint point forward of the thin limit
    assert geometry.joukowski_constraint_distance(1.0, -0.3) < 1.0


def test_mapped_foils_have_unit_chord_and_a_sharp_trailing_edge() -> None:
    for foil in (geometry.joukowski(1.0, -0.1, 80), geometry.karman_trefftz(1.0, 0.1, 0.3, 80)):
        nodes = foil.contour.nodes
        assert np.min(nodes[:, 0]) == pytest.approx(0.0, abs=1e-9)
        assert np.max(nodes[:, 0]) == pytest.approx(1.0, abs=1e-12)
        assert foil.contour.sharp_trailing_edge


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: geometry.naca_symmetric(0.18, 7), "panels"),
        (lambda: geometry.naca_symmetric(0.18, 101), "even"),
        (lambda: geometry.naca_symmetric(-0.1, 100), "thickness"),
        (lambda: geometry.naca_symmetric(0.18, 100, "random"), "spacing"),
        (lambda: geometry.joukowski(1.0, 0.2, 100), "zeta_c"),
        (lambda: geometry.karman_trefftz(1.0, 0.1, 2.0, 100), "trailing_edge_angle"),
        (lambda: geometry.Contour(geometry.ellipse().nodes[::-1]), "counter-clockwise"),
    ],
)
def test_invalid_geometry_is_refused(build: object, message: str) -> None:
    assert callable(build)
    with pytest.raises(ParameterError, match=message):
        build()


def test_trailing_edge_spacing_clusters_the_nodes_more_at_the_trailing_edge_only() -> None:
    te, cosine = (geometry.chord_stations(100, s) for s in ("trailing-edge", "cosine"))
    assert te[0] == cosine[0] == 1.0
    assert te[-1] == cosine[-1] == 0.0
    assert np.all(np.diff(te) < 0.0)
    # beta = pi u^1.5: the first TE interval shrinks from ~u^2 to ~u^3
    assert (1.0 - te[1]) < 0.2 * (1.0 - cosine[1])
    # at the leading edge the two are of the same order (beta stays linear in u there)
    assert 0.5 < te[-2] / cosine[-2] < 3.0
