"""Measured robot logs for the surrogate fit: a CSV or ``.npz`` of samples ``(t, u, omega, tau)``.

A log needs no kutta metadata. Its columns (CSV header, or npz array names) and units:

========= ============================================================================
``t``     time of the sample [s], strictly increasing
``u``     forward (surge) speed of the body [BL/s]
``omega`` yaw rate [rad/s], counter-clockwise positive
``tau``   torque on the body, counter-clockwise positive, in the units the fitted sleigh
          will use (the sleigh's torque units: the fitted m and I come out in them)
========= ============================================================================

A CSV header may give a unit after a name in brackets (``t [s]``, ``u [BL/s]``,
``omega [rad/s]``); another unit is refused, since kutta does not convert. Other columns
are ignored; blank lines and lines starting with ``#`` are skipped.

What :func:`measured_dataset` assumes, recorded in the data set's
:attr:`~kutta.identify.dataset.DatasetMetadata.preprocessing` (and so in ``fit.json``):

* **Torque held over each interval** (zero-order hold): the torque logged at ``t[i]`` acts
  from ``t[i]`` until ``t[i + 1]``, as a controller applies its command until the next one.
  The last sample's torque acts on no interval and is not used.
* **Uniform steps**: samples whose spacing differs from its mean by at most
  :data:`UNIFORM_RTOL` (relative) are used as they are, with ``dt`` the mean spacing.
  Otherwise ``u`` and ``omega`` are linearly interpolated onto ``t[0] + k dt`` (``dt`` the
  median spacing unless given), and the torque held over each new interval is the time
  average of the held measured torque over it, so each interval gets the logged impulse.
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from kutta import checks, fileio
from kutta.errors import ParameterError
from kutta.identify.dataset import (
    ARRAY_KEYS,
    DatasetMetadata,
    TransitionDataset,
    load_dataset,
    transitions_from_trajectory,
)

#: Columns of a measured log, in this order, with the unit each must be in.
COLUMNS = ("t", "u", "omega", "tau")
#: Units of the columns (``tau``: the sleigh's torque units, whatever the log's are).
UNITS = {"t": "s", "u": "BL/s", "omega": "rad/s", "tau": "torque units of the fitted sleigh"}
#: Largest relative departure of the sample spacing from its mean for "uniform" samples.
UNIFORM_RTOL = 1e-3
#: Fewest samples of a log (one more than the fit's fewest transitions).
MIN_SAMPLES = 21
_TORQUE_HOLD = (
    "zero-order hold: the torque logged at t[i] acts from t[i] to t[i+1]; the last "
    "sample's torque acts on no interval and is not used"
)
_HEADER = re.compile(r"^\s*([A-Za-z_]\w*)\s*(?:\[\s*([^\]]*?)\s*\])?\s*$")


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    """The four columns of a CSV log, refusing bad lines by line and column."""
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ParameterError(f"log {source} does not exist") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ParameterError(f"{source}: cannot read the log ({error})") from None
    rows = [
        (number, row)
        for number, row in enumerate(csv.reader(io.StringIO(text)), 1)
        if row and any(cell.strip() for cell in row) and not row[0].lstrip().startswith("#")
    ]
    if not rows:
        raise ParameterError(f"{source}: the log is empty; expected a header t,u,omega,tau")
    header_line, header = rows[0]
    names = []
    for column, cell in enumerate(header, 1):
        match = _HEADER.match(cell)
        if match is None:
            raise ParameterError(
                f"{source}: line {header_line}, column {column}: {cell!r} is not a column "
                "name (expected t, u, omega, tau, each optionally with a [unit])"
            )
        name, unit = match.group(1), match.group(2)
        if name in UNITS and unit is not None and name != "tau" and unit != UNITS[name]:
            raise ParameterError(
                f"{source}: line {header_line}, column {column} ({name}): unit {unit!r}; "
                f"kutta needs {name} in {UNITS[name]} and does not convert"
            )
        names.append(name)
    missing = [name for name in COLUMNS if name not in names]
    if missing:
        raise ParameterError(
            f"{source}: line {header_line}: the header lacks the column(s) {', '.join(missing)} "
            f"(it has {', '.join(names)}); expected t [s], u [BL/s], omega [rad/s], tau"
        )
    doubled = sorted({name for name in COLUMNS if names.count(name) > 1})
    if doubled:
        raise ParameterError(f"{source}: line {header_line}: column(s) {', '.join(doubled)} twice")
    where = {name: names.index(name) for name in COLUMNS}
    values = np.empty((len(rows) - 1, len(COLUMNS)))
    for index, (number, row) in enumerate(rows[1:]):
        if len(row) != len(names):
            raise ParameterError(
                f"{source}: line {number} has {len(row)} fields, the header {len(names)}"
            )
        for k, name in enumerate(COLUMNS):
            cell = row[where[name]].strip()
            try:
                value = float(cell)
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                raise ParameterError(
                    f"{source}: line {number}, column {where[name] + 1} ({name}): {cell!r} "
                    "is not a finite number"
                )
            values[index, k] = value
    _check_times(source, values[:, 0], [number for number, _ in rows[1:]])
    return {name: values[:, k] for k, name in enumerate(COLUMNS)}


def _read_npz(path: Path, arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The four arrays of an npz log, refusing missing, mis-shaped or non-finite ones."""
    source = str(path)
    missing = [name for name in COLUMNS if name not in arrays]
    if missing:
        raise ParameterError(
            f"{source}: neither a kutta data set (arrays {', '.join(ARRAY_KEYS)}, metadata) "
            f"nor a measured log (arrays {', '.join(COLUMNS)}): it lacks "
            f"{', '.join(missing)} (it has {', '.join(sorted(arrays)) or 'no arrays'})"
        )
    columns = {}
    for name in COLUMNS:
        array = arrays[name]
        if array.ndim != 1 or array.dtype.kind not in "iuf":
            raise ParameterError(
                f"{source}: array {name!r} must be 1-D numbers, got shape {array.shape} of "
                f"{array.dtype}"
            )
        columns[name] = array.astype(np.float64)
    lengths = {name: columns[name].size for name in COLUMNS}
    if len(set(lengths.values())) != 1:
        sizes = ", ".join(f"{name} {size}" for name, size in lengths.items())
        raise ParameterError(f"{source}: the arrays differ in length ({sizes})")
    for name in COLUMNS:
        bad = np.flatnonzero(~np.isfinite(columns[name]))
        if bad.size:
            raise ParameterError(
                f"{source}: array {name!r} is not finite at index {int(bad[0])} "
                f"({columns[name][bad[0]]!r})"
            )
    _check_times(source, columns["t"], None)
    return columns


