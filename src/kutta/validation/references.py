"""Exact references for the panel method: Joukowski added mass and Theodorsen's lift.

Pure numpy/scipy (no panel imports), so the references stay fixed while the solver changes.

**Added mass from a conformal map.** A body is the image of the circle |sigma| = R under
z = sigma + c_0 + sum_{n>=1} c_n sigma^-n. On the circle, sigma = R e^{i theta},

    z - p = sum_{n<=1} Z_n e^{i n theta},  Z_1 = R, Z_0 = c_0 - p, Z_{-n} = c_n R^-n.

The Kirchhoff stream functions of unit surge, sway and yaw about the point p are, on the
body, psi_1 = y, psi_2 = -x, psi_3 = -|z - p|^2 / 2 (kutta's outward normal turned from
the counter-clockwise tangent; d psi_j / ds = n_j, n_3 = (x - x_p) n_y - (y - y_p) n_x).
Writing psi_j = sum_k d^j_k e^{i k theta}, the exterior potential that decays at infinity
has phi_j = sum_k -i sign(k) d^j_k e^{i k theta} on the circle, and

    M_ij = -rho oint phi_i n_j ds = -rho oint phi_i d psi_j
         = 4 pi rho sum_{k>=1} k Re(d^i_k conj(d^j_k)),

with d^1_k = (Z_k - conj Z_{-k}) / 2i, d^2_k = -(Z_k + conj Z_{-k}) / 2 and
d^3_k = -e_k / 2, e_k = sum_m Z_{m+k} conj(Z_m) the Fourier coefficients of |z - p|^2.
This gives Sedov's m11 = rho [2 pi (R^2 - Re c_1) - A], m22 = rho [2 pi (R^2 + Re c_1) - A]
(A = pi (R^2 - sum n |c_n|^2 R^-2n) the area) and m26, m66 as series in the c_n
(:func:`laurent_added_mass`). For kutta's Joukowski foil the c_n are geometric and the
series sum in closed form (:func:`joukowski_added_mass`); :func:`spectral_added_mass`
checks both by an independent trapezoid rule on the circle.

**Theodorsen.** :func:`theodorsen_function` and :func:`theodorsen_lift_coefficient`, in
kutta's heave-up, nose-up, stream-along-+x conventions (see that function).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.special

from kutta import checks
from kutta.errors import ParameterError

#: Fluid density of kutta's panel method (SolverOptions.density) [mass / BL^2].
DEFAULT_DENSITY = 1.0
#: Circle samples of the spectral check: the Joukowski map's Fourier coefficients on the
#: circle fall as q^n, q = |zeta_c| / R (0.093 for the paper's foil, below 1/2 for every
#: zeta_c in (-a, 0)), so 256 samples (aliasing ~ q^128) resolve them far below round-off.
SPECTRAL_SAMPLES = 256
#: Laurent terms kept by :func:`joukowski_laurent`: stop once q^n is below round-off.
LAURENT_TOLERANCE = 1e-18
#: Most Laurent terms :func:`joukowski_laurent` returns (q < 1/2 needs at most 60).
MAX_LAURENT_TERMS = 2000
#: NACA 4-digit half-thickness y = 5 t sum a_i x^e_i, with the closed-trailing-edge last
#: coefficient (-0.1036, as kutta.panel.geometry.NACA_COEFFICIENTS), and its exponents.
NACA_CLOSED_COEFFICIENTS = (0.2969, -0.1260, -0.3516, 0.2843, -0.1036)
NACA_EXPONENTS = (0.5, 1.0, 2.0, 3.0, 4.0)


@dataclass(frozen=True)
class JoukowskiChordMap:
    """kutta's Joukowski foil (:func:`kutta.panel.geometry.joukowski`) in the chord frame.

    The map z = w + a^2 / w, w = zeta + zeta_c, |zeta| = a - zeta_c, divided by the chord
    in map units and shifted to put the LE at 0 and the TE at 1, is
    Z = sigma + c_0 + sum_{n>=1} c_n sigma^-n on |sigma| = R with c_n = b q^(n-1) R^n
    (expand a^2 / (zeta + zeta_c) in powers of zeta_c / zeta, sigma = zeta / scale): its
    Fourier coefficients on the circle are Z_1 = R, Z_0 = c_0, Z_{-n} = b q^(n-1).

    Attributes:
        a, zeta_c: the map parameters (zeta_c in (-a, 0)).
        radius: R, circle radius in chord units [chord].
        constant: c_0 = (zeta_c - LE) / scale [chord].
        first: b = a^2 / (scale (a - zeta_c)), the first boundary coefficient [chord].
        ratio: q = -zeta_c / (a - zeta_c), the ratio of successive coefficients.
        scale: chord in map units; leading_edge: LE in map units (real).
    """

    a: float
    zeta_c: float
    radius: float
    constant: float
    first: float
    ratio: float
    scale: float
    leading_edge: float

    def boundary(self, angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(K,) complex chord-frame points Z and dZ/dtheta at circle angles (K,) [rad].

        Evaluated from the map itself (not its Laurent series); theta = 0 is the TE.
        """
        big_r = self.a - self.zeta_c
        zeta = big_r * np.exp(1j * np.asarray(angle, dtype=np.float64))
        w = zeta + self.zeta_c
        z = w + self.a**2 / w
        dz = 1j * zeta * (1.0 - self.a**2 / w**2)
        return (z - self.leading_edge) / self.scale, dz / self.scale


