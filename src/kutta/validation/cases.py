"""The panel method's validation cases, each a function returning a :class:`CaseResult`.

Reference values are the published ones listed in docs/panel-method.md ("Validation"); each
tolerance sits beside its reason. ``quick=True`` runs a cheaper version of the same check
(fewer panels or a shorter time) for the fast test suite and ``kutta validate --quick``.
Pure numpy: figures are drawn from ``arrays`` by :mod:`kutta.plotting.validation`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from kutta.frames import rotation
from kutta.panel import geometry
from kutta.panel.flow import UnsteadyFlow
from kutta.panel.loads import added_mass, bound_impulse, steady_flow
from kutta.panel.prescribed import HarmonicMotion, simulate_prescribed
from kutta.panel.solver import BodySolver
from kutta.panel.swimmer import Swimmer, SwimmerParams

ALPHA = math.radians(5.0)
#: Exact Wagner function phi(s) (tabulated values).
WAGNER_S = np.array([0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 20.0, 50.0])
WAGNER_PHI = np.array([0.5, 0.5557, 0.6006, 0.6693, 0.7196, 0.7882, 0.8750, 0.9366, 0.9768])
#: NACA 0018 inviscid CL at 5 degrees, closed TE, 200-400 panels (a converged panel value).
NACA0018_CL = 0.631


@dataclass(frozen=True)
class CaseResult:
    """One validation case: kutta's value against its reference, and the figure's arrays."""

    name: str
    value: float
    reference: float
    error: float
    tolerance: float
    description: str
    arrays: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    @property
    def passed(self) -> bool:
        """True when |error| <= tolerance."""
        return bool(abs(self.error) <= self.tolerance)

    def row(self) -> dict[str, object]:
        """A JSON-ready summary."""
        return {
            "case": self.name,
            "kutta": self.value,
            "reference": self.reference,
            "error": self.error,
            "tolerance": self.tolerance,
            "ok": self.passed,
        }


def _relative(value: float, reference: float) -> float:
    return (value - reference) / reference


def relative_case(
    name: str,
    value: float,
    reference: float,
    tolerance: float,
    description: str,
    arrays: dict[str, np.ndarray] | None = None,
) -> CaseResult:
    """A case whose error is the relative one, (value - reference) / reference."""
    error = _relative(value, reference)
    return CaseResult(name, value, reference, error, tolerance, description, arrays or {})


def karman_trefftz_lift(quick: bool = False) -> CaseResult:
    """Steady CL (pressure) of a Karman-Trefftz foil at 5 deg against 8 pi a sin(alpha)/c."""
    panels = 200 if quick else 400
    foil = geometry.karman_trefftz(1.0, 0.1, 0.3, panels)
    flow = steady_flow(BodySolver(foil.contour), ALPHA)
    exact = foil.exact_lift_coefficient(ALPHA)
    # finite TE angle: converges fast, 0.14 % low at 400 panels, 0.3 % at 200
    tolerance = 0.005 if quick else 0.003
    description = f"steady, {panels} panels, pressure lift"
    return relative_case("karman-trefftz CL", flow.lift_coefficient, exact, tolerance, description)


def joukowski_exact_cp(
    foil: geometry.MappedFoil, alpha: float, samples: int = 400
) -> tuple[np.ndarray, np.ndarray]:
    """(x/c, Cp) of the exact Kutta flow past a Joukowski foil (conformal-map formula)."""
    radius, a = foil.radius, foil.trailing_edge_z.real / 2.0
    centre = -(radius - a)
    angle = np.linspace(0.0, 2.0 * math.pi, samples + 2)[1:-1]
    zeta = radius * np.exp(1j * angle)  # relative to the circle centre
    w = zeta + centre
    circulation = 4.0 * math.pi * radius * math.sin(alpha)
    dwdz = (
        np.exp(-1j * alpha)
        - radius**2 * np.exp(1j * alpha) / zeta**2
        + 1j * circulation / (2.0 * math.pi * zeta)
    )
    speed = np.abs(dwdz) / np.abs(1.0 - a**2 / w**2)
    z = w + a**2 / w
    return (z.real - foil.leading_edge_z.real) / foil.scale, 1.0 - speed**2


def joukowski_lift(quick: bool = False) -> CaseResult:
    """Steady Kutta-Joukowski CL of the paper's Joukowski foil (12 %) against the exact."""
    panels = 200 if quick else 800
    foil = geometry.joukowski(1.0, -0.10202, panels)
    flow = steady_flow(BodySolver(foil.contour), ALPHA)
    exact = foil.exact_lift_coefficient(ALPHA)
    x_exact, cp_exact = joukowski_exact_cp(foil, ALPHA)
    # cusped TE: with the potential from Green's identity and the TE-clustered spacing,
    # 0.28 % low at 200 panels and 0.13 % at 800 (the velocity-based solver: 2.5 %, 0.9 %)
    tolerance = 0.005 if quick else 0.003
    arrays = {
        "x": foil.contour.midpoints[:, 0],
        "cp": flow.pressure_coefficient,
        "x_exact": x_exact,
        "cp_exact": cp_exact,
    }
    description = f"steady, {panels} panels, Kutta-Joukowski lift"
    lift = flow.circulation_lift_coefficient
    return relative_case("joukowski CL", lift, exact, tolerance, description, arrays)


