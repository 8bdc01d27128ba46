"""Where the Joukowski foil's added-mass error lives (docs/panel-method.md, "The cusp").

Run: ``.venv/bin/python benchmarks/study_cusp.py``. For the 12 % Joukowski foil of the
validation cases at 100, 200, 400 and 800 panels (kutta's "trailing-edge" spacing), prints:

- the relative error of kutta's m11, m22, m66, m26 about the exact centroid against the
  closed form (m26 relative to m22);
- the same added mass with kutta's potential replaced by the exact Kirchhoff potentials at
  the panels' midpoints (a Fourier series on the map's circle), so only the quadrature
  -rho sum phi n L and the polygon remain;
- the largest error of kutta's sway potential, where it sits, and how far from the
  trailing edge the tail is thinner than its panels (local thickness below panel length);
- the observed orders fitted over the four panel counts;
- the same errors and orders with the quadratic potential along each panel
  (``SolverOptions(potential="quadratic")``, docs/panel-method.md, "The cusp").

A few seconds on one core. Not a speed benchmark: ``./dev bench`` does not run it.
"""

from __future__ import annotations

import math

import numpy as np

from kutta.panel import geometry
from kutta.panel.geometry import Contour
from kutta.panel.loads import added_mass
from kutta.panel.solver import BodySolver, SolverOptions
from kutta.validation import reference_cases as cases
from kutta.validation import references

COUNTS = (100, 200, 400, 800)
#: Fourier modes of the exact potentials on the map's circle.
MODES = 1 << 15
#: Circle-angle samples used to find each node's pre-image.
ANGLE_SAMPLES = 400_001


def exact_potentials(
    chord_map: references.JoukowskiChordMap, point: complex
) -> tuple[np.ndarray, np.ndarray]:
    """(modes (K,), coefficients (3, K)): phi_j(theta) = Re sum_k c_jk e^{i k theta}, the
    Kirchhoff potentials of surge, sway and yaw about ``point`` on the body."""
    angle = 2.0 * math.pi * np.arange(MODES) / MODES
    z, _ = chord_map.boundary(angle)
    rel = z - point
    psi = np.array([rel.imag, -rel.real, -0.5 * np.abs(rel) ** 2])
    k = np.fft.fftfreq(MODES, 1.0 / MODES)
    conjugate = -1j * np.sign(k)
    conjugate[MODES // 2] = 0.0
    return k, conjugate * np.fft.fft(psi, axis=1) / MODES


def node_angles(chord_map: references.JoukowskiChordMap, contour: Contour) -> np.ndarray:
    """(N + 1,) circle angles of the contour's nodes (nearest of ANGLE_SAMPLES)."""
    fine = np.linspace(0.0, 2.0 * math.pi, ANGLE_SAMPLES)
    z, _ = chord_map.boundary(fine)
    nodes = contour.nodes[:-1, 0] + 1j * contour.nodes[:-1, 1]
    found = [fine[int(np.argmin(np.abs(z - node)))] for node in nodes]
    return np.array([*found, 2.0 * math.pi])


def thin_tail(contour: Contour) -> float:
    """Chord distance from the TE within which the local thickness is below the panel length."""
    half = (len(contour.nodes) - 1) // 2
    upper, lower = contour.nodes[: half + 1], contour.nodes[::-1][: half + 1]
    thickness = upper[:, 1] - lower[:, 1]
    length = np.hypot(*np.diff(upper, axis=0).T)
    thick = np.nonzero(thickness[1:] >= length)[0]
    return float(1.0 - upper[thick[0] + 1, 0]) if thick.size else 1.0


def main() -> None:
    chord_map = references.joukowski_map(cases.JOUKOWSKI_A, cases.JOUKOWSKI_ZETA_C)
    centroid, exact = cases.joukowski_reference()
    modes, coefficients = exact_potentials(chord_map, complex(*centroid))
    own, quadrature, quadratic = [], [], []
    print("Joukowski 12 %, about the exact centroid; errors in % (m26 relative to m22)")
    print(
        f"{'N':>5} | {'kutta: m11':>10} {'m22':>8} {'m66':>8} {'m26':>8} | "
        f"{'exact phi: m11':>14} {'m22':>8} {'m66':>8} {'m26':>8} | "
        f"{'max sway phi error':>18} {'at x':>8} {'thin tail':>10}"
    )
    for count in COUNTS:
        contour = geometry.joukowski(cases.JOUKOWSKI_A, cases.JOUKOWSKI_ZETA_C, count).contour
        body = BodySolver(contour.moved(centroid, 0.0))
        angles = node_angles(chord_map, contour)
        middle = 0.5 * (angles[:-1] + angles[1:])
        phi = np.real(coefficients @ np.exp(1j * np.outer(modes, middle)))  # (3, N)
        weights = body.motion_normal * body.contour.lengths
        kutta_entries = cases._entries(added_mass(body))
        exact_entries = cases._entries(-phi @ weights.T)
        own.append(cases._relative_errors(kutta_entries, exact))
        curved = BodySolver(contour.moved(centroid, 0.0), SolverOptions(potential="quadratic"))
        quadratic.append(cases._relative_errors(cases._entries(added_mass(curved)), exact))
        quadrature.append(cases._relative_errors(exact_entries, exact))
        error = body.motion_potential[1] - phi[1]
        worst = int(np.argmax(np.abs(error)))
        x = 0.5 * (contour.nodes[worst, 0] + contour.nodes[worst + 1, 0])
        print(
            f"{count:>5} | {100 * own[-1][0]:>+10.4f} "
            + " ".join(f"{100 * e:>+8.4f}" for e in own[-1][1:])
            + f" | {100 * quadrature[-1][0]:>+14.4f} "
            + " ".join(f"{100 * e:>+8.4f}" for e in quadrature[-1][1:])
            + f" | {abs(error[worst]):>18.2e} {x:>8.5f} {thin_tail(contour):>10.4f}"
        )
    print("quadratic potential, errors in %:")
    for count, errors in zip(COUNTS, quadratic, strict=True):
        print(f"{count:>5} | " + " ".join(f"{100 * e:>+8.4f}" for e in errors))
    runs = (("kutta", own), ("exact potential", quadrature), ("quadratic potential", quadratic))
    for name, errors in runs:
        orders = cases.fitted_order(COUNTS, np.array(errors))
        listed = ", ".join(
            f"{entry} {order:.2f}" for entry, order in zip(cases.ENTRY_NAMES, orders, strict=True)
        )
        print(f"observed order, {name}: {listed}")


if __name__ == "__main__":
    main()
