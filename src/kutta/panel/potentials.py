"""Exact potential influences of constant-strength panels, and the surface derivative.

The body's perturbation potential is found from Green's third identity
(docs/panel-method.md, "Formulation"); its kernels are the potentials of unit source and
unit doublet panels. Symbols: a panel runs from node 1 to node 2 (length l); a point sits
at (X1, Y) in the panel's frame seen from node 1 (X along the panel, Y to its left, i.e.
on the side opposite to the outward normal), X2 = X1 - l, r1, r2 its distances from the
nodes, theta_k = atan2(Y, X_k). With G = log(r) / (2 pi):

    source:  S = int_panel G ds = [X1 log r1 - X2 log r2 - l + Y (theta2 - theta1)] / (2 pi)
    doublet: D = int_panel dG/dn_Q ds = (theta2 - theta1) / (2 pi)
    ramp:    R = int_panel (s / l) dG/dn_Q ds = [Y log(r2 / r1) + X1 (theta2 - theta1)] / (2 pi l)
    square:  Q = int_panel (s / l)^2 dG/dn_Q ds
               = [Y l - Y^2 (theta2 - theta1) + 2 X1 Y log(r2 / r1) + X1^2 (theta2 - theta1)]
                 / (2 pi l^2)

D jumps by -1 across the panel from its left (inner) side to its outer side and is 0 in
the principal value on the panel itself. A semi-infinite doublet line from node 1 along
the panel's direction has D = (sign(Y) pi - theta1) / (2 pi): it is cut along the line
only, so it is continuous on a body that the line leaves behind.
"""

from __future__ import annotations

import itertools
import math
from typing import NamedTuple

import numba
import numpy as np

_TWO_PI = 2.0 * math.pi


@numba.njit(cache=True, fastmath=True)
def _local(
    px: float, py: float, x1: float, y1: float, x2: float, y2: float
) -> tuple[float, float, float]:
    """(X1, Y, l): the point (px, py) in the frame of the panel (x1, y1) -> (x2, y2)."""
    dx, dy = x2 - x1, y2 - y1
    length = math.sqrt(dx * dx + dy * dy)
    c, s = dx / length, dy / length
    rx, ry = px - x1, py - y1
    return rx * c + ry * s, -rx * s + ry * c, length


@numba.njit(cache=True)
def _seen_from(
    px: float, py: float, nodes: np.ndarray, j: int
) -> tuple[float, float, float, float, float, float]:
    """(X1, Y, l, r1, r2, theta2 - theta1): the point (px, py) seen from panel j of
    ``nodes`` (the module's symbols)."""
    x1, yl, length = _local(px, py, nodes[j, 0], nodes[j, 1], nodes[j + 1, 0], nodes[j + 1, 1])
    x2 = x1 - length
    r1 = math.sqrt(x1 * x1 + yl * yl)
    r2 = math.sqrt(x2 * x2 + yl * yl)
    return x1, yl, length, r1, r2, math.atan2(yl, x2) - math.atan2(yl, x1)


