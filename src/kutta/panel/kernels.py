"""Compiled influence kernels of the panel method (numba, cached).

Symbols inside the kernels: a panel runs from node (x1, y1) to (x2, y2); in its local
frame a point sits at (X1, Y) from node 1 and (X2, Y) from node 2. A panel carrying a
constant source strength sigma and a constant counter-clockwise vortex strength gamma
induces (Katz & Plotkin, Low-Speed Aerodynamics, secs. 10.2.1-10.2.2, in kutta's signs)

    u_local = (sigma log(r1/r2) + gamma theta) / (2 pi)
    v_local = (gamma log(r1/r2) - sigma theta) / (2 pi),   theta = atan2(Y, X1) - atan2(Y, X2),

which on the panel's outer side (the side of the outward normal) tends to
``sigma/2`` along the normal and ``gamma/2`` along the tangent. Point vortices carry a
Krasny (algebraic) core of radius delta: u = Gamma (-dy, dx) / (2 pi (r^2 + delta^2)).

Positions and velocities are in one frame (whatever the caller uses) [BL], [BL/s].
"""

from __future__ import annotations

import math

import numba
import numpy as np

#: Terms of the far-field (multipole) expansion of the body's panels.
MULTIPOLE_TERMS = 16
#: A point farther than this many panel lengths from a panel's midpoint sees the panel
#: through two-point Gauss quadrature instead of the exact formula (relative error of the
#: panel's contribution below 1e-4 there).
GAUSS_DISTANCE = 3.0
_TWO_PI = 2.0 * math.pi
_GAUSS = 0.5 / math.sqrt(3.0)


@numba.njit(cache=True, fastmath=True)
def _panel_local(
    px: float, py: float, x1: float, y1: float, x2: float, y2: float, sigma: float, gamma: float
) -> tuple[float, float]:
    """Velocity (global frame) of one constant sigma / gamma panel at a point off it."""
    dx, dy = x2 - x1, y2 - y1
    length = math.sqrt(dx * dx + dy * dy)
    c, s = dx / length, dy / length
    rx, ry = px - x1, py - y1
    xl1 = rx * c + ry * s
    yl = -rx * s + ry * c
    xl2 = xl1 - length
    log_ratio = 0.5 * math.log((xl1 * xl1 + yl * yl) / (xl2 * xl2 + yl * yl))
    theta = math.atan2(yl, xl1) - math.atan2(yl, xl2)
    ul = (sigma * log_ratio + gamma * theta) / _TWO_PI
    vl = (gamma * log_ratio - sigma * theta) / _TWO_PI
    return ul * c - vl * s, ul * s + vl * c


@numba.njit(cache=True)
def panel_velocity(
    points: np.ndarray, start: np.ndarray, end: np.ndarray, sigma: float, gamma: float
) -> np.ndarray:
    """(P, 2) velocity at points (P, 2) of one panel start -> end, exact formula."""
    out = np.empty_like(points)
    for k in range(points.shape[0]):
        u, v = _panel_local(
            points[k, 0], points[k, 1], start[0], start[1], end[0], end[1], sigma, gamma
        )
        out[k, 0] = u
        out[k, 1] = v
    return out


@numba.njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _add_multipole(
    coefficients: np.ndarray,
    nodes: np.ndarray,
    sigma: np.ndarray,
    gamma: np.ndarray,
    first: int,
    last: int,
    z0: complex,
) -> None:
    """Add panels first..last - 1's multipole coefficients about z0 (exact panel integrals
    of (zeta - z0)^k) to ``coefficients`` (MULTIPOLE_TERMS,)."""
    for j in range(first, last):
        z1 = complex(nodes[j, 0], nodes[j, 1]) - z0
        z2 = complex(nodes[j + 1, 0], nodes[j + 1, 1]) - z0
        dz = z2 - z1
        rot = abs(dz) / dz  # e^{-i alpha}
        weight = complex(sigma[j], -gamma[j]) / _TWO_PI * rot
        p1, p2 = z1, z2
        for k in range(MULTIPOLE_TERMS):
            coefficients[k] += weight * (p2 - p1) / (k + 1)
            p1 *= z1
            p2 *= z2


