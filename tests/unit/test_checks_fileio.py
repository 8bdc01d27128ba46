"""Boundary validation helpers and atomic file writes."""

from __future__ import annotations

import math
import os
import stat
from pathlib import Path

import numpy as np
import pytest

from kutta import checks, fileio
from kutta.errors import ParameterError
from kutta.fileio import atomic_open, load_npz, save_npz, write_json, write_text


@pytest.mark.parametrize(
    ("helper", "value", "message"),
    [
        (checks.finite, math.inf, "x must be finite, got inf"),
        (checks.finite, "a", "x must be a real number, got 'a'"),
        (checks.finite, True, "got the boolean True"),
        (checks.positive, 0.0, "x must be > 0"),
        (checks.non_negative, -1e-9, "x must be >= 0"),
        (checks.positive_int, 0, "whole number >= 1"),
        (checks.positive_int, 2.5, "whole number >= 1"),
    ],
)
def test_checks_name_the_field_and_value(helper: object, value: object, message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        helper("x", value)  # type: ignore[operator]


def test_finite_array_shape_and_values() -> None:
    assert checks.finite_array("a", [[1, 2]], (None, 2)).shape == (1, 2)
    with pytest.raises(ParameterError, match=r"a must have shape \(N, 3\), got \(1, 2\)"):
        checks.finite_array("a", [[1, 2]], (None, 3))
    with pytest.raises(ParameterError, match="finite everywhere"):
        checks.finite_array("a", [np.nan], (1,))


def test_atomic_write_replaces_whole_files_and_leaves_nothing_on_failure(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "out.txt"
    write_text(target, "first")
    assert target.read_text() == "first"

    def killed_mid_write() -> None:
        with atomic_open(target, "w") as handle:
            handle.write("half")
            raise RuntimeError("killed mid-write")

    with pytest.raises(RuntimeError):
        killed_mid_write()
    assert target.read_text() == "first"
    assert sorted(p.name for p in target.parent.iterdir()) == ["out.txt"]


def test_npz_round_trip_without_pickle(tmp_path: Path) -> None:
    save_npz(tmp_path / "a.npz", x=np.arange(3.0), names=np.array(["u", "omega"]))
    data = load_npz(tmp_path / "a.npz")
    np.testing.assert_array_equal(data["x"], [0.0, 1.0, 2.0])
    assert data["names"].tolist() == ["u", "omega"]
    np.save(tmp_path / "obj.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    np.savez(tmp_path / "obj.npz", o=np.array([{"a": 1}], dtype=object))
    with pytest.raises(ValueError, match="pickle"):
        load_npz(tmp_path / "obj.npz")
    write_json(tmp_path / "j.json", {"b": 1, "a": [1, 2]})
    assert (tmp_path / "j.json").read_text().startswith("{\n")


def test_written_files_are_readable_by_others_as_open_would_make_them(tmp_path: Path) -> None:
    umask = os.umask(0o022)
    os.umask(umask)
    fileio.write_text(tmp_path / "a.txt", "x")
    fileio.save_npz(tmp_path / "b.npz", x=np.zeros(2))
    for name in ("a.txt", "b.npz"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o666 & ~umask


def test_json_objects_are_read_with_errors_naming_the_file(tmp_path: Path) -> None:
    path = tmp_path / "state.json"
    path.write_text("[1, 2]")
    with pytest.raises(ParameterError, match=r"state\.json must hold a JSON object"):
        fileio.read_json_object(path, "state")
    path.write_text('{"a": ')
    with pytest.raises(ParameterError, match=r"cannot read the state .*state\.json"):
        fileio.read_json_object(path, "state")
    path.write_text('{"a": 1}')
    assert fileio.read_json_object(path) == {"a": 1}
