"""Quick versions of every validation case (the full ones run in tests/validation)."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from kutta.validation import cases
from kutta.validation.reference_cases import ALL_CASES, OPEN_CASES


def _marked(case: Callable[[bool], cases.CaseResult]) -> object:
    reason = OPEN_CASES.get(case.__name__)
    if reason is None:
        return case
    return pytest.param(case, marks=pytest.mark.xfail(reason=reason, strict=True))


@pytest.mark.parametrize("case", [_marked(c) for c in ALL_CASES], ids=lambda c: c.__name__)
def test_quick_case_passes(case: Callable[[bool], cases.CaseResult]) -> None:
    result = case(True)
    assert result.passed, result.row()


def test_a_broken_reference_fails() -> None:
    good = cases.naca0018_lift(True)
    bad = cases.CaseResult(good.name, good.value, 0.7, good.value / 0.7 - 1, good.tolerance, "")
    assert not bad.passed
