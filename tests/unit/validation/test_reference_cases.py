"""Structure of the reference validation cases (quick versions; passing is not asserted:
the panel solver is measured against them)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from matplotlib.figure import Figure

from kutta.plotting.validation_extra import reference_case_figure
from kutta.validation import reference_cases as rc
from kutta.validation.cases import CaseResult

ADDED_MASS_KEYS = ("panels", "added_mass", "reference_added_mass", "relative_error")
THEODORSEN_KEYS = (
    "reduced_frequency",
    "time_step",
    "lift_amplitude",
    "lift_phase",
    "amplitude_error",
    "phase_error",
    "lift_amplitude_exact",
    "lift_phase_exact",
)
#: Arrays each case must return.
KEYS = {
    "joukowski_added_mass": ADDED_MASS_KEYS,
    "joukowski_added_mass_quadratic": ADDED_MASS_KEYS,
    "naca0018_added_mass_reference": (*ADDED_MASS_KEYS, "observed_order"),
    "added_mass_order": ("panels", "joukowski_error", "naca_error", "orders"),
    "added_mass_order_quadratic": ("panels", "joukowski_error", "naca_error", "orders"),
    "theodorsen_heave": THEODORSEN_KEYS,
    "theodorsen_pitch": THEODORSEN_KEYS,
}


@pytest.fixture(scope="module", params=rc.REFERENCE_CASES, ids=lambda case: case.__name__)
def quick_case(request: pytest.FixtureRequest) -> tuple[str, CaseResult]:
    case: Callable[[bool], CaseResult] = request.param
    return case.__name__, case(True)


def test_every_case_is_listed() -> None:
    assert sorted(case.__name__ for case in rc.REFERENCE_CASES) == sorted(KEYS)


def test_quick_case_returns_finite_numbers(quick_case: tuple[str, CaseResult]) -> None:
    _, result = quick_case
    for value in (result.value, result.reference, result.error, result.tolerance):
        assert math.isfinite(value)
    assert result.name
    assert result.description
    assert isinstance(result.passed, bool)
    assert set(result.row()) == {"case", "kutta", "reference", "error", "tolerance", "ok"}


def test_quick_case_arrays(quick_case: tuple[str, CaseResult]) -> None:
    name, result = quick_case
    assert set(KEYS[name]) <= set(result.arrays)
    for key in KEYS[name]:
        assert np.all(np.isfinite(result.arrays[key])), key
    a = result.arrays
    if name.startswith(("joukowski_added_mass", "naca0018_added_mass_reference")):
        count = a["panels"].size
        assert a["added_mass"].shape == (count, 4)
        assert a["relative_error"].shape == (count, 4)
        assert a["reference_added_mass"].shape == (4,)
    elif name.startswith("added_mass_order"):
        assert a["orders"].shape == (2, 4)
        assert result.value == pytest.approx(float(np.min(a["orders"])))
    else:
        shape = (a["time_step"].size, a["reduced_frequency"].size)
        for key in ("lift_amplitude", "lift_phase", "amplitude_error", "phase_error"):
            assert a[key].shape == shape, key
        assert np.all(np.abs(a["phase_error"]) <= 180.0)
        _check_normalised_error(result)


def _check_normalised_error(result: CaseResult) -> None:
    """A Theodorsen case's error is its worst miss of the three bars (passes when <= 1)."""
    a = result.arrays
    bar = a["reduced_frequency"] <= rc.BAR_FREQUENCY
    expected = max(
        np.max(np.abs(a["amplitude_error"][0, bar])) / rc.AMPLITUDE_BAR,
        np.max(np.abs(a["phase_error"][0, bar])) / rc.PHASE_BAR,
        np.max(np.abs(a["phase_error"][1, bar])) / rc.PHASE_BAR_COARSE,
    )
    assert result.error == pytest.approx(expected)
    assert result.tolerance == 1.0


def test_quick_case_figure(quick_case: tuple[str, CaseResult]) -> None:
    _, result = quick_case
    figure = reference_case_figure(result)
    assert isinstance(figure, Figure)
    assert figure.axes


def test_first_harmonic_recovers_amplitude_and_phase_beside_a_drift() -> None:
    f, dt = 2.0, 0.05
    t = dt * np.arange(1, 801)
    signal = 0.3 * np.sin(f * t) - 0.2 * np.cos(f * t) + 0.1 + 1e-3 * t
    samples = round(2 * 2 * math.pi / f / dt)
    assert rc.first_harmonic(t, signal, f, samples) == pytest.approx(0.3 - 0.2j, abs=1e-12)


def test_richardson_and_fitted_order_on_a_model_sequence() -> None:
    counts = (100, 200, 400, 800)
    limit = np.array([1.0, -2.0, 0.5, 3.0])
    order = np.array([1.0, 2.0, 1.5, 2.5])
    values = np.array([limit + 0.7 * n**-order for n in counts])
    reference, observed = rc.richardson(values[-3:])
    np.testing.assert_allclose(reference, limit, rtol=1e-12)
    np.testing.assert_allclose(observed, order, rtol=1e-7)  # round-off of small steps
    np.testing.assert_allclose(rc.fitted_order(counts, values - limit), order, rtol=1e-7)
    flat, _ = rc.richardson(np.ones((3, 4)))
    np.testing.assert_allclose(flat, 1.0)  # no convergence measurable: finest value
