"""Fit reports: the fits of one or two data sets, their Fig. 3a/3b and parameter files.

Everything is computed first (:func:`fit_report`) and written afterwards
(:func:`write_fit_report`), each file atomically, so a failed fit writes nothing.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kutta._version import __version__
from kutta.errors import ParameterError
from kutta.fileio import write_bytes, write_json, write_text
from kutta.identify.dataset import TransitionDataset
from kutta.identify.fit import METHODS, FitResult, fit_dataset, predict_trajectory
from kutta.sleigh import reduced_velocity_derivative

#: Forcing periods of ``A sin t`` at the end of the run shown in Fig. 3a and 3b.
SHOWN_PERIODS = 2


@dataclass(frozen=True)
class FitReport:
    """The fits of one or two data sets and the files that describe them.

    Attributes:
        results: one :class:`FitResult` per data set.
        fits: JSON-ready records (data set path, metadata, the fit's numbers).
        parameter_files: file name -> TOML text (``params.toml``, ``params-2.toml``).
        fig3a, fig3b: PNG bytes of the paper's Fig. 3a and 3b.
        method: the one-step map fitted (``step`` or ``euler``).
    """

    results: list[FitResult]
    fits: list[dict[str, Any]]
    parameter_files: dict[str, str]
    fig3a: bytes
    fig3b: bytes
    method: str


def fit_report(
    paths: Sequence[str | os.PathLike[str]], datasets: Sequence[TransitionDataset], method: str
) -> FitReport:
    """Fit each data set (paths name them in the records) and draw Fig. 3a and 3b."""
    if not 1 <= len(datasets) <= 2:
        raise ParameterError(f"fit takes one or two data sets, got {len(datasets)}")
    if method not in METHODS:
        raise ParameterError(f"--method must be one of {', '.join(METHODS)}, got {method!r}")
    for path, data in zip(paths, datasets, strict=True):
        if not data.is_trajectory:
            raise ParameterError(f"{path}: the transitions are not one run; Fig. 3 needs one")
    results = [fit_dataset(data, method) for data in datasets]

    from kutta.plotting.common import png_bytes
    from kutta.plotting.identify import limit_cycle_figure, vector_field_figure

    panels = [_figure_panels(data, result) for data, result in zip(datasets, results, strict=True)]
    fits = [
        {"dataset": str(path), "metadata": dataclasses.asdict(data.metadata), **result.as_dict()}
        for path, data, result in zip(paths, datasets, results, strict=True)
    ]
    files = {
        ("params.toml" if index == 0 else f"params-{index + 1}.toml"): _params_toml(result, path)
        for index, (path, result) in enumerate(zip(paths, results, strict=True))
    }
    return FitReport(
        results=results,
        fits=fits,
        parameter_files=files,
        fig3a=png_bytes(limit_cycle_figure([cycle for cycle, _ in panels]), tight=False),
        fig3b=png_bytes(vector_field_figure([field for _, field in panels]), tight=False),
        method=method,
    )


def write_fit_report(report: FitReport, out: str | os.PathLike[str]) -> None:
    """Write the parameter files, ``fit.json``, ``fig3a.png`` and ``fig3b.png`` into ``out``."""
    directory = Path(out)
    for name, text in report.parameter_files.items():
        write_text(directory / name, text)
    document = {"kutta_version": __version__, "method": report.method, "fits": report.fits}
    write_json(directory / "fit.json", document)
    write_bytes(directory / "fig3a.png", report.fig3a)
    write_bytes(directory / "fig3b.png", report.fig3b)


def _title(data: TransitionDataset) -> str:
    if data.metadata.amplitude is None:
        return f"{data.metadata.backend}: {Path(data.metadata.preprocessing.get('log', '')).name}"
    return f"{data.metadata.backend}, tau = {data.metadata.amplitude:g} sin t"


def _figure_panels(data: TransitionDataset, result: FitResult) -> tuple[Any, Any]:
    """The Fig. 3a and Fig. 3b panels of one data set and its fit."""
    from kutta.plotting.identify import SLEIGH_UNITS, SWIMMER_UNITS, CyclePanel, VectorFieldPanel

    units = SLEIGH_UNITS if data.metadata.backend == "sleigh" else SWIMMER_UNITS

    t, u, omega = data.trajectory()
    model_t, model_u, model_omega = predict_trajectory(result.params, data)
    shown = t >= t[-1] - SHOWN_PERIODS * 2.0 * math.pi - 1e-9
    torque = np.append(data.torque, data.torque[-1])  # torque held from each sample on
    model_du, model_domega = reduced_velocity_derivative(
        result.params, model_u, model_omega, torque
    )
    cycle_panel = CyclePanel(
        _title(data), u[shown], omega[shown], model_u[shown], model_omega[shown], units
    )
    field_panel = VectorFieldPanel(
        _title(data),
        t[shown],
        np.gradient(u, t)[shown],
        np.gradient(omega, t)[shown],
        model_t[shown],
        model_du[shown],
        model_domega[shown],
        units,
    )
    return cycle_panel, field_panel


def _params_toml(result: FitResult, source: str | os.PathLike[str]) -> str:
    header = (
        f"# Chaplygin-sleigh surrogate fitted by `kutta fit` (method {result.method}) to "
        f"{source}\n# kutta {__version__}; u0 error {result.u0_error!r}\n"
    )
    return header + result.params.to_toml()
