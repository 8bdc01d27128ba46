"""Shared parametrisation: every validation case, the open ones expected to fail."""

from __future__ import annotations

import pytest


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """Parametrise a test's ``validation_case`` argument over every case ``kutta validate``
    runs; a case whose bar is not met yet (``OPEN_CASES``) is a strict xfail, so that
    meeting it is noticed."""
    if "validation_case" not in metafunc.fixturenames:
        return
    from kutta.validation.reference_cases import ALL_CASES, OPEN_CASES

    params = [
        pytest.param(
            case,
            id=case.__name__,
            marks=[pytest.mark.xfail(reason=OPEN_CASES[case.__name__], strict=True)]
            if case.__name__ in OPEN_CASES
            else [],
        )
        for case in ALL_CASES
    ]
    metafunc.parametrize("validation_case", params)