def joukowski_map(a: float, zeta_c: float) -> JoukowskiChordMap:
    """The chord-frame data of ``geometry.joukowski(a, zeta_c, N)`` (any N).

    The LE is the image of zeta = -(a - zeta_c) (the foil is symmetric about the real axis),
    the TE that of zeta = a - zeta_c, z = 2a.
    """
    a_f = checks.positive("a", a)
    zc = checks.finite("zeta_c", zeta_c)
    if not -a_f < zc < 0.0:
        raise ParameterError(f"zeta_c must be in (-a, 0) = ({-a_f}, 0), got {zc!r}")
    big_r = a_f - zc
    w_le = -big_r + zc
    leading_edge = w_le + a_f**2 / w_le
    scale = 2.0 * a_f - leading_edge
    return JoukowskiChordMap(
        a=a_f,
        zeta_c=zc,
        radius=big_r / scale,
        constant=(zc - leading_edge) / scale,
        first=a_f**2 / (scale * big_r),
        ratio=-zc / big_r,
        scale=scale,
        leading_edge=leading_edge,
    )


def joukowski_laurent(chord_map: JoukowskiChordMap) -> np.ndarray:
    """(K,) Laurent coefficients c_1..c_K of the chord-frame map, c_n = b q^(n-1) R^n.

    Truncated where q^n falls below :data:`LAURENT_TOLERANCE` (K <= MAX_LAURENT_TERMS).
    """
    q, b, big_r = chord_map.ratio, chord_map.first, chord_map.radius
    count = MAX_LAURENT_TERMS
    if q > 0.0:
        count = min(count, max(1, math.ceil(math.log(LAURENT_TOLERANCE) / math.log(q))))
    n = np.arange(1, count + 1)
    return np.asarray(b * q ** (n - 1.0) * big_r**n)


def _as_complex(point: np.ndarray | tuple[float, float]) -> complex:
    values = checks.finite_array("point", np.asarray(point, dtype=np.float64), (2,))
    return complex(values[0], values[1])


def _kirchhoff_coefficients(modes: np.ndarray) -> np.ndarray:
    """(3, K + 1) d^j_k, k = 1..K + 1, from the Fourier coefficients (K + 2,) of z - p,
    ``modes[j] = Z_{1 - j}`` (Z_1, Z_0, Z_-1, ..., Z_-K)."""
    count = modes.shape[0] - 1  # k = 1 .. K + 1
    k = np.arange(1, count + 1)
    plus = np.where(k == 1, modes[0], 0.0)  # Z_k: only Z_1 is non-zero for k >= 1
    minus = np.zeros(count, dtype=np.complex128)  # Z_{-k}, k = 1..K
    minus[: count - 1] = modes[2:]
    e = np.array([np.sum(modes[: modes.shape[0] - kk] * np.conj(modes[kk:])) for kk in k])
    # e_k = sum_m Z_{m+k} conj(Z_m): modes index i holds Z_{1-i}, so Z_{m+k} = modes[i - k]
    return np.array([(plus - np.conj(minus)) / 2j, -(plus + np.conj(minus)) / 2.0, -e / 2.0])


