"""Validation cases against the exact references of :mod:`kutta.validation.references`.

Added mass of the paper-like 12 % Joukowski foil against its conformal-map value, of the
NACA 0018 against kutta's own Richardson-extrapolated value, their observed convergence
order, and Theodorsen's lift of a thin foil in harmonic heave and pitch. The tolerances
are the bars the panel solver must meet (each beside its reason); none is loosened to
today's solver. Each case takes ``quick`` (a cheaper version for the fast suite) and puts
its figure's arrays in ``arrays`` (drawn by :mod:`kutta.plotting.validation_extra`).
Entries are compared in the order (m11, m22, m66, m26); m26 relative to |m22|.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from kutta.panel import DEFAULT_PANELS, geometry
from kutta.panel.geometry import Contour
from kutta.panel.loads import added_mass
from kutta.panel.prescribed import HarmonicMotion, simulate_prescribed
from kutta.panel.solver import BodySolver, SolverOptions
from kutta.validation import references
from kutta.validation.cases import CASES, CaseResult

#: The paper-like Joukowski foil (12 % thick), as in cases.joukowski_lift.
JOUKOWSKI_A, JOUKOWSKI_ZETA_C = 1.0, -0.10202
#: The paper's NACA 0018.
NACA_THICKNESS = 0.18
#: Entries compared, as (row, column) of the (u, v, omega) matrix.
ENTRIES = ((0, 0), (1, 1), (2, 2), (1, 2))
ENTRY_NAMES = ("m11", "m22", "m66", "m26")
#: Added-mass bar the solver must meet at 200 panels (Joukowski) and 100 panels (NACA 0018),
#: for every entry: the ellipse case's translational tolerance (0.5 %).
ADDED_MASS_TOLERANCE = 0.005
#: Resolution the Joukowski bar is checked at.
JOUKOWSKI_BAR_PANELS = 200
#: Convergence order the added mass must reach (second order expected of a consistent
#: panel method on smooth parts; 1.8 allows for the sharp TE's pre-asymptotic range).
REQUIRED_ORDER = 1.8
EXPECTED_ORDER = 2.0


def _entries(matrix: np.ndarray) -> np.ndarray:
    """(4,) m11, m22, m66, m26 of a (3, 3) matrix."""
    return np.array([matrix[i, j] for i, j in ENTRIES])


def _relative_errors(values: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """(..., 4) relative errors of (..., 4) entries; m26 relative to |m22|."""
    scale = np.abs(reference).copy()
    scale[3] = abs(reference[1])
    return np.asarray((values - reference) / scale)


def _added_mass_sequence(
    make: Callable[[int], Contour],
    counts: tuple[int, ...],
    point: np.ndarray,
    potential: str = "constant",
) -> np.ndarray:
    """(K, 4) kutta's entries about ``point`` (2,) [chord] for each panel count (K,), with
    the potential's shape along a panel ``potential`` (SolverOptions.potential)."""
    options = SolverOptions(potential=potential)
    rows = [_entries(added_mass(BodySolver(make(n).moved(point, 0.0), options))) for n in counts]
    return np.array(rows)


def _joukowski_contour(panels: int) -> Contour:
    return geometry.joukowski(JOUKOWSKI_A, JOUKOWSKI_ZETA_C, panels).contour


def _naca_contour(panels: int) -> Contour:
    return geometry.naca_symmetric(NACA_THICKNESS, panels)


def joukowski_reference() -> tuple[np.ndarray, np.ndarray]:
    """(exact centroid (2,) [chord], exact entries (4,) about it) of the Joukowski foil."""
    chord_map = references.joukowski_map(JOUKOWSKI_A, JOUKOWSKI_ZETA_C)
    centroid = references.joukowski_centroid(chord_map)
    return centroid, _entries(references.joukowski_added_mass(chord_map, centroid))


def _worst(errors: np.ndarray) -> int:
    return int(np.argmax(np.abs(errors)))