def naca0018_lift(quick: bool = False) -> CaseResult:
    """Steady NACA 0018 CL (pressure) at 5 deg against 0.631."""
    panels = 200 if quick else 400
    flow = steady_flow(BodySolver(geometry.naca_symmetric(0.18, panels)), ALPHA)
    # the reference is quoted to 3 digits: 0.5 % covers it and the panel count
    return relative_case(
        "naca0018 CL", flow.lift_coefficient, NACA0018_CL, 0.005, f"steady, {panels} panels"
    )


def pressure_against_circulation(quick: bool = False) -> CaseResult:
    """NACA 0018 at 5 deg: pressure-integrated CL against Kutta-Joukowski rho U Gamma."""
    panels = 200 if quick else 400
    flow = steady_flow(BodySolver(geometry.naca_symmetric(0.18, panels)), ALPHA)
    # a converged panel method: the two agree within about 0.5 %
    kutta_joukowski = flow.circulation_lift_coefficient
    return relative_case(
        "pressure vs KJ",
        flow.lift_coefficient,
        kutta_joukowski,
        0.005,
        f"NACA 0018, {panels} panels",
    )


def symmetric_zero_lift(quick: bool = False) -> CaseResult:
    """A symmetric foil in symmetric motion (alpha = 0, surging in a stream): no lift."""
    contour = geometry.naca_symmetric(0.18, 100 if quick else 200)
    steady = steady_flow(BodySolver(contour), 0.0)
    motion = HarmonicMotion(1.0, 0.0, surge_amplitude=0.2, frequency=2.0)
    run = simulate_prescribed(contour, motion, 1.0 if quick else 4.0, 0.05)
    worst = max(
        abs(steady.lift_coefficient),
        float(np.max(np.abs(run.lift_coefficient))),
        float(np.max(np.abs(run.moment_coefficient))),
    )
    # symmetric to round-off
    return CaseResult(
        "symmetric zero lift", worst, 0.0, worst, 1e-10, "max |CL|, |CM| steady and surging", {}
    )


def wagner(quick: bool = False) -> CaseResult:
    """Lift after an impulsive start at 5 deg (2 % NACA foil) against Wagner's function."""
    contour = geometry.naca_symmetric(0.02, 120)
    s_end = 5.0 if quick else 20.0
    dt = 0.05  # 20 steps per chord travelled
    run = simulate_prescribed(contour, HarmonicMotion(1.0, ALPHA), s_end / 2.0, dt)
    steady = steady_flow(BodySolver(contour), ALPHA).lift_coefficient
    s = 2.0 * run.time
    ratio = run.lift_coefficient / steady
    check = (WAGNER_S >= 1.0) & (s_end >= WAGNER_S)
    errors = np.interp(WAGNER_S[check], s, ratio) / WAGNER_PHI[check] - 1.0
    worst = float(errors[np.argmax(np.abs(errors))])
    arrays = {"s": s, "ratio": ratio, "s_exact": WAGNER_S, "phi_exact": WAGNER_PHI}
    # a panel method should be within about 3 % for s >= 1; measured 0.3 %
    description = f"worst relative error of L/L_steady, 1 <= s <= {s_end:g}"
    return CaseResult(
        "wagner",
        float(np.interp(s_end, s, ratio)),
        float(np.interp(s_end, WAGNER_S, WAGNER_PHI)),
        worst,
        0.01,
        description,
        arrays,
    )


def ellipse_translation_added_mass(quick: bool = False) -> CaseResult:
    """m11, m22 of an ellipse (a = 0.5, b = 0.1) against rho pi b^2, rho pi a^2."""
    matrix = added_mass(BodySolver(geometry.ellipse(0.5, 0.1, 100 if quick else 200)))
    errors = [_relative(matrix[0, 0], math.pi * 0.01), _relative(matrix[1, 1], math.pi * 0.25)]
    worst = max(errors, key=abs)
    # the tolerance for translation
    return CaseResult(
        "ellipse m11, m22",
        float(matrix[1, 1]),
        math.pi * 0.25,
        worst,
        0.005,
        "worst of m11, m22",
        {},
    )


def ellipse_rotation_added_mass(quick: bool = False) -> CaseResult:
    """m66 of the ellipse: error against rho pi (a^2 - b^2)^2 / 8 falls as 1 / N^2."""
    counts = np.array([50, 100, 200] if quick else [50, 100, 200, 400, 800])
    exact = math.pi * (0.25 - 0.01) ** 2 / 8.0
    values = np.array(
        [added_mass(BodySolver(geometry.ellipse(0.5, 0.1, int(n))))[2, 2] for n in counts]
    )
    errors = np.abs(values / exact - 1.0)
    order = float(np.polyfit(np.log(counts), np.log(errors), 1)[0])
    arrays = {"panels": counts, "m66": values, "exact": np.full(counts.shape, exact)}
    # the potential from Green's identity converges at second order: observed order within
    # 0.2 of -2 (the surface-integrated potential of the earlier solver gave -1)
    return CaseResult(
        "ellipse m66 order",
        order,
        -2.0,
        order + 2.0,
        0.2,
        f"convergence order of m66, N = {counts.tolist()}",
        arrays,
    )


