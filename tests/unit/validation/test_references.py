"""Exact references: Joukowski added mass from the conformal map, Theodorsen's lift."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kutta.errors import ParameterError
from kutta.panel import geometry
from kutta.validation import references as ref

#: The paper-like 12 % Joukowski foil of the validation cases.
A, ZETA_C = 1.0, -0.10202
#: Agreement asked of the analytic and spectral added mass.
AGREEMENT = 1e-10
#: Reference points (chord frame): mid-chord, an off-axis point, the LE.
POINTS = ((0.5, 0.0), (0.3, 0.2), (0.0, 0.0), (1.1, -0.4))


@pytest.fixture(scope="module")
def chord_map() -> ref.JoukowskiChordMap:
    return ref.joukowski_map(A, ZETA_C)


def test_chord_map_matches_kuttas_foil(chord_map: ref.JoukowskiChordMap) -> None:
    foil = geometry.joukowski(A, ZETA_C, 200)
    assert chord_map.scale == pytest.approx(foil.scale, rel=1e-14)
    assert chord_map.leading_edge == pytest.approx(foil.leading_edge_z.real, rel=1e-14)
    z, _ = chord_map.boundary(np.array([0.0, math.pi]))
    np.testing.assert_allclose(z, [1.0, 0.0], atol=1e-14)  # TE at (1, 0), LE at 0
    # the panel nodes lie on the mapped circle (within the 1e-4 spacing of the samples)
    fine, _ = chord_map.boundary(np.linspace(0.0, 2.0 * math.pi, 20001))
    nodes = foil.contour.nodes[:, 0] + 1j * foil.contour.nodes[:, 1]
    assert np.max(np.min(np.abs(nodes[:, None] - fine[None, :]), axis=1)) < 1e-4


def test_laurent_series_is_the_map(chord_map: ref.JoukowskiChordMap) -> None:
    angle = np.linspace(0.0, 2.0 * math.pi, 37)
    sigma = chord_map.radius * np.exp(1j * angle)
    c = ref.joukowski_laurent(chord_map)
    n = np.arange(1, c.size + 1)
    series = sigma + chord_map.constant + np.sum(c[:, None] * sigma[None, :] ** -n[:, None], 0)
    np.testing.assert_allclose(series, chord_map.boundary(angle)[0], atol=1e-14)


def test_area_and_centroid_closed_form_series_and_polygon(
    chord_map: ref.JoukowskiChordMap,
) -> None:
    c = ref.joukowski_laurent(chord_map)
    area = ref.joukowski_area(chord_map)
    centroid = ref.joukowski_centroid(chord_map)
    assert ref.laurent_area(chord_map.radius, c) == pytest.approx(area, rel=1e-13)
    np.testing.assert_allclose(
        ref.laurent_centroid(chord_map.radius, chord_map.constant, c), centroid, atol=1e-14
    )
    # trapezoid rule on the circle (spectrally accurate): A = oint Im(conj(z) dz) / 2,
    # iint z dA = oint |z|^2 dz / 2i
    angle = 2.0 * math.pi * np.arange(256) / 256
    z, dz = chord_map.boundary(angle)
    step = 2.0 * math.pi / 256
    trapezoid_area = 0.5 * float(np.sum(np.imag(np.conj(z) * dz))) * step
    moment = complex(np.sum(np.abs(z) ** 2 * dz) * step / 2j)
    assert trapezoid_area == pytest.approx(area, rel=1e-13)
    assert moment / trapezoid_area == pytest.approx(complex(*centroid), abs=1e-13)
    contour = geometry.joukowski(A, ZETA_C, 1600).contour  # polygon: O(N^-2)
    assert contour.area == pytest.approx(area, rel=1e-5)
    np.testing.assert_allclose(contour.centroid, centroid, atol=1e-5)


@pytest.mark.parametrize("point", POINTS)
def test_closed_form_series_and_spectral_agree(
    chord_map: ref.JoukowskiChordMap, point: tuple[float, float]
) -> None:
    closed = ref.joukowski_added_mass(chord_map, point)
    series = ref.laurent_added_mass(
        chord_map.radius, chord_map.constant, ref.joukowski_laurent(chord_map), point
    )
    spectral = ref.spectral_added_mass(chord_map.boundary, point)
    np.testing.assert_allclose(series, closed, rtol=0.0, atol=AGREEMENT)
    np.testing.assert_allclose(spectral, closed, rtol=0.0, atol=AGREEMENT)
    np.testing.assert_allclose(closed, closed.T, atol=0.0)
    assert np.all(np.linalg.eigvalsh(closed) > 0.0)


def test_symmetric_foil_zeros(chord_map: ref.JoukowskiChordMap) -> None:
    on_axis = ref.joukowski_added_mass(chord_map, (0.4, 0.0))
    assert on_axis[0, 1] == 0.0
    assert on_axis[0, 2] == 0.0
    off_axis = ref.joukowski_added_mass(chord_map, (0.4, 0.3))
    assert off_axis[0, 2] == pytest.approx(0.3 * off_axis[0, 0], rel=1e-14)


def test_spectral_converges_exponentially(chord_map: ref.JoukowskiChordMap) -> None:
    exact = ref.joukowski_added_mass(chord_map, (0.5, 0.0))
    coarse = ref.spectral_added_mass(chord_map.boundary, (0.5, 0.0), samples=16)
    medium = ref.spectral_added_mass(chord_map.boundary, (0.5, 0.0), samples=32)
    assert np.max(np.abs(medium - exact)) < 1e-3 * np.max(np.abs(coarse - exact))


@pytest.mark.parametrize(("origin", "point"), [(POINTS[0], POINTS[1]), (POINTS[2], POINTS[3])])
def test_transfer_matches_the_direct_matrix(
    chord_map: ref.JoukowskiChordMap, origin: tuple[float, float], point: tuple[float, float]
) -> None:
    moved = ref.transfer_added_mass(ref.joukowski_added_mass(chord_map, origin), origin, point)
    np.testing.assert_allclose(moved, ref.joukowski_added_mass(chord_map, point), atol=1e-14)


def test_transfer_of_an_asymmetric_body_and_its_formulas() -> None:
    # a body without symmetry: complex Laurent coefficients give m12, m16 != 0
    radius, constant = 1.0, 0.2 + 0.1j
    c = np.array([0.3 + 0.1j, -0.05 + 0.04j, 0.02j])
    origin, point = (0.1, -0.2), (-0.4, 0.7)
    m = ref.laurent_added_mass(radius, constant, c, origin)
    assert abs(m[0, 1]) > 1e-3
    assert abs(m[0, 2]) > 1e-3
    moved = ref.transfer_added_mass(m, origin, point)
    np.testing.assert_allclose(
        moved, ref.laurent_added_mass(radius, constant, c, point), atol=1e-13
    )
    dx, dy = point[0] - origin[0], point[1] - origin[1]
    assert moved[1, 2] == pytest.approx(m[1, 2] + dy * m[0, 1] - dx * m[1, 1], abs=1e-14)
    assert moved[0, 2] == pytest.approx(m[0, 2] + dy * m[0, 0] - dx * m[0, 1], abs=1e-14)
    n = np.arange(1, c.size + 1)

    def boundary(angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = radius * np.exp(1j * angle)
        powers = s[None, :] ** -n[:, None]
        z = s + constant + c @ powers
        return z, 1j * s * (1.0 - (c * n) @ (powers / s[None, :]))

    np.testing.assert_allclose(ref.spectral_added_mass(boundary, point), moved, atol=1e-12)


def test_circle_and_ellipse_limits_of_the_series() -> None:
    radius = 0.7
    circle = ref.laurent_added_mass(radius, 0.0, np.array([]))
    np.testing.assert_allclose(circle, np.diag([1.0, 1.0, 0.0]) * math.pi * radius**2, atol=1e-15)
    offset = ref.laurent_added_mass(radius, 0.0, np.array([]), (0.0, -0.3))
    assert offset[2, 2] == pytest.approx(0.09 * math.pi * radius**2, rel=1e-14)
    c2 = 0.2  # z = sigma + c^2 / sigma: semi-axes R + c^2/R, R - c^2/R
    major, minor = radius + c2 / radius, radius - c2 / radius
    ellipse = ref.laurent_added_mass(radius, 0.0, np.array([c2]))
    expected = math.pi * np.array([minor**2, major**2, (major**2 - minor**2) ** 2 / 8.0])
    np.testing.assert_allclose(np.diag(ellipse), expected, rtol=1e-14)


def test_flat_plate_limit() -> None:
    plate = ref.joukowski_map(1.0, -1e-9)
    mid = ref.joukowski_added_mass(plate, (0.5, 0.0))
    assert mid[0, 0] == pytest.approx(0.0, abs=1e-12)
    assert mid[1, 1] == pytest.approx(math.pi / 4.0, rel=1e-7)
    assert mid[2, 2] == pytest.approx(math.pi / 128.0, rel=1e-7)
    assert mid[1, 2] == pytest.approx(0.0, abs=1e-8)
    leading = ref.joukowski_added_mass(plate, (0.0, 0.0))
    assert leading[1, 2] == pytest.approx(math.pi / 8.0, rel=1e-7)  # heaving nose-down
    assert leading[2, 2] == pytest.approx(9.0 * math.pi / 128.0, rel=1e-7)


def test_thin_foil_approaches_the_plate_at_second_order() -> None:
    errors = [
        abs(ref.joukowski_added_mass(ref.joukowski_map(1.0, -e))[1, 1] / (math.pi / 4) - 1)
        for e in (1e-2, 1e-3)
    ]
    assert 50.0 < errors[0] / errors[1] < 200.0


def test_density_scales_and_bad_maps_are_refused(chord_map: ref.JoukowskiChordMap) -> None:
    np.testing.assert_allclose(
        ref.joukowski_added_mass(chord_map, density=2.5),
        2.5 * ref.joukowski_added_mass(chord_map),
        rtol=1e-15,
    )
    for zeta_c in (0.0, -1.0, 0.3):
        with pytest.raises(ParameterError, match="zeta_c"):
            ref.joukowski_map(1.0, zeta_c)


@pytest.mark.parametrize(
    ("k", "real", "imag"),
    [(0.1, 0.8319, -0.1723), (0.5, 0.5979, -0.1507), (1.0, 0.5394, -0.1003)],
)
def test_theodorsen_function_tabulated(k: float, real: float, imag: float) -> None:
    value = ref.theodorsen_function(k)
    assert value.real == pytest.approx(real, abs=1e-4)
    assert value.imag == pytest.approx(imag, abs=1e-4)


def test_theodorsen_function_limits() -> None:
    assert ref.theodorsen_function(0.0) == 1.0
    assert abs(ref.theodorsen_function(1e-6) - 1.0) < 1e-4
    assert abs(ref.theodorsen_function(1e4) - 0.5) < 1e-4
    with pytest.raises(ParameterError):
        ref.theodorsen_function(-0.1)


def test_theodorsen_quasi_steady_limit() -> None:
    k, h, alpha = 1e-4, 0.02, 0.01
    heave = ref.theodorsen_lift_coefficient(k, heave_amplitude=h)
    # heaving up at h f cos(f t) lowers the angle of attack: CL = -2 pi h f cos(f t) / U
    assert heave == pytest.approx(-2j * math.pi * k * h / 0.5, rel=2e-3)
    for axis in (0.0, 0.25, 0.5, 1.0):
        pitch = ref.theodorsen_lift_coefficient(0.0, pitch_amplitude=alpha, pitch_axis=axis)
        assert pitch == pytest.approx(2.0 * math.pi * alpha, rel=1e-14)


def test_theodorsen_kinematic_identities() -> None:
    k, h, alpha = 0.7, 0.03, 0.02
    heave = ref.theodorsen_lift_coefficient(k, heave_amplitude=h)
    pitch = ref.theodorsen_lift_coefficient(k, pitch_amplitude=alpha, pitch_axis=0.25)
    both = ref.theodorsen_lift_coefficient(k, h, alpha, 0.0, 0.25)
    assert both == pytest.approx(heave + pitch, rel=1e-14)
    turned = ref.theodorsen_lift_coefficient(k, 0.0, alpha, 1.1, 0.25)
    assert turned == pytest.approx(pitch * np.exp(1.1j), rel=1e-14)
    # nose-up pitch about x_p = pitch about x_q plus a heave (x_p - x_q) alpha, in phase
    about_half = ref.theodorsen_lift_coefficient(k, pitch_amplitude=alpha, pitch_axis=0.5)
    shifted = ref.theodorsen_lift_coefficient(k, (0.5 - 0.25) * alpha, alpha, 0.0, 0.25)
    assert about_half == pytest.approx(shifted, rel=1e-13)
    # chord scaling: the same k and h / c give the same CL
    assert ref.theodorsen_lift_coefficient(k, 2 * h, chord=2.0) == pytest.approx(heave, rel=1e-14)


def test_naca_centroid_matches_the_polygon() -> None:
    assert ref.NACA_CLOSED_COEFFICIENTS == geometry.NACA_COEFFICIENTS
    for thickness in (0.02, 0.18):
        contour = geometry.naca_symmetric(thickness, 1600)
        np.testing.assert_allclose(contour.centroid, ref.naca_centroid(), atol=1e-5)


def test_spectral_needs_an_even_sample_count(chord_map: ref.JoukowskiChordMap) -> None:
    with pytest.raises(ParameterError, match="even"):
        ref.spectral_added_mass(chord_map.boundary, samples=65)