def _worst_entry_case(
    name: str,
    values: np.ndarray,
    reference: np.ndarray,
    errors: np.ndarray,
    description: str,
    arrays: dict[str, np.ndarray],
) -> CaseResult:
    """The case of the worst of four added-mass entries: (4,) values, reference, errors."""
    worst = _worst(errors)
    return CaseResult(
        name.format(entry=ENTRY_NAMES[worst]),
        float(values[worst]),
        float(reference[worst]),
        float(errors[worst]),
        ADDED_MASS_TOLERANCE,
        description,
        arrays,
    )


def joukowski_added_mass(quick: bool = False) -> CaseResult:
    """kutta's added mass of the 12 % Joukowski foil about its centroid against the exact,
    constant potential panels (the default)."""
    return _joukowski_case(quick, "constant")


def joukowski_added_mass_quadratic(quick: bool = False) -> CaseResult:
    """The same with the quadratic potential along each panel (SolverOptions.potential)."""
    return _joukowski_case(quick, "quadratic")


def _joukowski_case(quick: bool, potential: str) -> CaseResult:
    counts = (100, 200) if quick else (100, 200, 400)
    centroid, exact = joukowski_reference()
    values = _added_mass_sequence(_joukowski_contour, counts, centroid, potential)
    errors = _relative_errors(values, exact)
    level = counts.index(JOUKOWSKI_BAR_PANELS)
    bar = errors[level]
    listed = ", ".join(f"{n} {100 * e:+.2f} %" for n, e in zip(ENTRY_NAMES, bar, strict=True))
    arrays = {
        "panels": np.array(counts),
        "added_mass": values,
        "reference_added_mass": exact,
        "relative_error": errors,
    }
    description = (
        f"{potential} potential, about the exact centroid, worst of m11, m22, m66, m26 at "
        f"{JOUKOWSKI_BAR_PANELS} panels ({listed})"
    )
    name = "joukowski {entry}" + ("" if potential == "constant" else f" ({potential})")
    # the bar the solver must meet at 200 panels, every entry
    return _worst_entry_case(name, values[level], exact, bar, description, arrays)