def laurent_added_mass(
    radius: float,
    constant: complex,
    coefficients: np.ndarray,
    point: np.ndarray | tuple[float, float] = (0.0, 0.0),
    density: float = DEFAULT_DENSITY,
) -> np.ndarray:
    """(3, 3) added mass of the image of |sigma| = radius under a Laurent map, about ``point``.

    Args:
        radius: R [length]; constant: c_0 (complex) [length].
        coefficients: (K,) complex c_1..c_K of z = sigma + c_0 + sum c_n sigma^-n
            (a finite series; truncate a convergent one below round-off).
        point: (2,) reference point (x_p, y_p) [length].
        density: rho [mass / length^2].

    Returns M in the order (surge u, sway v, yaw omega): [mass], [mass length],
    [mass length^2] by entry; M_ij = 4 pi rho sum_k k Re(d^i_k conj d^j_k) (module doc).
    """
    big_r = checks.positive("radius", radius)
    c = np.asarray(coefficients, dtype=np.complex128).reshape(-1)
    n = np.arange(1, c.shape[0] + 1)
    modes = np.concatenate([[big_r, complex(constant) - _as_complex(point)], c / big_r**n])
    d = _kirchhoff_coefficients(modes)
    k = np.arange(1, d.shape[1] + 1)
    return np.asarray(4.0 * math.pi * density * np.real((d * k) @ np.conj(d).T))


def laurent_area(radius: float, coefficients: np.ndarray) -> float:
    """Area enclosed by the image of |sigma| = radius: pi (R^2 - sum n |c_n|^2 R^-2n)."""
    c = np.asarray(coefficients, dtype=np.complex128).reshape(-1)
    n = np.arange(1, c.shape[0] + 1)
    return float(math.pi * (radius**2 - np.sum(n * np.abs(c) ** 2 / radius ** (2 * n))))


def laurent_centroid(radius: float, constant: complex, coefficients: np.ndarray) -> np.ndarray:
    """(2,) area centroid of the image of |sigma| = radius [length].

    Green's theorem, oint |z|^2 dz = 2i iint z dA, term by term on the circle:
    iint z dA = pi [R conj(e_1) - sum_k k Z_{-k} e_k] (e_k of |z|^2, module doc).
    """
    c = np.asarray(coefficients, dtype=np.complex128).reshape(-1)
    n = np.arange(1, c.shape[0] + 1)
    modes = np.concatenate([[radius, complex(constant)], c / radius**n])
    e = -2.0 * _kirchhoff_coefficients(modes)[2]
    k = np.arange(1, e.shape[0] + 1)
    minus = np.zeros(e.shape[0], dtype=np.complex128)
    minus[: e.shape[0] - 1] = modes[2:]
    moment = math.pi * (radius * np.conj(e[0]) - np.sum(k * minus * e))
    centre = moment / laurent_area(radius, c)
    return np.array([centre.real, centre.imag])


def _joukowski_sums(chord_map: JoukowskiChordMap, point: complex) -> tuple[complex, complex]:
    """(e_1, E) of |Z - p|^2 for the Joukowski map: e_k = E q^(k-2) for k >= 2.

    With beta_n = b q^(n-1) and gamma = c_0 - p: e_1 = R conj(gamma) + gamma b + S_1,
    E = R b + gamma b q + b^2 q^2 / (1 - q^2), S_1 = sum_j beta_j beta_{j+1} = b^2 q / (1 - q^2).
    """
    big_r, b, q = chord_map.radius, chord_map.first, chord_map.ratio
    gamma = chord_map.constant - point
    tail = b * b / (1.0 - q * q)
    e_1 = big_r * gamma.conjugate() + gamma * b + tail * q
    e_big = big_r * b + gamma * b * q + tail * q * q
    return e_1, e_big


def joukowski_area(chord_map: JoukowskiChordMap) -> float:
    """Exact area of the chord-frame Joukowski foil, pi (R^2 - b^2 / (1 - q^2)^2) [chord^2]."""
    b, q = chord_map.first, chord_map.ratio
    return math.pi * (chord_map.radius**2 - b * b / (1.0 - q * q) ** 2)


def joukowski_centroid(chord_map: JoukowskiChordMap) -> np.ndarray:
    """(2,) exact area centroid of the chord-frame Joukowski foil [chord] (y = 0).

    iint z dA = pi [(R - b) e_1 - b q E (2 - q^2) / (1 - q^2)^2] with e_1, E about p = 0.
    """
    b, q = chord_map.first, chord_map.ratio
    e_1, e_big = _joukowski_sums(chord_map, 0.0)
    series = (2.0 - q * q) / (1.0 - q * q) ** 2  # sum_{k>=2} k q^(2(k-2))
    moment = math.pi * ((chord_map.radius - b) * e_1 - b * q * e_big * series)
    return np.array([moment.real, moment.imag]) / joukowski_area(chord_map)