@numba.njit(cache=True)
def potential_matrices(nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Potential at each control point (panel midpoint) of unit panels of the body.

    Args:
        nodes: (N + 1, 2) float64 closed counter-clockwise contour [BL].

    Returns:
        ``(source, doublet)``: (N, N) S_ij and D_ij, the potential at control point i of a
        unit source / unit doublet strength on panel j (D_ii = 0, the principal value).
    """
    n = nodes.shape[0] - 1
    source = np.empty((n, n))
    doublet = np.empty((n, n))
    for i in range(n):
        px = 0.5 * (nodes[i, 0] + nodes[i + 1, 0])
        py = 0.5 * (nodes[i, 1] + nodes[i + 1, 1])
        for j in range(n):
            x1, yl, length, r1, r2, angle = _seen_from(px, py, nodes, j)
            if i == j:
                source[i, j] = length * (math.log(0.5 * length) - 1.0) / _TWO_PI
                doublet[i, j] = 0.0
                continue
            x2 = x1 - length
            source[i, j] = (x1 * math.log(r1) - x2 * math.log(r2) - length + yl * angle) / _TWO_PI
            doublet[i, j] = angle / _TWO_PI
    return source, doublet


@numba.njit(cache=True)
def doublet_moments(nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and second moments of unit doublet panels of the body at its control points.

    Args:
        nodes: (N + 1, 2) float64 closed counter-clockwise contour [BL].

    Returns:
        ``(ramp, square)``: (N, N) R_ij and Q_ij (the module's formulas), the potential at
        control point i of the doublet strengths s / l and (s / l)^2 on panel j, s from the
        panel's first node; 0 on the panel itself (principal value).
    """
    n = nodes.shape[0] - 1
    ramp = np.zeros((n, n))
    square = np.zeros((n, n))
    for i in range(n):
        px = 0.5 * (nodes[i, 0] + nodes[i + 1, 0])
        py = 0.5 * (nodes[i, 1] + nodes[i + 1, 1])
        for j in range(n):
            if i == j:
                continue
            x1, yl, length, r1, r2, angle = _seen_from(px, py, nodes, j)
            log_ratio = math.log(r2 / r1)
            ramp[i, j] = (yl * log_ratio + x1 * angle) / (_TWO_PI * length)
            square[i, j] = (
                yl * length - yl * yl * angle + 2.0 * x1 * yl * log_ratio + x1 * x1 * angle
            ) / (_TWO_PI * length * length)
    return ramp, square


def quadratic_doublet(nodes: np.ndarray, doublet: np.ndarray) -> np.ndarray:
    """The doublet influence of the midpoint potentials when phi is quadratic on each panel.

    On panel j, phi(xi) = phi_j + a_j xi + b_j xi^2 with xi = s / l - 1/2 in [-1/2, 1/2]:
    the parabola through the midpoint values of panels j - 1, j and j + 1 (j and its two
    neighbours on its own side on the two trailing-edge panels, never across the TE, where
    the potential jumps), in arc length. Its doublet integral at control point i is then
    phi_j D_ij + a_j (R_ij - D_ij / 2) + b_j (Q_ij - R_ij + D_ij / 4).

    Args:
        nodes: (N + 1, 2) float64 closed counter-clockwise contour [BL].
        doublet: (N, N) D_ij of :func:`potential_matrices` for these nodes.

    Returns:
        (N, N) the matrix D' with sum_j D'_ij phi_j the doublet integral at control point i.
    """
    lengths = np.hypot(*np.diff(nodes, axis=0).T)
    n = lengths.shape[0]
    s = np.cumsum(lengths) - 0.5 * lengths
    columns, weights = derivative_stencil(lengths)  # the same parabolas, never across the TE
    slope = np.zeros((n, n))  # a = slope @ phi
    curvature = np.zeros((n, n))  # b = curvature @ phi
    for j in range(n):
        slope[j, columns[j]] = lengths[j] * weights[j]
        curvature[j, columns[j]] = (
            0.5 * lengths[j] ** 2 * _lagrange_second_derivative(s[columns[j]])
        )
    ramp, square = doublet_moments(nodes)
    return np.asarray(
        doublet + (ramp - 0.5 * doublet) @ slope + (square - ramp + 0.25 * doublet) @ curvature
    )


@numba.njit(cache=True)
def ray_potentials(
    points: np.ndarray, start: np.ndarray, direction: np.ndarray, length: float
) -> tuple[np.ndarray, np.ndarray]:
    """Potentials at points (P, 2) of the doublet sheet on the ray start + s direction.

    The sheet's strength is mu(s) = mu_0 (1 - s / l) + mu_l s / l on [0, l] and mu_l
    beyond (the shed vortex sheet of one step followed by the cut of the older wake).

    Returns:
        ``(head, rest)``: (P,) potentials per unit mu_0 and per unit mu_l.
    """
    count = points.shape[0]
    head = np.empty(count)
    rest = np.empty(count)
    ex, ey = start[0] + length * direction[0], start[1] + length * direction[1]
    for k in range(count):
        x1, yl, _ = _local(points[k, 0], points[k, 1], start[0], start[1], ex, ey)
        x2 = x1 - length
        r1 = math.sqrt(x1 * x1 + yl * yl)
        r2 = math.sqrt(x2 * x2 + yl * yl)
        theta1, theta2 = math.atan2(yl, x1), math.atan2(yl, x2)
        segment = (theta2 - theta1) / _TWO_PI
        ramp = (yl * math.log(r2 / r1) + x1 * (theta2 - theta1)) / (_TWO_PI * length)
        tail = (math.copysign(math.pi, yl) - theta2) / _TWO_PI
        head[k] = segment - ramp
        rest[k] = ramp + tail
    return head, rest


def derivative_stencil(lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Second-order derivative along the surface at the control points, not across the TE.

    Args:
        lengths: (N,) panel lengths [BL], in contour order (panel 0 and N - 1 meet at the
            trailing edge, where the potential jumps).

    Returns:
        ``(columns, weights)``: (N, 3) int64 and float64; d f / ds at control point i is
        ``sum_k weights[i, k] f[columns[i, k]]`` (three-point Lagrange differences of the
        midpoint values, central inside, one-sided on the two trailing-edge panels).
    """
    n = lengths.shape[0]
    s = np.cumsum(lengths) - 0.5 * lengths
    columns = np.empty((n, 3), dtype=np.int64)
    weights = np.empty((n, 3))
    for i in range(n):
        centre = min(max(i, 1), n - 2)
        index = np.array([centre - 1, centre, centre + 1])
        columns[i] = index
        weights[i] = _lagrange_derivative(s[index], s[i])
    return columns, weights


def _lagrange_derivative(nodes: np.ndarray, at: float) -> np.ndarray:
    """(3,) weights of the derivative at ``at`` of the parabola through three nodes."""
    a, b, c = nodes
    return np.array(
        [
            ((at - b) + (at - c)) / ((a - b) * (a - c)),
            ((at - a) + (at - c)) / ((b - a) * (b - c)),
            ((at - a) + (at - b)) / ((c - a) * (c - b)),
        ]
    )


def _lagrange_second_derivative(nodes: np.ndarray) -> np.ndarray:
    """(3,) weights of the second derivative of the parabola through three nodes."""
    a, b, c = nodes
    return np.array(
        [2.0 / ((a - b) * (a - c)), 2.0 / ((b - a) * (b - c)), 2.0 / ((c - a) * (c - b))]
    )


def surface_derivative(values: np.ndarray, columns: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """(..., N) d values / ds at the control points, from (..., N) midpoint values."""
    return np.asarray(np.einsum("...ik,ik->...i", values[..., columns], weights))


#: Terms of the local (Taylor) expansion of far wake vortices about the body's centroid:
#: with the far radius at 2.5 body radii the truncation error is below 0.4^20 ~ 1e-8.
LOCAL_TERMS = 20
#: Consecutive control points per group of :func:`point_groups` (about 0.08 BL of surface
#: at 200 panels on a foil of unit chord).
GROUP_POINTS = 16


class PointGroups(NamedTuple):
    """Runs of consecutive points along a contour, for the group expansions of
    :func:`wake_field`: (G + 1,) int64 ``starts`` (group g is ``starts[g]:starts[g + 1]``),
    (G, 2) ``centres`` (the mean of each group's points) and (G,) ``far_radii`` (beyond
    which a vortex is expanded about the group's centre: ``far_field`` times the group's
    radius about its centre)."""

    starts: np.ndarray
    centres: np.ndarray
    far_radii: np.ndarray


def point_groups(points: np.ndarray, far_field: float, size: int = GROUP_POINTS) -> PointGroups:
    """:class:`PointGroups` of ``points`` (P, 2) in runs of ``size`` (the last may be
    shorter); ``far_field`` as :attr:`kutta.panel.solver.SolverOptions.far_field`."""
    count = points.shape[0]
    starts = np.append(np.arange(0, count, size), count).astype(np.int64)
    centres = np.array([points[a:b].mean(axis=0) for a, b in itertools.pairwise(starts)])
    radii = np.array(
        [
            np.max(np.hypot(*(points[a:b] - c).T))
            for (a, b), c in zip(itertools.pairwise(starts), centres, strict=True)
        ]
    )
    return PointGroups(starts, np.ascontiguousarray(centres), far_field * radii)


def panel_groups(nodes: np.ndarray, far_field: float, size: int = GROUP_POINTS) -> PointGroups:
    """:class:`PointGroups` of the panels between ``nodes`` (N + 1, 2), in runs of ``size``
    panels: group g is panels ``starts[g]:starts[g + 1]``, its centre the mean of their
    nodes and its radius the largest distance of those nodes from it (a panel lies in the
    hull of its nodes)."""
    count = nodes.shape[0] - 1
    starts = np.append(np.arange(0, count, size), count).astype(np.int64)
    runs = [nodes[a : b + 1] for a, b in itertools.pairwise(starts)]
    centres = np.array([run.mean(axis=0) for run in runs])
    radii = np.array([np.max(np.hypot(*(run - c).T)) for run, c in zip(runs, centres, strict=True)])
    return PointGroups(starts, np.ascontiguousarray(centres), far_field * radii)


@numba.njit(cache=True, fastmath=True)
def wake_field(
    positions: np.ndarray,
    circulations: np.ndarray,
    points: np.ndarray,
    center: np.ndarray,
    far_radius: float,
    starts: np.ndarray,
    centres: np.ndarray,
    group_far: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Velocity (P, 2) and potential (P,) at points (P, 2) of point vortices (M, 2), no core.

    Vortex k contributes the potential Gamma_k theta_k / (2 pi), theta_k the angle of the
    point seen from the vortex, measured from the direction towards ``center`` (the body's
    centroid) and cut on the far side, so continuous on a convex body the vortex lies
    outside of. Each vortex's potential is so defined up to a constant, which no force
    depends on. Vortices farther than ``far_radius`` from ``center`` are summed through a
    local expansion of their complex potential about ``center`` (LOCAL_TERMS terms). A
    nearer vortex is, for each group of points (``starts``, ``centres``, ``group_far``:
    :class:`PointGroups`), expanded about the group's centre when farther from it than
    the group's far radius, plus the angle of that centre seen from the vortex, measured
    from the direction towards ``center`` (the same theta_k, to the expansion's
    truncation, below 0.4^20 as the global one's); when that angle exceeds pi / 2 (a vortex
    nearly between the two centres, where the angles' sum could leave (-pi, pi)) or the
    vortex is nearer, the group's points sum it directly.
    """
    count = points.shape[0]
    velocity = np.zeros((count, 2))
    potential = np.zeros(count)
    coefficients = np.zeros(LOCAL_TERMS, dtype=np.complex128)
    groups = centres.shape[0]
    group_coefficients = np.zeros((groups, LOCAL_TERMS), dtype=np.complex128)
    group_offsets = np.zeros(groups)
    expanded = np.zeros(groups, dtype=np.bool_)
    far2 = far_radius * far_radius
    for k in range(positions.shape[0]):
        rx, ry = center[0] - positions[k, 0], center[1] - positions[k, 1]
        scaled = circulations[k] / _TWO_PI
        if rx * rx + ry * ry > far2:
            inverse = 1.0 / complex(-rx, -ry)
            power = inverse
            for term in range(LOCAL_TERMS):
                coefficients[term] += 1j * scaled * power / (term + 1)
                power *= inverse
            continue
        norm = math.sqrt(rx * rx + ry * ry)
        rx, ry = rx / norm, ry / norm
        for g in range(groups):
            gx, gy = centres[g, 0] - positions[k, 0], centres[g, 1] - positions[k, 1]
            if gx * gx + gy * gy > group_far[g] * group_far[g]:
                offset = math.atan2(rx * gy - ry * gx, rx * gx + ry * gy)
                if abs(offset) <= 0.5 * math.pi:
                    group_offsets[g] += scaled * offset
                    inverse = 1.0 / complex(-gx, -gy)
                    power = inverse
                    for term in range(LOCAL_TERMS):
                        group_coefficients[g, term] += 1j * scaled * power / (term + 1)
                        power *= inverse
                    expanded[g] = True
                    continue
            for i in range(starts[g], starts[g + 1]):
                dx, dy = points[i, 0] - positions[k, 0], points[i, 1] - positions[k, 1]
                potential[i] += scaled * math.atan2(rx * dy - ry * dx, rx * dx + ry * dy)
                factor = scaled / (dx * dx + dy * dy)
                velocity[i, 0] -= factor * dy
                velocity[i, 1] += factor * dx
    for g in range(groups):
        if not expanded[g]:
            continue
        for i in range(starts[g], starts[g + 1]):
            value, slope = _local_series(
                group_coefficients[g], points[i, 0] - centres[g, 0], points[i, 1] - centres[g, 1]
            )
            potential[i] += value.real + group_offsets[g]
            velocity[i, 0] += slope.real
            velocity[i, 1] -= slope.imag
    for i in range(count):
        value, slope = _local_series(
            coefficients, points[i, 0] - center[0], points[i, 1] - center[1]
        )
        potential[i] += value.real
        velocity[i, 0] += slope.real
        velocity[i, 1] -= slope.imag
    return velocity, potential


@numba.njit(cache=True, fastmath=True, inline="always")
def _local_series(coefficients: np.ndarray, x: float, y: float) -> tuple[complex, complex]:
    """sum_n c_n zeta^(n + 1) and its derivative at zeta = x + i y."""
    zeta = complex(x, y)
    value = 0j
    slope = 0j
    power = 1.0 + 0j
    for term in range(LOCAL_TERMS):
        slope += (term + 1) * coefficients[term] * power
        power *= zeta
        value += coefficients[term] * power
    return value, slope
