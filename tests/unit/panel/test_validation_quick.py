"""Quick versions of every validation case (the full ones run in tests/validation)."""

from __future__ import annotations

from collections.abc import Callable

from kutta.validation import cases


def test_quick_case_passes(validation_case: Callable[[bool], cases.CaseResult]) -> None:
    result = validation_case(True)
    assert result.passed, result.row()


def test_a_broken_reference_fails() -> None:
    good = cases.naca0018_lift(True)
    bad = cases.CaseResult(good.name, good.value, 0.7, good.value / 0.7 - 1, good.tolerance, "")
    assert not bad.passed