@numba.njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _multipole_velocity(coefficients: np.ndarray, ex: float, ey: float) -> tuple[float, float]:
    """(u, v) of a multipole expansion at offset (ex, ey) from its centre."""
    inv = 1.0 / complex(ex, ey)
    power = inv
    conj_velocity = 0j
    for m in range(MULTIPOLE_TERMS):
        conj_velocity += coefficients[m] * power
        power *= inv
    return conj_velocity.real, -conj_velocity.imag


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def body_velocity(
    nodes: np.ndarray,
    sigma: np.ndarray,
    gamma: np.ndarray,
    points: np.ndarray,
    center: np.ndarray,
    far_radius: float,
    starts: np.ndarray,
    centres: np.ndarray,
    group_far: np.ndarray,
) -> np.ndarray:
    """(P, 2) velocity induced by the body's panels at points (P, 2) off the body.

    Panel j carries the constant source strength ``sigma[j]`` and the constant vortex
    strength ``gamma[j]`` (both (N,) [BL/s]).

    Points farther than ``far_radius`` from ``center`` use a multipole expansion of the
    whole body (MULTIPOLE_TERMS terms; exact panel integrals of (zeta - center)^k). A
    nearer point sees each group of panels (``starts``, ``centres``, ``group_far``: the
    :class:`~kutta.panel.potentials.PointGroups` of the nodes, group g the panels
    ``starts[g]:starts[g + 1]``) through the group's own multipole expansion when it is
    farther than the group's far radius from its centre, and otherwise panel by panel,
    each exact when close, by Gauss quadrature otherwise.
    """
    coefficients = np.zeros(MULTIPOLE_TERMS, dtype=np.complex128)
    _add_multipole(
        coefficients, nodes, sigma, gamma, 0, nodes.shape[0] - 1, complex(center[0], center[1])
    )
    groups = centres.shape[0]
    group_coefficients = np.zeros((groups, MULTIPOLE_TERMS), dtype=np.complex128)
    for g in range(groups):
        z0 = complex(centres[g, 0], centres[g, 1])
        _add_multipole(group_coefficients[g], nodes, sigma, gamma, starts[g], starts[g + 1], z0)
    out = np.empty_like(points)
    far2 = far_radius * far_radius
    for k in range(points.shape[0]):
        px, py = points[k, 0], points[k, 1]
        ex, ey = px - center[0], py - center[1]
        if ex * ex + ey * ey > far2:
            out[k, 0], out[k, 1] = _multipole_velocity(coefficients, ex, ey)
            continue
        u = 0.0
        v = 0.0
        for g in range(groups):
            gx, gy = px - centres[g, 0], py - centres[g, 1]
            if gx * gx + gy * gy > group_far[g] * group_far[g]:
                du, dv = _multipole_velocity(group_coefficients[g], gx, gy)
                u += du
                v += dv
                continue
            for j in range(starts[g], starts[g + 1]):
                x1, y1, x2, y2 = nodes[j, 0], nodes[j, 1], nodes[j + 1, 0], nodes[j + 1, 1]
                mx, my = 0.5 * (x1 + x2), 0.5 * (y1 + y2)
                dx, dy = x2 - x1, y2 - y1
                len2 = dx * dx + dy * dy
                rx, ry = px - mx, py - my
                if rx * rx + ry * ry < GAUSS_DISTANCE * GAUSS_DISTANCE * len2:
                    du, dv = _panel_local(px, py, x1, y1, x2, y2, sigma[j], gamma[j])
                    u += du
                    v += dv
                    continue
                half = 0.5 * math.sqrt(len2)
                for q in (-_GAUSS, _GAUSS):
                    qx, qy = rx - q * dx, ry - q * dy
                    inv_r2 = half / (_TWO_PI * (qx * qx + qy * qy))
                    u += (sigma[j] * qx - gamma[j] * qy) * inv_r2
                    v += (sigma[j] * qy + gamma[j] * qx) * inv_r2
        out[k, 0] = u
        out[k, 1] = v
    return out


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def _cored_sum(
    x: np.ndarray, y: np.ndarray, scaled: np.ndarray, core_squared: float, px: float, py: float
) -> tuple[float, float]:
    """Velocity at (px, py) of cored vortices at (x, y) with circulations 2 pi scaled."""
    u = 0.0
    v = 0.0
    for m in range(x.shape[0]):
        dx = px - x[m]
        dy = py - y[m]
        factor = scaled[m] / (dx * dx + dy * dy + core_squared)
        u -= factor * dy
        v += factor * dx
    return u, v


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def vortex_velocity(
    positions: np.ndarray, circulations: np.ndarray, core_squared: float, points: np.ndarray
) -> np.ndarray:
    """(P, 2) velocity at points (P, 2) of M cored point vortices (M, 2), circulations (M,)."""
    x = np.ascontiguousarray(positions[:, 0])
    y = np.ascontiguousarray(positions[:, 1])
    scaled = circulations / _TWO_PI
    out = np.empty_like(points)
    for k in range(points.shape[0]):
        out[k, 0], out[k, 1] = _cored_sum(x, y, scaled, core_squared, points[k, 0], points[k, 1])
    return out