def joukowski_added_mass(
    chord_map: JoukowskiChordMap,
    point: np.ndarray | tuple[float, float] = (0.5, 0.0),
    density: float = DEFAULT_DENSITY,
) -> np.ndarray:
    """(3, 3) exact added mass of the chord-frame Joukowski foil about ``point``, closed form.

    Args:
        chord_map: from :func:`joukowski_map`.
        point: (2,) reference point in the chord frame [chord].
        density: rho [mass / chord^2].

    With R, b, q of the map, G = (2 - q^2) / (1 - q^2)^2, H = 1 / (1 - q^2)^2 and (e_1, E)
    of :func:`_joukowski_sums` (gamma = c_0 - p):
    m11 = pi rho [(R - b)^2 + b^2 (H - 1)], m22 = pi rho [(R + b)^2 + b^2 (H - 1)],
    m12 = 0, m16 = -Im(gamma) m11, m26 = pi rho [(R + b) Re e_1 + b q G Re E],
    m66 = pi rho [|e_1|^2 + G |E|^2]. Units [mass], [mass chord], [mass chord^2].
    """
    big_r, b, q = chord_map.radius, chord_map.first, chord_map.ratio
    p = _as_complex(point)
    e_1, e_big = _joukowski_sums(chord_map, p)
    r = q * q
    sum_g = (2.0 - r) / (1.0 - r) ** 2  # sum_{k>=2} k q^(2(k-2))
    sum_h = 1.0 / (1.0 - r) ** 2  # sum_{k>=1} k q^(2(k-1))
    scale = math.pi * density
    m11 = scale * ((big_r - b) ** 2 + b * b * (sum_h - 1.0))
    m22 = scale * ((big_r + b) ** 2 + b * b * (sum_h - 1.0))
    m16 = -(chord_map.constant - p).imag * m11
    m26 = scale * ((big_r + b) * e_1.real + b * q * sum_g * e_big.real)
    m66 = scale * (abs(e_1) ** 2 + sum_g * abs(e_big) ** 2)
    return np.array([[m11, 0.0, m16], [0.0, m22, m26], [m16, m26, m66]])


def spectral_added_mass(
    boundary: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    point: np.ndarray | tuple[float, float] = (0.0, 0.0),
    density: float = DEFAULT_DENSITY,
    samples: int = SPECTRAL_SAMPLES,
) -> np.ndarray:
    """(3, 3) added mass about ``point`` from the body's parametrisation by a circle angle.

    An independent check of the series: the Kirchhoff stream functions psi_j on the body
    are sampled at ``samples`` equal circle angles, the potentials phi_j of the exterior
    flow follow mode by mode (phi_k = -i sign(k) psi_k, the conjugate on the circle) and
    M_ij = -rho oint phi_i n_j ds = -rho int phi_i (d psi_j / d theta) d theta by the
    trapezoid rule (exponentially convergent for an analytic periodic integrand).

    Args:
        boundary: circle angles (K,) [rad] -> body points z (K,) complex and dz/dtheta (K,),
            counter-clockwise, from a conformal map of the circle (e.g.
            :meth:`JoukowskiChordMap.boundary`).
        point: (2,) reference point; density: rho; samples: K, even.

    Not symmetrised: its symmetry is part of the check.
    """
    count = checks.positive_int("samples", samples)
    if count % 2:
        raise ParameterError(f"samples must be even, got {count}")
    angle = 2.0 * math.pi * np.arange(count) / count
    z, dz = boundary(angle)
    rel = z - _as_complex(point)
    psi = np.array([rel.imag, -rel.real, -0.5 * np.abs(rel) ** 2])  # (3, K)
    dpsi = np.array([dz.imag, -dz.real, -(rel.real * dz.real + rel.imag * dz.imag)])
    k = np.fft.fftfreq(count, 1.0 / count)
    conjugate = -1j * np.sign(k)
    conjugate[count // 2] = 0.0  # the Nyquist mode has no conjugate
    phi = np.real(np.fft.ifft(conjugate * np.fft.fft(psi, axis=1), axis=1))
    return np.asarray(-density * (2.0 * math.pi / count) * phi @ dpsi.T)


def transfer_added_mass(
    matrix: np.ndarray,
    origin: np.ndarray | tuple[float, float],
    point: np.ndarray | tuple[float, float],
) -> np.ndarray:
    """(3, 3) added mass about ``point`` from ``matrix`` (3, 3) about ``origin`` (same frame).

    With d = point - origin, the yaw potential and normal about the new point are
    phi_3' = phi_3 - d_x phi_2 + d_y phi_1, n_3' = n_3 - d_x n_2 + d_y n_1, so M' = T M T^T,
    T = [[1, 0, 0], [0, 1, 0], [d_y, -d_x, 1]]: m16' = m16 + d_y m11 - d_x m12,
    m26' = m26 + d_y m12 - d_x m22,
    m66' = m66 + 2 d_y m16 - 2 d_x m26 + d_y^2 m11 - 2 d_x d_y m12 + d_x^2 m22.
    """
    m = checks.finite_array("matrix", np.asarray(matrix, dtype=np.float64), (3, 3))
    d = _as_complex(point) - _as_complex(origin)
    t = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [d.imag, -d.real, 1.0]])
    return np.asarray(t @ m @ t.T)


