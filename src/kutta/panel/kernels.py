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

#: Where the Kutta condition hands over from equal TE speeds to the paper's equal TE
#: pressures: the ratio of the pressure condition's grip on the flow around the TE to its
#: dphi/dt term, |a0 b0 - aN bN| / (rate |Q0 - QN|) (kernels._kutta_root). Below the first
#: value the equal-speed condition holds, above the second the equal-pressure one, blended
#: smoothly in between. Measured: about 0.03 in the first steps from rest, 5-50 once the
#: swimmer moves (so the paper's condition holds there exactly).
KUTTA_BLEND = (0.5, 2.0)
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


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def matrix_columns(matrix: np.ndarray, columns: np.ndarray) -> np.ndarray:
    """(N, K) product matrix (N, N) @ columns (N, K), single-threaded (no BLAS threads)."""
    n, k = matrix.shape[0], columns.shape[1]
    transposed = np.ascontiguousarray(columns.T)
    out = np.empty((n, k))
    for i in range(n):
        for c in range(k):
            total = 0.0
            for j in range(matrix.shape[1]):
                total += matrix[i, j] * transposed[c, j]
            out[i, c] = total
    return out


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


@numba.njit(cache=True, fastmath=True, error_model="numpy")
def body_velocity(
    nodes: np.ndarray,
    sigma: np.ndarray,
    gamma: np.ndarray,
    points: np.ndarray,
    center: np.ndarray,
    far_radius: float,
) -> np.ndarray:
    """(P, 2) velocity induced by the body's panels at points (P, 2) off the body.

    Panel j carries the constant source strength ``sigma[j]`` and the constant vortex
    strength ``gamma[j]`` (both (N,) [BL/s]).

    Points farther than ``far_radius`` from ``center`` use a multipole expansion of the
    whole body (MULTIPOLE_TERMS terms; exact panel integrals of (zeta - center)^k);
    nearer points sum the panels, each exact when close, by Gauss quadrature otherwise.
    """
    n = nodes.shape[0] - 1
    z0 = complex(center[0], center[1])
    coefficients = np.zeros(MULTIPOLE_TERMS, dtype=np.complex128)
    for j in range(n):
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
    out = np.empty_like(points)
    far2 = far_radius * far_radius
    for k in range(points.shape[0]):
        px, py = points[k, 0], points[k, 1]
        ex, ey = px - center[0], py - center[1]
        if ex * ex + ey * ey > far2:
            inv = 1.0 / complex(ex, ey)
            power = inv
            conj_velocity = 0j
            for m in range(MULTIPOLE_TERMS):
                conj_velocity += coefficients[m] * power
                power *= inv
            out[k, 0] = conj_velocity.real
            out[k, 1] = -conj_velocity.imag
            continue
        u = 0.0
        v = 0.0
        for j in range(n):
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
            for g in (-_GAUSS, _GAUSS):
                qx, qy = rx - g * dx, ry - g * dy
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


@numba.njit(cache=True)
def _kutta_root(edge: np.ndarray, rate: float, mode: int) -> tuple[float, bool]:
    """Bound circulation from the Kutta condition at the TE panels 0 and N - 1.

    ``edge`` (2, 6) holds, for panel 0 and panel N - 1, (a, b, q, p, h, r): on those panels
    w = a + Gamma b, phi = p + Gamma q, the time derivative of phi is ``rate * phi - h``
    (BDF2 or backward Euler, ``h`` the history part) and r = |v_b - U|^2. Mode 1 solves
    p_0 = p_N (a quadratic in Gamma), mode 2 w_0 + w_N = 0.
    """
    a0, b0, q0 = edge[0, 0], edge[0, 1], edge[0, 2]
    an, bn, qn = edge[1, 0], edge[1, 1], edge[1, 2]
    linear = -(a0 + an) / (b0 + bn)
    if mode == 2:
        return linear, False
    pressure, fallback = _pressure_root(edge, rate)
    if fallback:
        return linear, True
    # The equal-pressure condition controls the flow around the TE (w_0 = w_N, the mode of
    # b) only through a0 b0 - an bn: near rest (the start) that vanishes beside the
    # dphi/dt term, and equal pressures no longer mean a smooth flow off the TE. There the
    # equal-speed condition, the pressure condition's small-speed limit, takes over.
    ratio = abs(a0 * b0 - an * bn) / max(rate * abs(q0 - qn), 1e-300)
    weight = _smoothstep((ratio - KUTTA_BLEND[0]) / (KUTTA_BLEND[1] - KUTTA_BLEND[0]))
    if weight >= 1.0:
        return pressure, False
    return weight * pressure + (1.0 - weight) * linear, True


