"""``kutta dataset`` and ``kutta fit``: record transitions, fit the surrogate, draw Fig. 3."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from kutta import __version__, checks
from kutta.cli.app import app, print_json, reports_errors
from kutta.errors import ParameterError
from kutta.fileio import write_bytes, write_json, write_text
from kutta.identify.dataset import (
    BACKENDS,
    TransitionDataset,
    build_dataset,
    load_dataset,
    save_dataset,
)
from kutta.identify.fit import METHODS, FitResult, fit_dataset, predict_trajectory
from kutta.sleigh import reduced_velocity_derivative

#: Forcing periods of ``A sin t`` at the end of the run shown in Fig. 3a and 3b.
_SHOWN_PERIODS = 2


@app.command()
@reports_errors
def dataset(
    out: Annotated[Path, typer.Option(help="The data-set file to write (.npz).")],
    backend: Annotated[str, typer.Option(help="What to simulate: swimmer or sleigh.")] = "swimmer",
    amplitude: Annotated[float, typer.Option(help="Torque amplitude A in tau = A sin t.")] = 1.0,
    duration: Annotated[float, typer.Option(help="Simulated time from rest.")] = 100.0,
    dt: Annotated[float, typer.Option(help="Control interval: torque held, one sample.")] = 0.1,
    params: Annotated[
        str | None,
        typer.Option(
            help="Backend parameters: a sleigh preset or a .toml file [sleigh: "
            "low-speed; swimmer: its defaults]."
        ),
    ] = None,
    seed: Annotated[int | None, typer.Option(help="Seed of the measurement noise.")] = None,
    noise: Annotated[
        float, typer.Option(help="Deviation of Gaussian noise added to the recorded u, omega.")
    ] = 0.0,
) -> None:
    """Record the transitions (s, tau, s_next) of tau = A sin t from rest (paper eq. 11 data)."""
    if backend not in BACKENDS:
        raise ParameterError(f"--backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    amplitude = checks.finite("--amplitude", amplitude)
    duration = checks.positive("--duration", duration)
    dt = checks.positive("--dt", dt)
    noise = checks.non_negative("--noise", noise)
    command = (
        f"kutta dataset --backend {backend} --amplitude {amplitude!r} --duration "
        f"{duration!r} --dt {dt!r} --out {out}"
    )
    command += "".join(
        f" --{name} {value}"
        for name, value in (("params", params), ("seed", seed), ("noise", noise or None))
        if value is not None
    )
    data = build_dataset(backend, amplitude, duration, dt, params, seed, noise, command)
    save_dataset(out, data)
    typer.echo(f"wrote {len(data)} transitions ({backend}, tau = {amplitude:g} sin t) to {out}")


def _title(data: TransitionDataset) -> str:
    return f"{data.metadata.backend}, tau = {data.metadata.amplitude:g} sin t"


def _figure_panels(data: TransitionDataset, result: FitResult) -> tuple[Any, Any]:
    """The Fig. 3a and Fig. 3b panels of one data set and its fit."""
    from kutta.plotting.identify import CyclePanel, VectorFieldPanel

    t, u, omega = data.trajectory()
    model_t, model_u, model_omega = predict_trajectory(result.params, data)
    shown = t >= t[-1] - _SHOWN_PERIODS * 2.0 * math.pi - 1e-9
    torque = np.append(data.torque, data.torque[-1])  # torque held from each sample on
    model_du, model_domega = reduced_velocity_derivative(
        result.params, model_u, model_omega, torque
    )
    cycle_panel = CyclePanel(
        _title(data), u[shown], omega[shown], model_u[shown], model_omega[shown]
    )
    field_panel = VectorFieldPanel(
        _title(data),
        t[shown],
        np.gradient(u, t)[shown],
        np.gradient(omega, t)[shown],
        model_t[shown],
        model_du[shown],
        model_domega[shown],
    )
    return cycle_panel, field_panel


def _params_toml(result: FitResult, source: Path) -> str:
    header = (
        f"# Chaplygin-sleigh surrogate fitted by `kutta fit` (method {result.method}) to "
        f"{source}\n# kutta {__version__}; u0 error {result.u0_error!r}\n"
    )
    return header + result.params.to_toml()


@app.command()
@reports_errors
def fit(
    files: Annotated[
        list[Path],
        typer.Argument(help="One or two data sets from `kutta dataset` (e.g. A = 1.0 and 1.2)."),
    ],
    out: Annotated[Path, typer.Option(help="Directory for params.toml, fit.json, Fig. 3.")],
    method: Annotated[
        str, typer.Option(help="One-step map: step (RK4, with c_w) or euler (eq. 11 as printed).")
    ] = "step",
    json: Annotated[bool, typer.Option("--json", help="Print the fits as JSON.")] = False,
) -> None:
    """Fit the sleigh to each data set; write params.toml (params-2.toml), fit.json, Fig. 3."""
    if not 1 <= len(files) <= 2:
        raise ParameterError(f"fit takes one or two data sets, got {len(files)}")
    if method not in METHODS:
        raise ParameterError(f"--method must be one of {', '.join(METHODS)}, got {method!r}")
    datasets = [load_dataset(path) for path in files]
    for path, data in zip(files, datasets, strict=True):
        if not data.is_trajectory:
            raise ParameterError(f"{path}: the transitions are not one run; Fig. 3 needs one")
    results = [fit_dataset(data, method) for data in datasets]

    from kutta.plotting.identify import figure_png, limit_cycle_figure, vector_field_figure

    panels = [_figure_panels(data, result) for data, result in zip(datasets, results, strict=True)]
    fig3a = figure_png(limit_cycle_figure([cycle for cycle, _ in panels]))
    fig3b = figure_png(vector_field_figure([field for _, field in panels]))
    fits = [
        {"dataset": str(path), "metadata": dataclasses.asdict(data.metadata), **result.as_dict()}
        for path, data, result in zip(files, datasets, results, strict=True)
    ]
    # Everything is computed: only now write, each file atomically.
    for index, (path, result) in enumerate(zip(files, results, strict=True)):
        name = "params.toml" if index == 0 else f"params-{index + 1}.toml"
        write_text(out / name, _params_toml(result, path))
    write_json(out / "fit.json", {"kutta_version": __version__, "method": method, "fits": fits})
    write_bytes(out / "fig3a.png", fig3a)
    write_bytes(out / "fig3b.png", fig3b)
    if json:
        print_json(
            {
                "fits": [
                    {key: entry[key] for key in ("dataset", "params", "residual", "u0")}
                    for entry in fits
                ]
            }
        )
        return
    for path, result in zip(files, results, strict=True):
        values = ", ".join(f"{key} = {value:.6g}" for key, value in result.params.as_dict().items())
        typer.echo(f"{path}: {values}; u0 error = {result.u0_error:.3g}")
    typer.echo(f"wrote {out}")