def naca_centroid() -> np.ndarray:
    """(2,) exact area centroid of a symmetric closed-TE NACA 4-digit section [chord].

    x_c = int x y dx / int y dx = sum a_i / (e_i + 2) / sum a_i / (e_i + 1), the same for
    every thickness; y_c = 0.
    """
    a = np.array(NACA_CLOSED_COEFFICIENTS)
    e = np.array(NACA_EXPONENTS)
    return np.array([float(np.sum(a / (e + 2.0)) / np.sum(a / (e + 1.0))), 0.0])


def theodorsen_function(reduced_frequency: float) -> complex:
    """Theodorsen's C(k) = H1(k) / (H1(k) + i H0(k)), H_n the Hankel functions of the second
    kind, k = omega b / U (b the half chord); C(0) = 1 (quasi-steady), C -> 1/2 as k -> inf.
    """
    k = checks.non_negative("reduced_frequency", reduced_frequency)
    if k == 0.0:
        return 1.0 + 0.0j
    h1, h0 = scipy.special.hankel2(1, k), scipy.special.hankel2(0, k)
    return complex(h1 / (h1 + 1j * h0))


def theodorsen_lift_coefficient(
    reduced_frequency: float,
    heave_amplitude: float = 0.0,
    pitch_amplitude: float = 0.0,
    pitch_phase: float = 0.0,
    pitch_axis: float = 0.25,
    chord: float = 1.0,
) -> complex:
    """Complex lift-coefficient amplitude of a flat plate heaving and pitching in a stream.

    kutta's conventions (:class:`kutta.panel.prescribed.HarmonicMotion`): stream U along
    +x, LE upstream; heave y(t) = h sin(f t), positive UP; nose-up pitch
    alpha(t) = a sin(f t + pitch_phase) (the mean angle is left out); lift F_y along +y;
    CL = F_y / (rho U^2 c / 2). The returned CL_hat gives the periodic lift as
    CL(t) = Im(CL_hat e^{i f t}) = Re(CL_hat) sin(f t) + Im(CL_hat) cos(f t), so its
    amplitude is |CL_hat| and its phase ahead of the heave sin(f t) is arg(CL_hat).

    Theodorsen (NACA Report 496, 1935) writes, with the heave h_T positive DOWN, the pitch
    axis at x = a_T b from mid-chord (b = c / 2, a_T = 2 pitch_axis - 1) and k = f b / U,

        L = pi rho b^2 (h_T'' + U alpha' - b a_T alpha'')
            + 2 pi rho U b C(k) [h_T' + U alpha + b (1/2 - a_T) alpha'],

    the added-mass (non-circulatory) and circulatory lifts. With h_T = -y, hat(y) = h,
    hat(alpha) = a e^{i pitch_phase} and d/dt -> i f this is, divided by rho U^2 b,

        CL_hat = pi [k^2 h / b + (i k + a_T k^2) hat(alpha)]
                 + 2 pi C(k) [-i k h / b + (1 + i k (1/2 - a_T)) hat(alpha)].

    Args:
        reduced_frequency: k = f c / (2 U) >= 0.
        heave_amplitude: h [BL]; pitch_amplitude: a [rad]; pitch_phase: [rad].
        pitch_axis: pivot as a fraction of the chord from the LE; chord: c [BL].
    """
    k = checks.non_negative("reduced_frequency", reduced_frequency)
    half = 0.5 * checks.positive("chord", chord)
    heave = checks.finite("heave_amplitude", heave_amplitude) / half
    alpha = checks.finite("pitch_amplitude", pitch_amplitude) * np.exp(1j * pitch_phase)
    axis = 2.0 * checks.finite("pitch_axis", pitch_axis) - 1.0
    added = math.pi * (k * k * heave + (1j * k + axis * k * k) * alpha)
    downwash = -1j * k * heave + (1.0 + 1j * k * (0.5 - axis)) * alpha
    return complex(added + 2.0 * math.pi * theodorsen_function(k) * downwash)