#: Vortices per block of the pair-once self-induction sum (a block and its partners stay in
#: the L1 cache).
_SELF_BLOCK = 64


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def _mutual_velocity(
    xa: np.ndarray,
    ya: np.ndarray,
    ga: np.ndarray,
    ua: np.ndarray,
    va: np.ndarray,
    xb: np.ndarray,
    yb: np.ndarray,
    gb: np.ndarray,
    ub: np.ndarray,
    vb: np.ndarray,
    core_squared: float,
) -> None:
    """Add to (ua, va) and (ub, vb) the cored velocities that two disjoint vortex sets a and
    b (positions [BL], g = Gamma / 2 pi) induce on each other, each pair visited once (the
    two sets are separate arrays, so the inner loop vectorises)."""
    for i in range(xa.shape[0]):
        px, py, gi = xa[i], ya[i], ga[i]
        uu = 0.0
        vv = 0.0
        for j in range(xb.shape[0]):
            dx = px - xb[j]
            dy = py - yb[j]
            factor = 1.0 / (dx * dx + dy * dy + core_squared)
            fx, fy = factor * dx, factor * dy
            uu -= gb[j] * fy
            vv += gb[j] * fx
            ub[j] += gi * fy
            vb[j] -= gi * fx
        ua[i] += uu
        va[i] += vv


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def vortex_self_velocity(
    positions: np.ndarray, circulations: np.ndarray, core_squared: float
) -> np.ndarray:
    """(M, 2) velocity of each of M cored point vortices induced by all of them.

    Block by block: a block on itself by the full sum (a vortex's own term vanishes: zero
    separation, finite core), then the block and every later vortex on each other, each pair
    once with both reactions, which halves the work of the full M x M sum and keeps the
    total impulse sum Gamma_i u_i at round-off.
    """
    m = positions.shape[0]
    x = np.ascontiguousarray(positions[:, 0])
    y = np.ascontiguousarray(positions[:, 1])
    g = circulations / _TWO_PI
    u = np.zeros(m)
    v = np.zeros(m)
    for start in range(0, m, _SELF_BLOCK):
        end = min(start + _SELF_BLOCK, m)
        xs, ys, gs = x[start:end], y[start:end], g[start:end]
        for i in range(start, end):
            uu, vv = _cored_sum(xs, ys, gs, core_squared, x[i], y[i])
            u[i] += uu
            v[i] += vv
        if end < m:
            _mutual_velocity(
                xs,
                ys,
                gs,
                u[start:end],
                v[start:end],
                x[end:],
                y[end:],
                g[end:],
                u[end:],
                v[end:],
                core_squared,
            )
    out = np.empty((m, 2))
    out[:, 0] = u
    out[:, 1] = v
    return out


@numba.njit(cache=True)
def guard_points(
    nodes: np.ndarray,
    points: np.ndarray,
    min_distance: float,
    exclusion_center: np.ndarray,
    exclusion_radius: float,
) -> int:
    """Push points (P, 2) that are inside the contour, or nearer than ``min_distance`` to it,
    out along the nearest panel's outward normal to ``min_distance`` from the surface.

    Points outside the body but within ``exclusion_radius`` of ``exclusion_center`` (the
    trailing edge, where vortices are shed) are left alone. Modifies ``points`` in place;
    returns the number of points moved.
    """
    n = nodes.shape[0] - 1
    xmin, xmax = nodes[:, 0].min() - min_distance, nodes[:, 0].max() + min_distance
    ymin, ymax = nodes[:, 1].min() - min_distance, nodes[:, 1].max() + min_distance
    moved = 0
    for k in range(points.shape[0]):
        px, py = points[k, 0], points[k, 1]
        if px < xmin or px > xmax or py < ymin or py > ymax:
            continue
        inside = False
        best = 1e300
        bx, by, bnx, bny = 0.0, 0.0, 0.0, 0.0
        for j in range(n):
            x1, y1, x2, y2 = nodes[j, 0], nodes[j, 1], nodes[j + 1, 0], nodes[j + 1, 1]
            if (y1 > py) != (y2 > py) and px < x1 + (py - y1) * (x2 - x1) / (y2 - y1):
                inside = not inside
            dx, dy = x2 - x1, y2 - y1
            len2 = dx * dx + dy * dy
            s = min(1.0, max(0.0, ((px - x1) * dx + (py - y1) * dy) / len2))
            cx, cy = x1 + s * dx, y1 + s * dy
            d2 = (px - cx) ** 2 + (py - cy) ** 2
            if d2 < best:
                best = d2
                length = math.sqrt(len2)
                bx, by, bnx, bny = cx, cy, dy / length, -dx / length
        if not inside:
            if best >= min_distance * min_distance:
                continue
            ex, ey = px - exclusion_center[0], py - exclusion_center[1]
            if ex * ex + ey * ey < exclusion_radius * exclusion_radius:
                continue
        points[k, 0] = bx + min_distance * bnx
        points[k, 1] = by + min_distance * bny
        moved += 1
    return moved