@numba.njit(cache=True)
def _smoothstep(x: float) -> float:
    """0 below 0, 1 above 1, 3 x^2 - 2 x^3 between (continuous slope)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * (3.0 - 2.0 * x)


@numba.njit(cache=True)
def _pressure_root(edge: np.ndarray, rate: float) -> tuple[float, bool]:
    """The root of p_0 = p_N (symbols: _kutta_root); True when it has no real root."""
    a0, b0, q0, p0, h0, r0 = edge[0]
    an, bn, qn, pn, hn, rn = edge[1]
    c2 = 0.5 * (b0 * b0 - bn * bn)
    c1 = rate * (q0 - qn) + a0 * b0 - an * bn
    c0 = rate * (p0 - pn) - (h0 - hn) + 0.5 * (a0 * a0 - an * an) - 0.5 * (r0 - rn)
    if abs(c2) <= 1e-14 * max(abs(c1), 1e-300):
        return -c0 / c1, False
    disc = c1 * c1 - 4.0 * c2 * c0
    if disc < 0.0:
        return 0.0, True
    q = -0.5 * (c1 + math.copysign(math.sqrt(disc), c1))
    if q == 0.0:
        return -c1 / (2.0 * c2), False
    first, second = q / c2, c0 / q
    # the physical root lets the flow leave the TE smoothly: w_1 + w_N near 0
    if abs(a0 + an + first * (b0 + bn)) <= abs(a0 + an + second * (b0 + bn)):
        return first, False
    return second, False


@numba.njit(cache=True, fastmath=True)
def evaluate_step(
    velocity: np.ndarray,
    relative_basis: np.ndarray,
    flow0: np.ndarray,
    flow1: np.ndarray,
    potential_basis: np.ndarray,
    potential0: np.ndarray,
    potential1: np.ndarray,
    history: np.ndarray,
    rate: float,
    midpoints: np.ndarray,
    stream: np.ndarray,
    density: float,
    weights_force: np.ndarray,
    weights_moment: np.ndarray,
    mode: int,
) -> tuple[float, bool, np.ndarray, np.ndarray, np.ndarray, float, float, float]:
    """Kutta condition, tangential velocity w, potential phi, pressure and loads of a step.

    w = V . relative_basis + flow0 + Gamma flow1 and phi = V . potential_basis +
    potential0 + Gamma potential1 are affine in the body velocity V = (u, v, omega) and in
    the bound circulation Gamma; dphi/dt = rate * phi - history (BDF2: rate = c0 / dt);
    the pressure is -rho [dphi/dt + (w^2 - |v_b - U|^2) / 2].
    ``mode``: 0 no Kutta condition (Gamma = 0), 1 equal TE pressures, 2 equal TE speeds.
    Returns (Gamma, fallback, w, phi, pressure, F_x, F_y, moment).
    """
    n = flow0.shape[0]
    a = np.empty(n)
    p = np.empty(n)
    r = np.empty(n)
    u, v, om = velocity[0], velocity[1], velocity[2]
    for i in range(n):
        a[i] = u * relative_basis[0, i] + v * relative_basis[1, i] + om * relative_basis[2, i]
        a[i] += flow0[i]
        p[i] = u * potential_basis[0, i] + v * potential_basis[1, i]
        p[i] += om * potential_basis[2, i] + potential0[i]
        rx = u - om * midpoints[i, 1] - stream[0]
        ry = v + om * midpoints[i, 0] - stream[1]
        r[i] = rx * rx + ry * ry
    circulation, fallback = 0.0, False
    if mode != 0:
        edge = np.empty((2, 6))
        for row, index in enumerate((0, n - 1)):
            edge[row, 0], edge[row, 1] = a[index], flow1[index]
            edge[row, 2], edge[row, 3] = potential1[index], p[index]
            edge[row, 4], edge[row, 5] = history[index], r[index]
        circulation, fallback = _kutta_root(edge, rate, mode)
    w = np.empty(n)
    phi = np.empty(n)
    pressure = np.empty(n)
    fx, fy, moment = 0.0, 0.0, 0.0
    for i in range(n):
        w[i] = a[i] + circulation * flow1[i]
        phi[i] = p[i] + circulation * potential1[i]
        pressure[i] = -density * ((rate * phi[i] - history[i]) + 0.5 * (w[i] * w[i] - r[i]))
        fx += pressure[i] * weights_force[i, 0]
        fy += pressure[i] * weights_force[i, 1]
        moment += pressure[i] * weights_moment[i]
    return circulation, fallback, w, phi, pressure, fx, fy, moment


@numba.njit(cache=True)
def inverse(matrix: np.ndarray) -> np.ndarray:
    """(N, N) inverse of a square matrix by Gauss-Jordan elimination with partial pivoting.

    Single-threaded and in a fixed order, so the result does not depend on how many BLAS
    threads a process runs (a threaded LAPACK solve rounded differently in a pool worker
    than in the main process at 200 panels). Raises ZeroDivisionError if singular.
    """
    n = matrix.shape[0]
    work = matrix.copy()
    out = np.eye(n)
    for col in range(n):
        pivot = col
        for row in range(col + 1, n):
            if abs(work[row, col]) > abs(work[pivot, col]):
                pivot = row
        if work[pivot, col] == 0.0:
            raise ZeroDivisionError("singular matrix")
        if pivot != col:
            for k in range(n):
                work[col, k], work[pivot, k] = work[pivot, k], work[col, k]
                out[col, k], out[pivot, k] = out[pivot, k], out[col, k]
        scale = 1.0 / work[col, col]
        for k in range(n):
            work[col, k] *= scale
            out[col, k] *= scale
        for row in range(n):
            if row == col:
                continue
            factor = work[row, col]
            if factor == 0.0:
                continue
            for k in range(n):
                work[row, k] -= factor * work[col, k]
                out[row, k] -= factor * out[col, k]
    return out
