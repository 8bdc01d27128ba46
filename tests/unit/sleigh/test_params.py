"""SleighParams: presets, validation messages, TOML round trip."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from kutta.errors import ParameterError
from kutta.sleigh import SleighParams, resolve_params


def test_presets_hold_the_papers_values() -> None:
    low, high = SleighParams.preset("low-speed"), SleighParams.preset("high-speed")
    assert (low.mass, low.inertia, low.constraint_distance, low.damping_u, low.damping_omega) == (
        0.93,
        0.98,
        0.068,
        0.041,
        0.0043,
    )
    assert (
        high.mass,
        high.inertia,
        high.constraint_distance,
        high.damping_u,
        high.damping_omega,
    ) == (0.36, 0.93, 0.17, 0.026, 0.058)
    assert low.effective_inertia == pytest.approx(0.98 + 0.93 * 0.068**2)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("mass", 0.0, "mass must be > 0, got 0.0"),
        ("mass", -1.0, "mass must be > 0"),
        ("inertia", math.nan, "inertia must be finite"),
        ("constraint_distance", -0.1, "constraint_distance must be > 0"),
        ("damping_u", -0.01, "damping_u must be >= 0"),
        ("damping_omega", math.inf, "damping_omega must be finite"),
        ("mass", "heavy", "mass must be a real number, got 'heavy'"),
    ],
)
def test_bad_values_are_refused_with_the_field_named(
    field: str, value: object, message: str
) -> None:
    values = SleighParams.low_speed().as_dict()
    values[field] = value
    with pytest.raises(ParameterError, match=message):
        SleighParams(**values)


def test_zero_damping_is_allowed() -> None:
    params = SleighParams(1.0, 1.0, 0.1, 0.0, 0.0)
    assert params.damping_u == 0.0


def test_unknown_preset_lists_the_allowed_names() -> None:
    with pytest.raises(ParameterError, match=r"unknown sleigh preset 'fast'; allowed: 'low-speed'"):
        SleighParams.preset("fast")


def test_toml_round_trip_and_symbol_aliases(tmp_path: Path) -> None:
    params = SleighParams.high_speed()
    file = tmp_path / "p.toml"
    file.write_text(params.to_toml())
    assert SleighParams.from_toml(file) == params
    assert resolve_params(str(file)) == params
    alias = tmp_path / "alias.toml"
    alias.write_text("[sleigh]\nm = 0.36\nI = 0.93\nb = 0.17\nc_u = 0.026\nc_w = 0.058\n")
    assert SleighParams.from_toml(alias) == params


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[sleigh]\nmass = 1.0\n", "missing sleigh parameter"),
        (
            "[sleigh]\nmass = 1\ninertia = 1\nconstraint_distance = 0.1\ndamping_u = 0\n"
            "damping_omega = 0\nspeed = 3\n",
            "unknown sleigh parameter 'speed'",
        ),
        ("mass = 1.0\n", r"expected a \[sleigh\] table"),
        ("[sleigh\n", "not a valid TOML file"),
        ("[sleigh]\nm = 1\nmass = 1\n", "given twice"),
    ],
)
def test_malformed_files_are_refused(tmp_path: Path, text: str, message: str) -> None:
    file = tmp_path / "bad.toml"
    file.write_text(text)
    with pytest.raises(ParameterError, match=message):
        SleighParams.from_toml(file)


def test_missing_file_and_bad_spec() -> None:
    with pytest.raises(ParameterError, match="does not exist"):
        SleighParams.from_toml("/nonexistent/p.toml")
    with pytest.raises(ParameterError, match="preset name"):
        resolve_params("medium")
