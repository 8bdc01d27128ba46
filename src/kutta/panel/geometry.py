"""Closed, counter-clockwise panelled contours of the bodies the panel method moves.

Conventions (docs/panel-method.md, "Frames"):

- A :class:`Contour` holds N + 1 nodes of N straight panels; node 0 and node N are the same
  point, the trailing edge (TE) of a foil. Nodes run counter-clockwise: from the TE along
  the upper surface (y > 0) to the leading edge (LE), then along the lower surface back.
  Panel 0 is the upper TE panel and panel N - 1 the lower one.
- The generators return the *chord frame*: LE at (0, 0), TE at (1, 0), lengths in chords
  (1 chord = 1 body length, BL). :meth:`Contour.moved` gives any other body frame.
- Panel tangents point from node i to node i + 1; outward normals are the tangents turned
  clockwise, ``n = (t_y, -t_x)``.

Shapes: symmetric NACA 4-digit sections with the closed-trailing-edge coefficient, the
paper's Joukowski foil (eq. 2) with the constant b of eq. (4), a symmetric Karman-Trefftz
foil and an ellipse.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kutta import checks, frames
from kutta.errors import ParameterError

#: Spacing rules for the nodes along the chord: "cosine" clusters them at both ends,
#: "trailing-edge" (the default of the foils) clusters them quadratically more at the TE, where
#: the potential of a sharp edge is singular (docs/panel-method.md, "Convergence").
SPACINGS = ("trailing-edge", "cosine", "uniform")
#: The "trailing-edge" spacing puts the nodes at x = (1 + cos beta) / 2 with beta = pi u^q, u
#: uniform in [0, 1]: q = 1 is cosine spacing; q = 1.5 makes the added mass of a NACA 0018
#: converge at second order (q = 2 also does, but its TE panels of 1e-7 chords at 100 panels
#: make the body-fluid iteration of the free swimmer ill-conditioned).
TRAILING_EDGE_EXPONENT = 1.5
#: Fewest panels a contour may have.
MIN_PANELS = 8
#: Closed-trailing-edge NACA 4-digit thickness coefficients (last one -0.1036, not -0.1015).
NACA_COEFFICIENTS = (0.2969, -0.1260, -0.3516, 0.2843, -0.1036)
#: Samples of the mapped circle used to place nodes at prescribed chord stations.
_FINE_SAMPLES = 20001


@dataclass(frozen=True)
class Contour:
    """A closed polygon of N panels with its panel geometry.

    Attributes:
        nodes: (N + 1, 2) float64 panel end points [BL], counter-clockwise, node N = node 0
            (the trailing edge of a foil).
        sharp_trailing_edge: True when node 0 is a sharp trailing edge that sheds vorticity
            (False for an ellipse: no Kutta condition, no wake).
        name: a short label, e.g. ``"naca0018"``.

    Derived (computed once): ``midpoints`` (N, 2) control points, ``tangents`` and
    ``normals`` (N, 2) unit vectors, ``lengths`` (N,) [BL], ``perimeter`` [BL], ``area``
    [BL^2], ``centroid`` (2,) area centroid [BL], ``polar_moment`` (second moment of
    area about the centroid [BL^4]).
    """

    nodes: np.ndarray
    sharp_trailing_edge: bool = True
    name: str = "contour"
    midpoints: np.ndarray = field(init=False, repr=False, compare=False)
    tangents: np.ndarray = field(init=False, repr=False, compare=False)
    normals: np.ndarray = field(init=False, repr=False, compare=False)
    lengths: np.ndarray = field(init=False, repr=False, compare=False)
    perimeter: float = field(init=False, repr=False, compare=False)
    area: float = field(init=False, repr=False, compare=False)
    centroid: np.ndarray = field(init=False, repr=False, compare=False)
    polar_moment: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        nodes = checks.finite_array("nodes", self.nodes, (None, 2)).copy()
        if nodes.shape[0] < MIN_PANELS + 1:
            raise ParameterError(
                f"nodes must hold at least {MIN_PANELS + 1} points ({MIN_PANELS} panels), "
                f"got {nodes.shape[0]}"
            )
        if not np.allclose(nodes[0], nodes[-1], atol=1e-12):
            raise ParameterError(
                f"nodes must be closed (last = first), got {nodes[0]} and {nodes[-1]}"
            )
        nodes[-1] = nodes[0]
        edges = np.diff(nodes, axis=0)
        lengths = np.hypot(edges[:, 0], edges[:, 1])
        if np.min(lengths) <= 1e-12:
            raise ParameterError(
                f"panel {int(np.argmin(lengths))} has zero length; nodes must be distinct"
            )
        x, y = nodes[:-1, 0], nodes[:-1, 1]
        xn, yn = nodes[1:, 0], nodes[1:, 1]
        cross = x * yn - xn * y
        area = 0.5 * float(np.sum(cross))
        if area <= 0.0:
            raise ParameterError(f"nodes must run counter-clockwise (signed area {area:.3g} <= 0)")
        cx = float(np.sum((x + xn) * cross)) / (6.0 * area)
        cy = float(np.sum((y + yn) * cross)) / (6.0 * area)
        xs, ys, xns, yns = x - cx, y - cy, xn - cx, yn - cy
        cross_c = xs * yns - xns * ys
        moment = float(np.sum(cross_c * (xs**2 + xs * xns + xns**2 + ys**2 + ys * yns + yns**2)))
        tangents = edges / lengths[:, None]
        put = object.__setattr__
        nodes.flags.writeable = False
        put(self, "nodes", nodes)
        put(self, "sharp_trailing_edge", bool(self.sharp_trailing_edge))
        put(self, "midpoints", _frozen(0.5 * (nodes[:-1] + nodes[1:])))
        put(self, "tangents", _frozen(tangents))
        put(self, "normals", _frozen(np.column_stack([tangents[:, 1], -tangents[:, 0]])))
        put(self, "lengths", _frozen(lengths))
        put(self, "perimeter", float(np.sum(lengths)))
        put(self, "area", area)
        put(self, "centroid", _frozen(np.array([cx, cy])))
        put(self, "polar_moment", moment / 12.0)

    @property
    def panels(self) -> int:
        """N, the number of panels."""
        return int(self.lengths.shape[0])

    @property
    def trailing_edge(self) -> np.ndarray:
        """(2,) float64 the trailing-edge node (node 0) [BL]."""
        return np.asarray(self.nodes[0])

    @property
    def trailing_edge_direction(self) -> np.ndarray:
        """(2,) unit vector along the bisector of the TE angle, pointing away from the body."""
        bisector = self.tangents[-1] - self.tangents[0]
        norm = float(np.hypot(bisector[0], bisector[1]))
        if norm < 1e-12:
            raise ParameterError("trailing-edge bisector undefined: the TE panels are parallel")
        return np.asarray(bisector / norm)

    def moved(self, origin: np.ndarray, angle: float, name: str | None = None) -> Contour:
        """The contour in a frame with origin ``origin`` (2,) and turned by ``angle`` [rad].

        A point p becomes ``R(angle) (p - origin)``: rotations keep the counter-clockwise
        order. ``angle = pi`` about the centroid gives kutta's swimmer body frame (x
        towards the leading edge).
        """
        shifted = (self.nodes - np.asarray(origin, dtype=np.float64)) @ frames.rotation(angle).T
        return Contour(shifted, self.sharp_trailing_edge, name or self.name)


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.ascontiguousarray(array, dtype=np.float64)
    array.flags.writeable = False
    return array


def check_panels(panels: object) -> int:
    """``panels`` if it is an even whole number >= :data:`MIN_PANELS`, else ParameterError."""
    count = checks.positive_int("panels", panels)
    if count < MIN_PANELS or count % 2:
        raise ParameterError(f"panels must be an even number >= {MIN_PANELS}, got {count}")
    return count


def chord_stations(panels: int, spacing: str) -> np.ndarray:
    """(panels // 2 + 1,) chord stations x/c from the TE (1) to the LE (0) of one surface."""
    count = check_panels(panels) // 2
    if spacing not in SPACINGS:
        raise ParameterError(f"spacing must be one of {SPACINGS}, got {spacing!r}")
    beta = np.linspace(0.0, math.pi, count + 1)
    if spacing == "trailing-edge":
        beta = math.pi * (beta / math.pi) ** TRAILING_EDGE_EXPONENT
    if spacing in ("cosine", "trailing-edge"):
        return np.asarray(0.5 * (1.0 + np.cos(beta)))
    return np.linspace(1.0, 0.0, count + 1)


def _close_from_surfaces(upper: np.ndarray, lower: np.ndarray) -> np.ndarray:
    """Nodes TE -> upper -> LE -> lower -> TE from (K, 2) surfaces running TE -> LE."""
    return np.vstack([upper, lower[::-1][1:]])


def naca_symmetric(
    thickness: float = 0.18, panels: int = 100, spacing: str = "trailing-edge"
) -> Contour:
    """A symmetric NACA 4-digit section (00tt) with a closed trailing edge, chord frame.

    Args:
        thickness: maximum thickness / chord, in (0, 0.5]; 0.18 is the paper's NACA 0018.
        panels: N, even, >= 8.
        spacing: ``"cosine"`` (clustered at LE and TE) or ``"uniform"`` in x.

    >>> naca_symmetric(0.18, 100).panels
    100
    """
    t = checks.positive("thickness", thickness)
    if t > 0.5:
        raise ParameterError(f"thickness must be in (0, 0.5], got {t!r}")
    x = chord_stations(panels, spacing)
    a0, a1, a2, a3, a4 = NACA_COEFFICIENTS
    half = 5.0 * t * (a0 * np.sqrt(x) + x * (a1 + x * (a2 + x * (a3 + x * a4))))
    half[0] = 0.0  # closed trailing edge exactly
    upper = np.column_stack([x, half])
    lower = np.column_stack([x, -half])
    return Contour(_close_from_surfaces(upper, lower), True, f"naca00{round(100 * t):02d}")


def naca4(code: str, panels: int = 100, spacing: str = "trailing-edge") -> Contour:
    """A NACA 4-digit section ``"MPTT"`` with a closed trailing edge, chord frame.

    M is the maximum camber in % of the chord, P its chord station in tenths, TT the
    thickness in %. The standard formulas: thickness ``y_t`` as :func:`naca_symmetric`
    (the closed-trailing-edge coefficient -0.1036), camber line
    ``y_c = m / p^2 (2 p x - x^2)`` for ``x < p`` and
    ``m / (1 - p)^2 (1 - 2 p + 2 p x - x^2)`` beyond, the thickness laid off normal to
    the camber line. A symmetric code (``"00TT"``) is exactly :func:`naca_symmetric`.

    >>> naca4("2412", 80).panels
    80
    """
    digits = code[4:] if code.lower().startswith("naca") else code
    if len(digits) != 4 or not digits.isdigit():
        raise ParameterError(f"a NACA 4-digit code is four digits (e.g. '2412'), got {code!r}")
    m, p, t = int(digits[0]) / 100.0, int(digits[1]) / 10.0, int(digits[2:]) / 100.0
    if t == 0.0:
        raise ParameterError(f"NACA {digits}: the thickness (last two digits) must be > 0")
    if m == 0.0:
        if p != 0.0:
            raise ParameterError(f"NACA {digits}: a symmetric section has P = 0 (00{digits[2:]})")
        return naca_symmetric(t, panels, spacing)
    if p == 0.0:
        raise ParameterError(f"NACA {digits}: a cambered section needs P in 1..9")
    x = chord_stations(panels, spacing)
    a0, a1, a2, a3, a4 = NACA_COEFFICIENTS
    half = 5.0 * t * (a0 * np.sqrt(x) + x * (a1 + x * (a2 + x * (a3 + x * a4))))
    half[0] = 0.0
    front = x < p
    camber = np.where(
        front,
        m / p**2 * (2.0 * p * x - x**2),
        m / (1.0 - p) ** 2 * (1.0 - 2.0 * p + 2.0 * p * x - x**2),
    )
    slope = np.where(front, 2.0 * m / p**2 * (p - x), 2.0 * m / (1.0 - p) ** 2 * (p - x))
    camber[0] = 0.0  # the camber line ends on the chord at the TE
    angle = np.arctan(slope)
    upper = np.column_stack([x - half * np.sin(angle), camber + half * np.cos(angle)])
    lower = np.column_stack([x + half * np.sin(angle), camber - half * np.cos(angle)])
    return Contour(_close_from_surfaces(upper, lower), True, f"naca{digits}")


def read_airfoil(
    path: str | os.PathLike[str], panels: int = 100, spacing: str = "trailing-edge"
) -> Contour:
    """A foil from a Selig or Lednicer coordinate file (``.dat``), repanelled, chord frame.

    Selig: a name line, then x y pairs from the TE over the upper surface to the LE and
    back along the lower one. Lednicer: a name line, a line with the point counts of the
    two surfaces, then each surface from LE to TE. The coordinates are scaled to a chord
    of 1 (LE at x = 0, TE at x = 1), each surface is interpolated linearly at the chord
    stations of ``spacing``, and an open trailing edge is closed by shearing each surface
    by ``x`` times its TE offset from the mean TE point (the swimmer needs a sharp TE).
    """
    file = Path(path)
    try:
        lines = file.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as error:
        raise ParameterError(f"foil file {file}: cannot be read ({error.strerror})") from None
    rows: list[tuple[float, float]] = []
    for number, line in enumerate(lines[1:], start=2):
        fields = line.replace(",", " ").split()
        if not fields:
            continue
        try:
            x, y = (float(v) for v in fields[:2])
        except ValueError:
            raise ParameterError(
                f"foil file {file}, line {number}: expected two numbers 'x y', got {line!r}"
            ) from None
        if len(fields) != 2 or not (math.isfinite(x) and math.isfinite(y)):
            raise ParameterError(
                f"foil file {file}, line {number}: expected two finite numbers, got {line!r}"
            )
        rows.append((x, y))
    if len(rows) < 6:
        raise ParameterError(f"foil file {file}: needs at least 6 points, got {len(rows)}")
    data = np.array(rows)
    first = data[0]
    if first[0] > 1.5 and first[1] > 1.5 and first[0] == int(first[0]):  # Lednicer counts
        count_upper, count_lower = int(first[0]), int(first[1])
        if count_upper + count_lower != len(data) - 1:
            raise ParameterError(
                f"foil file {file}: Lednicer counts {count_upper} + {count_lower} do not match "
                f"the {len(data) - 1} points that follow"
            )
        upper = data[1 : 1 + count_upper][::-1]  # TE -> LE
        lower = data[1 + count_upper :][::-1]
    else:
        lead = int(np.argmin(data[:, 0]))
        upper, lower = data[: lead + 1], data[lead:][::-1]  # both TE -> LE
    le_x = float(min(upper[:, 0].min(), lower[:, 0].min()))
    chord = float(max(upper[:, 0].max(), lower[:, 0].max())) - le_x
    if chord <= 0.0:
        raise ParameterError(f"foil file {file}: the points span no chord")
    stations = chord_stations(panels, spacing)
    surfaces = []
    for surface in (upper, lower):
        xs = (surface[::-1, 0] - le_x) / chord  # LE -> TE
        if np.any(np.diff(xs) <= 0.0):
            raise ParameterError(
                f"foil file {file}: x must increase from the LE to the TE along each surface"
            )
        xs[0], xs[-1] = 0.0, 1.0
        surfaces.append(np.interp(stations, xs, surface[::-1, 1] / chord))
    y_upper, y_lower = surfaces
    le_y = 0.5 * (y_upper[-1] + y_lower[-1])
    te_y = 0.5 * (y_upper[0] + y_lower[0])
    y_upper = y_upper - le_y - stations * (y_upper[0] - te_y)
    y_lower = y_lower - le_y - stations * (y_lower[0] - te_y)
    y_upper[-1] = y_lower[-1] = 0.0
    if np.any(y_upper[1:-1] <= y_lower[1:-1]):
        raise ParameterError(f"foil file {file}: the upper surface must lie above the lower one")
    nodes = _close_from_surfaces(
        np.column_stack([stations, y_upper]), np.column_stack([stations, y_lower])
    )
    return Contour(nodes, True, file.stem)


def ellipse(
    semi_axis_x: float = 0.5, semi_axis_y: float = 0.1, panels: int = 100, spacing: str = "uniform"
) -> Contour:
    """An ellipse centred on the origin, node 0 at (semi_axis_x, 0); no sharp trailing edge.

    ``spacing="uniform"`` spaces the nodes uniformly in the eccentric angle; ``"cosine"``
    places them at cosine-spaced stations along x on each half, as for a foil.
    """
    a = checks.positive("semi_axis_x", semi_axis_x)
    b = checks.positive("semi_axis_y", semi_axis_y)
    count = check_panels(panels)
    if spacing == "uniform":
        angle = np.linspace(0.0, 2.0 * math.pi, count + 1)
    else:
        stations = chord_stations(count, spacing)
        half = np.arccos(2.0 * stations - 1.0)
        angle = np.concatenate([half, 2.0 * math.pi - half[::-1][1:]])
    nodes = np.column_stack([a * np.cos(angle), b * np.sin(angle)])
    nodes[-1] = nodes[0]
    return Contour(nodes, False, "ellipse")


@dataclass(frozen=True)
class MappedFoil:
    """A foil given by a conformal map of a circle, with the exact data of its flow.

    Attributes:
        contour: the panelled foil in the chord frame.
        radius: circle radius in the circle plane (map units).
        center: circle centre (real) in the circle plane (map units).
        scale: chord length of the foil in map units (the contour is divided by it).
        trailing_edge_z: (complex) trailing edge in the map plane.
        leading_edge_z: (complex) leading edge in the map plane.
    """

    contour: Contour
    radius: float
    center: float
    scale: float
    trailing_edge_z: complex
    leading_edge_z: complex

    def exact_lift_coefficient(self, angle_of_attack: float) -> float:
        """CL = 8 pi R sin(alpha) / c of the Kutta flow (R circle radius, c chord)."""
        return 8.0 * math.pi * self.radius * math.sin(angle_of_attack) / self.scale


def _sample_on_stations(
    z_of_angle: np.ndarray, angle: np.ndarray, panels: int, spacing: str
) -> tuple[np.ndarray, np.ndarray]:
    """Circle angles whose images sit at the chord stations, upper and lower surface."""
    x = z_of_angle.real
    x_norm = (x - x.min()) / (x.max() - x.min())
    stations = chord_stations(panels, spacing)
    lead = int(np.argmin(x))
    upper_angle = np.interp(stations[::-1], x_norm[: lead + 1][::-1], angle[: lead + 1][::-1])
    lower_angle = np.interp(stations[::-1], x_norm[lead:], angle[lead:])
    return upper_angle[::-1], lower_angle[::-1]


def _panel_mapped(
    func: object, name: str, panels: int, spacing: str, radius: float, center: float
) -> MappedFoil:
    """Panel the image ``func(zeta)`` of the circle |zeta - center| = radius."""
    assert callable(func)
    near_edge = np.geomspace(1e-10, 0.2, _FINE_SAMPLES // 4)
    uniform = np.linspace(0.0, 2.0 * math.pi, _FINE_SAMPLES)
    fine = np.unique(np.concatenate([uniform, near_edge, 2.0 * math.pi - near_edge]))
    zeta = center + radius * np.exp(1j * fine)
    z_fine = func(zeta)
    te, le = complex(z_fine[0]), complex(z_fine[int(np.argmin(z_fine.real))])
    upper, lower = _sample_on_stations(z_fine, fine, panels, spacing)
    angles = np.concatenate([upper, lower[::-1][1:]])
    angles[0], angles[-1] = 0.0, 2.0 * math.pi
    z = func(center + radius * np.exp(1j * angles))
    scale = te.real - le.real
    nodes = np.column_stack([(z.real - le.real) / scale, (z.imag - le.imag) / scale])
    nodes[-1] = nodes[0]
    return MappedFoil(Contour(nodes, True, name), radius, center, scale, te, le)


def joukowski(
    a: float = 1.0, zeta_c: float = -0.1, panels: int = 200, spacing: str = "trailing-edge"
) -> MappedFoil:
    """The paper's Joukowski foil, eq. (2): z = zeta + zeta_c + a^2 / (zeta + zeta_c).

    The circle |zeta| = a - zeta_c passes through the TE pre-image zeta_t = a - zeta_c.

    Args:
        a: map parameter (> 0); the TE is at z = 2 a.
        zeta_c: real circle offset, in (-a, 0); more negative is thicker.
        panels, spacing: as for :func:`naca_symmetric`.
    """
    a_f = checks.positive("a", a)
    zc = checks.finite("zeta_c", zeta_c)
    if not -a_f < zc < 0.0:
        raise ParameterError(f"zeta_c must be in (-a, 0) = ({-a_f}, 0), got {zc!r}")
    radius = a_f - zc

    def image(zeta: np.ndarray) -> np.ndarray:
        w = zeta + zc
        return np.asarray(w + a_f**2 / w)

    return _panel_mapped(image, "joukowski", panels, spacing, radius, 0.0)


def karman_trefftz(
    lam: float = 1.0,
    offset: float = 0.1,
    trailing_edge_angle: float = 0.3,
    panels: int = 200,
    spacing: str = "trailing-edge",
) -> MappedFoil:
    """A symmetric Karman-Trefftz foil with a finite trailing-edge angle.

    Map z = n lam [(zeta + lam)^n + (zeta - lam)^n] / [(zeta + lam)^n - (zeta - lam)^n],
    n = 2 - tau / pi, circle centred at -offset with radius lam + offset.

    Args:
        lam: map parameter lambda (> 0).
        offset: m > 0, sets the thickness.
        trailing_edge_angle: tau [rad], in (0, pi/2).
        panels, spacing: as for :func:`naca_symmetric`.
    """
    lam_f = checks.positive("lam", lam)
    m = checks.positive("offset", offset)
    tau = checks.positive("trailing_edge_angle", trailing_edge_angle)
    if tau >= 0.5 * math.pi:
        raise ParameterError(f"trailing_edge_angle must be in (0, pi/2), got {tau!r}")
    n = 2.0 - tau / math.pi

    def image(zeta: np.ndarray) -> np.ndarray:
        ratio = ((zeta - lam_f) / (zeta + lam_f)) ** n
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.asarray(n * lam_f * (1.0 + ratio) / (1.0 - ratio))

    return _panel_mapped(image, "karman-trefftz", panels, spacing, lam_f + m, -m)


def joukowski_constraint_distance(a: float, zeta_c: float, modes: int = 256) -> float:
    """The constant b of the paper's eq. (4) for the Joukowski foil of eq. (2).

    b is the distance, from the map origin z = 0 towards the trailing edge, of the point
    whose lateral velocity the Kutta condition fixes: for a lateral velocity V2 and a
    rotation rate Omega about z = 0 the Kutta circulation is proportional to V2 + b Omega
    (plus the vortex term), which is eq. (4), ``v - b omega = u_v``, in a frame whose x
    axis points to the leading edge. Computed as b = w3'(zeta_t) / w2'(zeta_t) from the Kirchhoff
    potentials, found from their boundary stream functions (psi_2 = -x, psi_3 = -|z|^2/2)
    by a Fourier series on the circle. The paper writes b = -(1/2) dw3/dzeta in a
    normalisation where dw2/dzeta = -2 (docs/deviations.md). Units: those of ``a``.
    For a thin foil b tends to c/4 (the three-quarter-chord point of a flat plate).
    """
    a_f = checks.positive("a", a)
    zc = checks.finite("zeta_c", zeta_c)
    if not -a_f < zc <= 0.0:
        raise ParameterError(f"zeta_c must be in (-a, 0], got {zc!r}")
    radius = a_f - zc
    angle = 2.0 * math.pi * np.arange(modes) / modes
    zeta = radius * np.exp(1j * angle)
    z = zeta + zc + a_f**2 / (zeta + zc)
    derivatives = []
    for psi in (-z.real, -0.5 * np.abs(z) ** 2):
        coefficients = np.fft.fft(psi) / modes  # psi = sum_k d_k e^{i k angle}
        k = np.fft.fftfreq(modes, 1.0 / modes)
        negative = k < 0
        # w = 2 i sum_{k<0} d_k (zeta / R)^k  =>  w'(R) = 2 i sum_{k<0} k d_k / R
        derivatives.append(2j * np.sum(k[negative] * coefficients[negative]) / radius)
    return float((derivatives[1] / derivatives[0]).real)
