"""Validation of values at kutta's boundaries.

Each helper raises :class:`~kutta.errors.ParameterError` with a message that names the
field, the value it got and what is allowed, and returns the value as a float otherwise.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from kutta.errors import ParameterError


def finite(name: str, value: Any) -> float:
    """Return ``value`` as a float, refusing non-numbers, NaN and infinities."""
    if isinstance(value, bool):
        raise ParameterError(f"{name} must be a real number, got the boolean {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(number):
        raise ParameterError(f"{name} must be finite, got {number!r}")
    return number


def positive(name: str, value: Any) -> float:
    """Return ``value`` as a float, refusing anything that is not finite and > 0."""
    number = finite(name, value)
    if number <= 0.0:
        raise ParameterError(f"{name} must be > 0, got {number!r}")
    return number


def non_negative(name: str, value: Any) -> float:
    """Return ``value`` as a float, refusing anything that is not finite and >= 0."""
    number = finite(name, value)
    if number < 0.0:
        raise ParameterError(f"{name} must be >= 0, got {number!r}")
    return number


def positive_int(name: str, value: Any) -> int:
    """Return ``value`` as an int, refusing non-integers and values < 1."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ParameterError(f"{name} must be a whole number >= 1, got {value!r}")
    if value < 1:
        raise ParameterError(f"{name} must be a whole number >= 1, got {value!r}")
    return int(value)


def interval(name: str, value: Any) -> tuple[float, float]:
    """Return a closed interval ``(low, high)`` of finite floats with ``low <= high``."""
    try:
        low, high = value
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a pair (low, high), got {value!r}") from None
    low_f, high_f = finite(f"{name}[0]", low), finite(f"{name}[1]", high)
    if low_f > high_f:
        raise ParameterError(f"{name} must have low <= high, got ({low_f!r}, {high_f!r})")
    return low_f, high_f


def numbers(name: str, value: Any) -> np.ndarray:
    """``value`` as a float64 array of any shape, refusing what is not made of numbers.

    None, strings, booleans and arrays of them (or of objects) are refused by name; the
    values are not checked for finiteness (see :func:`finite_array`).
    """
    if value is None or isinstance(value, str | bytes | bool | np.bool_):
        raise ParameterError(f"{name} must be a number or an array of numbers, got {value!r}")
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):
        raise ParameterError(
            f"{name} must be a number or an array of numbers, got {value!r}"
        ) from None
    if array.dtype.kind not in "iuf":
        raise ParameterError(
            f"{name} must be a number or an array of numbers, got {value!r} ({array.dtype})"
        )
    return array.astype(np.float64)


def finite_array(name: str, value: Any, shape: tuple[int | None, ...]) -> np.ndarray:
    """Return ``value`` as a float64 array of the given shape (``None`` matches any length)."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a numeric array, got {value!r}") from None
    if array.ndim != len(shape) or any(
        want is not None and got != want for got, want in zip(array.shape, shape, strict=True)
    ):
        expected = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
        raise ParameterError(f"{name} must have shape {expected}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ParameterError(f"{name} must be finite everywhere, got non-finite entries")
    return array


def output_directory(name: str, path: str | os.PathLike[str]) -> Path:
    """``path`` as a directory kutta may create or write into, else ParameterError.

    Refused before any work: an existing file, a path under a file, and a place whose
    nearest existing directory is not writable.
    """
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise ParameterError(f"{name} {str(target)!r} is a file, not a directory")
    ancestor = target
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise ParameterError(f"{name} {str(target)!r} lies under the file {str(ancestor)!r}")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise ParameterError(f"{name} {str(target)!r}: {str(ancestor)!r} is not writable")
    return target


def output_file(name: str, path: str | os.PathLike[str]) -> Path:
    """``path`` as a file kutta may write (not a directory, in a writable place)."""
    target = Path(path)
    if target.is_dir():
        raise ParameterError(f"{name} {str(target)!r} is a directory, not a file")
    output_directory(f"the directory of {name}", target.parent)
    return target


def input_file(name: str, path: str | os.PathLike[str]) -> Path:
    """``path`` as an existing regular file, else ParameterError."""
    source = Path(path)
    if source.is_dir():
        raise ParameterError(f"{name} {str(source)!r} is a directory, not a file")
    if not source.is_file():
        raise ParameterError(f"{name} {str(source)!r} does not exist")
    return source


def analysis_window(name: str, window: float, duration: float, period: float) -> float:
    """A limit-cycle window [s]: two forcing periods at least (the period is measured
    between upward zero crossings of omega), and at most ``duration``."""
    window = positive(name, window)
    if window > duration:
        raise ParameterError(f"{name} must be <= --duration ({duration:g} s), got {window:g}")
    if window < 2.0 * period:
        raise ParameterError(
            f"{name} must cover at least two forcing periods ({2.0 * period:.4g} s), got {window:g}"
        )
    return window


def known_keys(what: str, keys: Any, allowed: Any) -> None:
    """ParameterError ``unknown <what> a, b; allowed: ...`` if ``keys`` has names outside
    ``allowed`` (listed in the given order); ``what`` names them, e.g. "reward weight(s)"."""
    names = [str(name) for name in allowed]
    unknown = sorted(str(key) for key in keys if str(key) not in names)
    if unknown:
        raise ParameterError(f"unknown {what} {', '.join(unknown)}; allowed: {', '.join(names)}")