def richardson(values: np.ndarray, ratio: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """(reference (4,), observed order (4,)) from (3, 4) values at three successive levels.

    p = log(|v1 - v0| / |v2 - v1|) / log(ratio), reference = v2 + (v2 - v1) / (ratio^p - 1);
    where the levels do not converge (p not finite or <= 0) the finest value is returned.
    """
    coarse, fine = values[1] - values[0], values[2] - values[1]
    with np.errstate(divide="ignore", invalid="ignore"):
        order = np.log(np.abs(coarse) / np.abs(fine)) / math.log(ratio)
        step = fine / (ratio**order - 1.0)
    usable = np.isfinite(order) & (order > 0.0)
    return np.where(usable, values[2] + step, values[2]), order


def _naca_reference(
    counts: tuple[int, ...], potential: str = "constant"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(values (K, 4), reference (4,), orders (K - 2, 4)) of the NACA 0018 about its
    exact centroid."""
    centroid = references.naca_centroid()  # exact, the same point at every N
    values = _added_mass_sequence(_naca_contour, counts, centroid, potential)
    orders = np.array([richardson(values[i : i + 3])[1] for i in range(len(counts) - 2)])
    reference, _ = richardson(values[-3:])
    return values, reference, orders


def naca0018_added_mass_reference(quick: bool = False) -> CaseResult:
    """NACA 0018 added mass at 100 panels against kutta's Richardson-extrapolated value."""
    counts = (100, 200, 400) if quick else (100, 200, 400, 800)
    values, reference, orders = _naca_reference(counts)
    errors = _relative_errors(values, reference)
    level = counts.index(DEFAULT_PANELS)
    default = errors[level]
    listed = ", ".join(
        f"{n} {100 * e:+.2f} % (p {p:.2f})"
        for n, e, p in zip(ENTRY_NAMES, default, orders[-1], strict=True)
    )
    arrays = {
        "panels": np.array(counts),
        "added_mass": values,
        "reference_added_mass": reference,
        "relative_error": errors,
        "observed_order": orders,
    }
    description = (
        f"about the centroid, {DEFAULT_PANELS} panels against Richardson on N = "
        f"{list(counts[-3:])} with observed order p: {listed}"
    )
    # the translational bar of the ellipse case, for every entry at the default resolution
    name = "naca0018 {entry} (Richardson)"
    return _worst_entry_case(name, values[level], reference, default, description, arrays)


def fitted_order(counts: tuple[int, ...], errors: np.ndarray) -> np.ndarray:
    """(4,) convergence orders -d log|error| / d log N fitted over (K,) counts, (K, 4) errors."""
    logs = np.log(np.maximum(np.abs(errors), np.finfo(np.float64).tiny))
    return np.asarray(-np.polyfit(np.log(np.asarray(counts, dtype=np.float64)), logs, 1)[0])


def added_mass_order(quick: bool = False) -> CaseResult:
    """Observed order of the added mass: the worst entry of the Joukowski foil (against the
    exact) and of the NACA 0018 (against Richardson on one further doubling), constant
    potential panels (the default)."""
    return _order_case(quick, "constant")


def added_mass_order_quadratic(quick: bool = False) -> CaseResult:
    """The same with the quadratic potential along each panel (SolverOptions.potential)."""
    return _order_case(quick, "quadratic")


def _order_case(quick: bool, potential: str) -> CaseResult:
    counts = (100, 200, 400) if quick else (100, 200, 400, 800)
    centroid, exact = joukowski_reference()
    sequence = _added_mass_sequence(_joukowski_contour, counts, centroid, potential)
    joukowski = _relative_errors(sequence, exact)
    extended = (*counts, 2 * counts[-1])
    naca_values, naca_reference, _ = _naca_reference(extended, potential)
    naca = _relative_errors(naca_values[:-1], naca_reference)
    orders = np.array([fitted_order(counts, joukowski), fitted_order(counts, naca)])
    lowest = float(np.min(orders))
    foil, entry = np.unravel_index(int(np.argmin(orders)), orders.shape)
    arrays = {
        "panels": np.array(counts),
        "joukowski_error": joukowski,
        "naca_error": naca,
        "orders": orders,
    }
    listed = "; ".join(
        f"{name}: " + ", ".join(f"{n} {p:.2f}" for n, p in zip(ENTRY_NAMES, row, strict=True))
        for name, row in zip(("joukowski", "naca0018"), orders, strict=True)
    )
    description = (
        f"{potential} potential, lowest order {lowest:.2f} ({('joukowski', 'naca0018')[foil]} "
        f"{ENTRY_NAMES[entry]}), N = {list(counts)}; {listed}"
    )
    # passes when the lowest order reaches REQUIRED_ORDER
    return CaseResult(
        "added mass order" + ("" if potential == "constant" else f" ({potential})"),
        lowest,
        EXPECTED_ORDER,
        max(0.0, REQUIRED_ORDER - lowest),
        0.0,
        description,
        arrays,
    )


#: Theodorsen's plate is approached by the 2 % NACA foil of cases.wagner (thinner foils
#: are harder on the panels: 1 % at 120-160 panels measured 0.6-1.6 deg further off).
THIN_THICKNESS = 0.02
#: Panels of the thin foil (full, quick: the same, so that the quick case checks the same bar).
THIN_PANELS, THIN_PANELS_QUICK = 160, 160
#: Small amplitudes, so that linear theory applies: heave h/c and pitch [rad].
HEAVE_AMPLITUDE = 0.01
PITCH_AMPLITUDE = math.radians(1.0)
#: Pitch axis (chord fraction from the LE): the quarter chord.
PITCH_AXIS = 0.25
#: Stream speed [BL/s]; the chord is 1, so k = f c / (2 U) = f / 2.
STREAM = 1.0
#: Reduced frequencies k (full, quick); the bars hold for k <= BAR_FREQUENCY, k = 2 is
#: reported only.
REDUCED_FREQUENCIES = (0.1, 0.25, 0.5, 1.0, 2.0)
REDUCED_FREQUENCIES_QUICK = (0.25, 1.0)
BAR_FREQUENCY = 1.0
#: Time steps [s]: (the bar's fine step, the coarse one).
TIME_STEPS = (0.05, 0.1)
#: Chords travelled before the fitted cycles, to pass the start-up (Wagner) transient
#: (full, quick): beyond 10 chords the fitted harmonic moved by < 0.01 % and 0.003 deg.
TRANSIENT_TRAVEL, TRANSIENT_TRAVEL_QUICK = 20.0, 10.0
#: Whole cycles the first harmonic is fitted over, at the end of the run.
FIT_PERIODS = 2
#: Bars: lift amplitude within 3 % and phase within 2 deg at dt = 0.05, phase within
#: 3 deg at dt = 0.1, at every k <= 1 (the accuracy asked of the solver rewrite). The 2 %
#: foil's own steady lift slope is about 1.7 % above the plate's 2 pi (converged, steady),
#: which the amplitude error includes.
AMPLITUDE_BAR = 0.03
PHASE_BAR = 2.0
PHASE_BAR_COARSE = 3.0


def first_harmonic(time: np.ndarray, signal: np.ndarray, frequency: float, samples: int) -> complex:
    """c with signal ~ Im(c e^{i f t}) = Re(c) sin(f t) + Im(c) cos(f t), least squares.

    Fitted over the last ``samples`` samples of ``time`` (T,) [s] and ``signal`` (T,),
    with a constant and a linear drift (the tail of the start-up transient) beside the
    sine and cosine; ``frequency`` f [rad/s].
    """
    t, y = np.asarray(time)[-samples:], np.asarray(signal)[-samples:]
    basis = np.column_stack(
        [np.sin(frequency * t), np.cos(frequency * t), np.ones_like(t), t - np.mean(t)]
    )
    coefficients = np.linalg.lstsq(basis, y, rcond=None)[0]
    return complex(coefficients[0], coefficients[1])


def _motion(kind: str, frequency: float) -> HarmonicMotion:
    if kind == "heave":
        return HarmonicMotion(
            STREAM, 0.0, heave_amplitude=HEAVE_AMPLITUDE, frequency=frequency, pitch_axis=PITCH_AXIS
        )
    return HarmonicMotion(
        STREAM,
        0.0,
        pitch_amplitude=PITCH_AMPLITUDE,
        frequency=frequency,
        pitch_phase=0.0,
        pitch_axis=PITCH_AXIS,
    )


def theodorsen_reference(kind: str, reduced_frequency: float) -> complex:
    """Theodorsen's CL_hat (CL = Im(CL_hat e^{i f t})) of the case's heave or pitch."""
    if kind == "heave":
        return references.theodorsen_lift_coefficient(reduced_frequency, HEAVE_AMPLITUDE)
    return references.theodorsen_lift_coefficient(
        reduced_frequency, 0.0, PITCH_AMPLITUDE, 0.0, PITCH_AXIS
    )


def _kutta_harmonic(
    contour: Contour, kind: str, reduced_frequency: float, dt: float, travel: float
) -> complex:
    """kutta's CL_hat of one run of ``contour`` (chord frame): ``travel`` chords, then
    FIT_PERIODS fitted cycles."""
    frequency = 2.0 * reduced_frequency * STREAM  # chord 1: k = f c / (2 U)
    period = 2.0 * math.pi / frequency
    cycles = math.ceil(travel / (STREAM * period)) + FIT_PERIODS
    run = simulate_prescribed(contour, _motion(kind, frequency), cycles * period, dt)
    return first_harmonic(
        run.time, run.lift_coefficient, frequency, round(FIT_PERIODS * period / dt)
    )


def theodorsen_sweep(kind: str, quick: bool = False) -> dict[str, np.ndarray]:
    """The arrays of a Theodorsen case: kutta's and the exact lift harmonic against k.

    Returns reduced_frequency (K,), time_step (2,), lift_amplitude, lift_phase [deg],
    amplitude_error (relative), phase_error [deg, wrapped to (-180, 180]] (2, K) by time
    step, and lift_amplitude_exact, lift_phase_exact (K,); phases ahead of sin(f t).
    """
    frequencies = REDUCED_FREQUENCIES_QUICK if quick else REDUCED_FREQUENCIES
    travel = TRANSIENT_TRAVEL_QUICK if quick else TRANSIENT_TRAVEL
    contour = geometry.naca_symmetric(THIN_THICKNESS, THIN_PANELS_QUICK if quick else THIN_PANELS)
    exact = np.array([theodorsen_reference(kind, k) for k in frequencies])
    kutta = np.array(
        [[_kutta_harmonic(contour, kind, k, dt, travel) for k in frequencies] for dt in TIME_STEPS]
    )
    ratio = kutta / exact
    return {
        "reduced_frequency": np.array(frequencies),
        "time_step": np.array(TIME_STEPS),
        "lift_amplitude": np.abs(kutta),
        "lift_phase": np.degrees(np.angle(kutta)),
        "amplitude_error": np.abs(ratio) - 1.0,
        "phase_error": np.degrees(np.angle(ratio)),
        "lift_amplitude_exact": np.abs(exact),
        "lift_phase_exact": np.degrees(np.angle(exact)),
    }


def _signed_worst(values: np.ndarray) -> float:
    return float(values[_worst(values)])


def _theodorsen_case(kind: str, quick: bool) -> CaseResult:
    """Score a sweep against the bars (normalised error: passes when <= 1)."""
    arrays = theodorsen_sweep(kind, quick)
    bar = arrays["reduced_frequency"] <= BAR_FREQUENCY
    amplitude = _signed_worst(arrays["amplitude_error"][0, bar])
    phase = _signed_worst(arrays["phase_error"][0, bar])
    phase_coarse = _signed_worst(arrays["phase_error"][1, bar])
    normalised = max(
        abs(amplitude) / AMPLITUDE_BAR, abs(phase) / PHASE_BAR, abs(phase_coarse) / PHASE_BAR_COARSE
    )
    description = (
        f"k <= {BAR_FREQUENCY:g}: worst amplitude {100 * amplitude:+.2f} % and "
        f"phase {phase:+.2f} deg at dt {TIME_STEPS[0]:g}, phase {phase_coarse:+.2f} "
        f"deg at dt {TIME_STEPS[1]:g}"
    )
    above = ~bar
    if np.any(above):
        k = arrays["reduced_frequency"][above]
        a, p = arrays["amplitude_error"][:, above], arrays["phase_error"][:, above]
        description += "; reported only: " + ", ".join(
            f"k {k[i]:g}: {100 * a[0, i]:+.2f} % {p[0, i]:+.2f} deg (dt {TIME_STEPS[0]:g}), "
            f"{100 * a[1, i]:+.2f} % {p[1, i]:+.2f} deg (dt {TIME_STEPS[1]:g})"
            for i in range(k.size)
        )
    # normalised by the bars: max(amp / 3 %, phase / 2 deg, coarse phase / 3 deg) <= 1
    return CaseResult(f"theodorsen {kind}", amplitude, 0.0, normalised, 1.0, description, arrays)


def theodorsen_heave(quick: bool = False) -> CaseResult:
    """Lift of a thin foil heaving at h/c = 0.01 against Theodorsen, k = 0.1 to 2."""
    return _theodorsen_case("heave", quick)


def theodorsen_pitch(quick: bool = False) -> CaseResult:
    """Lift of a thin foil pitching 1 deg about the quarter chord against Theodorsen."""
    return _theodorsen_case("pitch", quick)


#: Every reference case, in the order ``kutta validate`` runs them.
REFERENCE_CASES: tuple[Callable[[bool], CaseResult], ...] = (
    joukowski_added_mass,
    joukowski_added_mass_quadratic,
    naca0018_added_mass_reference,
    added_mass_order,
    added_mass_order_quadratic,
    theodorsen_heave,
    theodorsen_pitch,
)
#: The cases whose bar the solver's default does not meet, each with the measurement (with
#: constant potential panels the cusped trailing edge of the Joukowski foil converges at
#: order 1.4-1.6 in the panel count; the quadratic potential meets both bars: docs/
#: panel-method.md, "The cusp"). ``kutta validate`` runs and reports them like the others;
#: the quick test expects them to fail, so that meeting the bar is noticed.
OPEN_CASES: dict[str, str] = {
    "joukowski_added_mass": "m66 +0.59 % at 200 panels against the 0.5 % bar",
    "added_mass_order": "the Joukowski foil's m66 converges at order 1.37 against 1.8",
}
#: Every case ``kutta validate`` runs: the classic ones, then the reference ones.
ALL_CASES: tuple[Callable[[bool], CaseResult], ...] = CASES + REFERENCE_CASES