def _check_times(source: str, t: np.ndarray, lines: list[int] | None) -> None:
    """Refuse too few samples and times that do not increase (naming the line or index)."""
    if t.size < MIN_SAMPLES:
        raise ParameterError(
            f"{source}: the log has {t.size} samples; the fit needs at least {MIN_SAMPLES}"
        )
    steps = np.diff(t)
    bad = np.flatnonzero(steps <= 0.0)
    if bad.size:
        k = int(bad[0]) + 1
        at = f"line {lines[k]}" if lines is not None else f"index {k}"
        raise ParameterError(
            f"{source}: {at}: t = {t[k]!r} does not come after the previous t = {t[k - 1]!r}; "
            "the times must increase strictly"
        )


def read_log(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """The columns ``t, u, omega, tau`` of a measured log (CSV or npz), validated.

    Raises:
        ParameterError: a missing file, a missing column or array, a field that is not a
            finite number (naming line and column), times that do not increase, or fewer
            than :data:`MIN_SAMPLES` samples.
    """
    log = Path(path)
    if log.suffix.lower() != ".npz":
        return _read_csv(log)
    return _read_npz(log, _load_arrays(log))


def _load_arrays(path: Path) -> dict[str, np.ndarray]:
    try:
        return fileio.load_npz(path)
    except FileNotFoundError:
        raise ParameterError(f"data set {path} does not exist") from None
    except (OSError, ValueError, zipfile.BadZipFile) as error:
        raise ParameterError(f"{path}: not an .npz file ({error})") from None


def resample(
    t: np.ndarray, u: np.ndarray, omega: np.ndarray, tau: np.ndarray, dt: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
    """Samples on a uniform grid, and what was assumed (module docstring).

    Args:
        t: (N,) float64 increasing sample times [s].
        u, omega: (N,) float64 speed [BL/s] and yaw rate [rad/s] at the samples.
        tau: (N,) float64 torque logged at each sample, held until the next.
        dt: the grid's step [s]; None: the mean spacing of uniform samples, else the median.

    Returns:
        ``(t, u, omega, torque, assumptions)``: (K + 1,) grid times, speed and yaw rate, (K,)
        torque held over each grid interval, and a JSON-ready record of the choices.
    """
    steps = np.diff(t)
    mean = float((t[-1] - t[0]) / (t.size - 1))
    spread = float(np.max(np.abs(steps - mean)) / mean)
    uniform = spread <= UNIFORM_RTOL
    record: dict[str, Any] = {
        "samples": int(t.size),
        "span_s": float(t[-1] - t[0]),
        "spacing_s": {
            "min": float(np.min(steps)),
            "median": float(np.median(steps)),
            "max": float(np.max(steps)),
        },
        "units": dict(UNITS),
        "torque": _TORQUE_HOLD,
    }
    if dt is None and uniform:
        grid = t[0] + mean * np.arange(t.size)
        record |= {"uniform": True, "dt": mean, "dt_rule": "mean spacing", "resampled": False}
        return grid, u.copy(), omega.copy(), tau[:-1].copy(), record
    step = float(np.median(steps)) if dt is None else checks.positive("--dt", dt)
    count = math.floor((t[-1] - t[0]) / step * (1.0 + 1e-12))
    if count < MIN_SAMPLES - 1:
        raise ParameterError(
            f"dt = {step!r} s leaves {count} intervals in the log's {t[-1] - t[0]!r} s; the "
            f"fit needs at least {MIN_SAMPLES - 1}"
        )
    grid = t[0] + step * np.arange(count + 1)
    grid[-1] = min(grid[-1], t[-1])
    impulse = _held_integral(t, tau, grid)
    record |= {
        "uniform": uniform,
        "dt": step,
        "dt_rule": "median spacing" if dt is None else "given (--dt)",
        "resampled": True,
        "interpolation": "linear in u and omega onto t[0] + k dt; each interval's torque is "
        "the time average of the held measured torque over it",
        "dropped_tail_s": float(t[-1] - grid[-1]),
    }
    return (
        grid,
        np.interp(grid, t, u),
        np.interp(grid, t, omega),
        np.diff(impulse) / np.diff(grid),
        record,
    )


def _held_integral(t: np.ndarray, tau: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The integral from ``t[0]`` to ``at`` of the torque held from each sample to the next."""
    cumulative = np.concatenate([[0.0], np.cumsum(tau[:-1] * np.diff(t))])
    index = np.clip(np.searchsorted(t, at, side="right") - 1, 0, t.size - 2)
    return np.asarray(cumulative[index] + tau[index] * (at - t[index]))


def measured_dataset(path: str | os.PathLike[str], dt: float | None = None) -> TransitionDataset:
    """A measured log as a data set of uniform transitions (module docstring).

    The metadata's backend is ``"measured"``, its amplitude None (the torque is whatever
    was logged) and its ``preprocessing`` what :func:`resample` assumed.
    """
    return _dataset_from_columns(Path(path), read_log(path), dt)


def load_fit_input(path: str | os.PathLike[str], dt: float | None = None) -> TransitionDataset:
    """What ``kutta fit`` reads: a kutta data set (``.npz`` with metadata) or a measured log.

    ``dt`` applies to measured logs only (the resampling step; see :func:`resample`).
    """
    source = Path(path)
    if source.suffix.lower() == ".npz":
        arrays = _load_arrays(source)
        if "metadata" in arrays:
            if dt is not None:
                raise ParameterError(f"{source}: --dt applies to measured logs, not data sets")
            return load_dataset(source)
        columns = _read_npz(source, arrays)
        return _dataset_from_columns(source, columns, dt)
    return _dataset_from_columns(source, _read_csv(source), dt)


def _dataset_from_columns(
    source: Path, columns: dict[str, np.ndarray], dt: float | None
) -> TransitionDataset:
    t, u, omega, torque, record = resample(
        columns["t"], columns["u"], columns["omega"], columns["tau"], dt
    )
    metadata = DatasetMetadata(
        "measured",
        {},
        None,
        record["dt"],
        float(t[-1] - t[0]),
        command=f"measured log {source}",
        preprocessing={"log": str(source), **record},
    )
    return transitions_from_trajectory(t, u, omega, torque, metadata)


def describe_preprocessing(record: dict[str, Any]) -> str:
    """One line saying what :func:`resample` assumed (what ``kutta fit`` prints)."""
    spacing = record["spacing_s"]
    if record["resampled"]:
        how = (
            f"uneven samples (spacing {spacing['min']:.4g} to {spacing['max']:.4g} s) "
            f"resampled by linear interpolation to dt = {record['dt']:.6g} s "
            f"({record['dt_rule']})"
        )
    else:
        how = f"uniform samples, dt = {record['dt']:.6g} s ({record['dt_rule']})"
    return (
        f"measured log of {record['samples']} samples over {record['span_s']:.6g} s: {how}; "
        f"torque held from each sample to the next; units t [s], u [BL/s], omega [rad/s]"
    )