def kelvin(quick: bool = False) -> CaseResult:
    """Bound plus wake circulation of a heaving and pitching NACA 0018 stays 0."""
    motion = HarmonicMotion(1.0, 0.05, 0.3, 0.3, frequency=2.0)
    run = simulate_prescribed(
        geometry.naca_symmetric(0.18, 100), motion, 2.0 if quick else 10.0, 0.05
    )
    worst = float(np.max(np.abs(run.total_circulation)))
    # round-off of sums of O(1) circulations
    return CaseResult("kelvin", worst, 0.0, worst, 1e-12, "max |bound + wake circulation|", {})


def frame_invariance(quick: bool = False) -> CaseResult:
    """Moving and turning the whole configuration leaves the body-frame forces unchanged."""
    body = BodySolver(geometry.naca_symmetric(0.18, 100).moved(np.array([0.25, 0.0]), 0.0))
    steps = 20 if quick else 80
    histories = []
    for shift, turn in ((np.zeros(2), 0.0), (np.array([3.0, -7.0]), 1.1)):
        flow = UnsteadyFlow(body)
        turn_matrix = rotation(turn)
        motion = HarmonicMotion(1.0, 0.05, 0.3, 0.3, frequency=2.0)
        loads = []
        for k in range(steps):
            position, heading, velocity_world, yaw_rate = motion.kinematics((k + 1) * 0.05)
            position = shift + turn_matrix @ position
            heading += turn
            velocity = np.append(rotation(heading).T @ (turn_matrix @ velocity_world), yaw_rate)
            stream = turn_matrix @ np.array([1.0, 0.0])
            system = flow.prepare(position, heading, velocity, stream, 0.05)
            solution = system.evaluate(velocity)
            flow.commit(system, solution, position, heading, stream, velocity)
            loads.append([*solution.force, solution.moment])
        histories.append(np.array(loads))
    worst = float(np.max(np.abs(histories[0] - histories[1])))
    # round-off accumulated over the steps
    return CaseResult(
        "frame invariance",
        worst,
        0.0,
        worst,
        1e-9,
        "max body-frame force difference, moved and turned",
        {},
    )


def momentum_drift(panels: int, steps: int, substeps: int = 1) -> float:
    """max |P_body + P_fluid| / max |P_body| of a free NACA 0018 from rest under
    tau = sin t, no dissipation (the total must stay 0), control dt 0.1 s, m = 0.5, I = 1
    (fixed here so that the measured figures do not move with the swimmer's defaults)."""
    params = SwimmerParams(mass=0.5, inertia=1.0, damping_u=0.0, damping_v=0.0, damping_omega=0.0)
    swimmer = Swimmer(params, geometry.naca_symmetric(0.18, panels), 0.1, substeps)
    totals, bodies = [], []
    for k in range(steps):
        swimmer.step(math.sin(0.1 * k))
        solution = swimmer.last_solution
        body = swimmer.body_momentum()
        fluid = bound_impulse(
            swimmer.body,
            solution.potential,
            solution.bound_circulation,
            np.array([swimmer.x, swimmer.y]),
            swimmer.theta,
        )
        totals.append(body + fluid + params.density * swimmer.flow.wake.impulse())
        bodies.append(body)
    return float(np.max(np.abs(totals)) / np.max(np.abs(bodies)))


def momentum(quick: bool = False) -> CaseResult:
    """Free body, no dissipation, internal torque only: body + fluid momentum stays 0."""
    panels = 100 if quick else 400
    worst = momentum_drift(panels, 50 if quick else 100)
    # Kelvin-consistent impulse (loads.bound_impulse); measured 2.0 % over 10 s at 400
    # panels and 2.9 % over 5 s at 100 panels, dt = 0.1 (the earlier solver: 4.8 % and
    # 7.8 %; the error is mostly the time step's: docs/convergence.md, "Momentum")
    return CaseResult(
        "momentum",
        worst,
        0.0,
        worst,
        0.04 if quick else 0.03,
        f"max |P_body + P_fluid| / max |P_body|, {panels} panels",
        {},
    )


#: Every case, in the order ``kutta validate`` runs them.
CASES: tuple[Callable[[bool], CaseResult], ...] = (
    karman_trefftz_lift,
    joukowski_lift,
    naca0018_lift,
    pressure_against_circulation,
    symmetric_zero_lift,
    wagner,
    ellipse_translation_added_mass,
    ellipse_rotation_added_mass,
    kelvin,
    frame_invariance,
    momentum,
)


def run_all(quick: bool = False) -> list[CaseResult]:
    """Run every case."""
    return [case(quick) for case in CASES]
