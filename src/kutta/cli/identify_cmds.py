"""``kutta dataset`` and ``kutta fit``: record transitions, fit the surrogate, draw Fig. 3."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from kutta import checks
from kutta.cli.app import app, print_json, reports_errors
from kutta.errors import ParameterError
from kutta.identify.dataset import (
    BACKENDS,
    build_dataset,
    save_dataset,
)
from kutta.identify.fit import METHODS
from kutta.identify.measured import describe_preprocessing, load_fit_input
from kutta.identify.report import fit_report, write_fit_report


@app.command(short_help="Record forced transitions (s, tau, s_next) for the surrogate fit.")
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
    checks.output_file("--out", out)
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


@app.command(short_help="Fit the sleigh surrogate to data sets or robot logs (Fig. 3).")
@reports_errors
def fit(
    files: Annotated[
        list[Path],
        typer.Argument(
            help="One or two data sets from `kutta dataset` (e.g. A = 1.0 and 1.2), or "
            "measured logs: CSV with a header t,u,omega,tau or .npz with those arrays "
            "[s, BL/s, rad/s, torque in the fitted sleigh's units]."
        ),
    ],
    out: Annotated[Path, typer.Option(help="Directory for params.toml, fit.json, Fig. 3.")],
    method: Annotated[
        str, typer.Option(help="One-step map: step (RK4, with c_w) or euler (eq. 11 as printed).")
    ] = "step",
    dt: Annotated[
        float | None,
        typer.Option(help="Measured logs: resampling step [s] (default: their own or median)."),
    ] = None,
    json: Annotated[bool, typer.Option("--json", help="Print the fits as JSON.")] = False,
) -> None:
    """Fit the sleigh to each data set; write params.toml (params-2.toml), fit.json, Fig. 3.

    A measured log's torque is taken as held from each sample to the next; uneven samples
    are interpolated linearly onto a uniform step. What was assumed is printed and stored
    in fit.json (each fit's metadata.preprocessing).
    """
    if not 1 <= len(files) <= 2:
        raise ParameterError(f"fit takes one or two data sets, got {len(files)}")
    if method not in METHODS:
        raise ParameterError(f"--method must be one of {', '.join(METHODS)}, got {method!r}")
    checks.output_directory("--out", out)
    datasets = [load_fit_input(path, dt) for path in files]
    report = fit_report(files, datasets, method)
    write_fit_report(report, out)  # everything is computed: only now write
    fits, results = report.fits, report.results
    if json:
        print_json(
            {
                "fits": [
                    {key: entry[key] for key in ("dataset", "params", "residual", "u0")}
                    | {k: v for k, v in entry["metadata"].items() if k == "preprocessing" and v}
                    for entry in fits
                ]
            }
        )
        return
    for path, data, result in zip(files, datasets, results, strict=True):
        if data.metadata.preprocessing:
            typer.echo(f"{path}: {describe_preprocessing(data.metadata.preprocessing)}")
        values = ", ".join(f"{key} = {value:.6g}" for key, value in result.params.as_dict().items())
        typer.echo(f"{path}: {values}; u0 error = {result.u0_error:.3g}")
    typer.echo(f"wrote {out}")
