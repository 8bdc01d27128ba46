"""Forced limit cycles from rest: the sleigh (``kutta sleigh``, Fig. 2a) and the swimmer
(``kutta swim``, Fig. 2b).

Both commands write the same set of files into their directory: ``trajectory.npz`` and
``trajectory.csv`` (the samples), ``config.toml`` (what was run), ``summary.json`` (the
limit cycle of :func:`kutta.analysis.analyse` and the run's cost) and a figure; the
swimmer adds ``wake.npz``. The ``fig2`` stage of ``kutta reproduce`` draws its figures
with the same functions.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import tomli_w

from kutta import __version__
from kutta.analysis import LimitCycle, analyse
from kutta.fileio import save_npz, write_json, write_text
from kutta.panel.forcing import ForcedRun, simulate_forced
from kutta.panel.swimmer import SwimmerParams, default_geometry
from kutta.sleigh import DEFAULT_SUBSTEPS, STATE_FIELDS, SleighParams, simulate

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: SwimmerParams fields a swimmer summary reports.
SWIMMER_SUMMARY_FIELDS = (
    "mass",
    "inertia",
    "damping_u",
    "damping_v",
    "damping_omega",
    "density",
    "core_radius",
)


@dataclass(frozen=True)
class Forcing:
    """``tau = A sin(f t)`` from rest, sampled every ``dt`` for ``duration``.

    Attributes:
        amplitude: A [-]; frequency: f [rad/s]; duration: simulated time [s];
        dt: control (output) interval [s]; substeps: integration steps per interval;
        window: limit-cycle analysis window at the end [s].
    """

    amplitude: float = 1.0
    frequency: float = 1.0
    duration: float = 100.0
    dt: float = 0.1
    substeps: int = DEFAULT_SUBSTEPS
    window: float = 50.0


def forced_sleigh(
    params: SleighParams, forcing: Forcing, hold: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t (T + 1,), states (T + 1, 5), torques (T,))`` of the sleigh under ``forcing``."""
    amplitude, frequency = forcing.amplitude, forcing.frequency
    return simulate(
        params,
        lambda times: amplitude * np.sin(frequency * times),
        forcing.duration,
        forcing.dt,
        forcing.substeps,
        hold=hold,
    )


def sleigh_figure(
    t: np.ndarray, states: np.ndarray, cycle: LimitCycle, frequency: float, title: str
) -> Figure:
    """Fig. 2a: the sleigh's serpentine path and its (u, omega) limit cycle."""
    from kutta.plotting.sleigh import serpentine_and_limit_cycle

    return serpentine_and_limit_cycle(t, states, cycle, 2.0 * math.pi / frequency, title=title)


def swimmer_figure(run: ForcedRun, window: float, title: str) -> Figure:
    """Fig. 2b: the swimmer's path and wake, and its (u, omega) curve over the last window."""
    from kutta.plotting.swimmer import swimmer_figure as draw

    start = int(np.searchsorted(run.t, run.t[-1] - window))
    figure = draw(
        run.x,
        run.y,
        run.u,
        run.omega,
        run.wake_positions,
        run.wake_circulations,
        window_start=start,
    )
    figure.suptitle(title)
    return figure


def write_run(
    out: Path,
    samples: dict[str, np.ndarray],
    config: dict[str, Any],
    summary: dict[str, Any],
    figure: tuple[Figure, str],
) -> None:
    """The files every forced run writes: trajectory (npz, csv), config, summary, figure.

    ``samples`` maps column names to (T + 1,) arrays, ``t`` first; a (T,) array (a torque
    held over each interval) is written with NaN in the last row of the CSV.
    """
    from kutta.plotting.common import save_png

    rows = len(samples["t"])
    columns = [np.append(v, np.nan) if len(v) == rows - 1 else v for v in samples.values()]
    lines = [",".join(samples)]
    lines += [",".join(f"{v:.10g}" for v in row) for row in np.column_stack(columns)]
    write_text(out / "trajectory.csv", "\n".join(lines) + "\n")
    write_text(out / "config.toml", tomli_w.dumps({"kutta_version": __version__, **config}))
    write_json(out / "summary.json", summary)
    save_png(figure[0], out / figure[1])


def run_sleigh(
    out: Path, params: SleighParams, forcing: Forcing, hold: bool, source: tuple[str, str]
) -> tuple[dict[str, Any], LimitCycle]:
    """Simulate and analyse the forced sleigh; write its files into ``out``.

    ``source`` is ``(preset, params_file)``, where the parameters come from (one of the
    two is ``""``). Returns the summary and the limit cycle.
    """
    preset, params_file = source
    started = time.perf_counter()
    t, states, torques = forced_sleigh(params, forcing, hold)
    wall = time.perf_counter() - started
    cycle = analyse(t, states[:, 0], states[:, 1], forcing.window)
    label = params_file or preset
    title = f"Chaplygin sleigh ({label}), tau = {forcing.amplitude:g} sin({forcing.frequency:g} t)"
    summary = {
        **cycle.as_dict(),
        "amplitude": forcing.amplitude,
        "frequency": forcing.frequency,
        "steps": len(torques),
        "wall_seconds": wall,
        "params": params.as_dict(),
    }
    config = {
        "command": "sleigh",
        "preset": preset,
        "params_file": params_file,
        "sleigh": params.as_dict(),
        "forcing": {"amplitude": forcing.amplitude, "frequency": forcing.frequency, "hold": hold},
        "integration": _integration(forcing),
    }
    fields = np.array(STATE_FIELDS)
    save_npz(out / "trajectory.npz", t=t, states=states, torque=torques, state_fields=fields)
    samples = {"t": t, **{name: states[:, i] for i, name in enumerate(STATE_FIELDS)}}
    figure = sleigh_figure(t, states, cycle, forcing.frequency, title)
    write_run(out, {**samples, "torque": torques}, config, summary, (figure, "fig2a.png"))
    return summary, cycle


def run_swimmer(
    out: Path, forcing: Forcing, foil: str, panels: int, snapshots: int, progress: bool
) -> tuple[dict[str, Any], LimitCycle, ForcedRun]:
    """Simulate and analyse the forced swimmer (default parameters); write its files.

    Returns the summary, the limit cycle and the run.
    """
    params = SwimmerParams()
    steps = round(forcing.duration / forcing.dt)
    run = simulate_forced(
        params,
        forcing.amplitude,
        forcing.duration,
        forcing.dt,
        forcing.substeps,
        default_geometry(foil, panels),
        snapshot_every=max(1, steps // snapshots),
        progress=progress,
    )
    cycle = analyse(run.t, run.u, run.omega, forcing.window)
    summary = {
        **cycle.as_dict(),
        "amplitude": forcing.amplitude,
        "steps": run.steps,
        "dt": forcing.dt,
        "substeps": forcing.substeps,
        "panels": panels,
        "foil": foil,
        "wall_seconds": run.wall_seconds,
        "newton_iterations_per_step": run.iterations / max(run.steps * forcing.substeps, 1),
        "wake_vortices": int(run.wake_circulations.size),
        "params": {name: getattr(params, name) for name in SWIMMER_SUMMARY_FIELDS},
    }
    config = {
        "command": "swim",
        "swimmer": summary["params"],
        "foil": {"shape": foil, "panels": panels},
        "forcing": {"amplitude": forcing.amplitude, "frequency": forcing.frequency},
        "integration": {**_integration(forcing), "snapshots": snapshots},
    }
    _save_swimmer_arrays(out, run)
    samples = {name: getattr(run, name) for name in ("t", "u", "v", "omega", "x", "y", "theta")}
    title = f"Free swimmer ({foil}, {panels} panels), tau = {forcing.amplitude:g} sin t"
    figure = swimmer_figure(run, forcing.window, title)
    write_run(out, {**samples, "torque": run.tau}, config, summary, (figure, "swimmer.png"))
    return summary, cycle, run


def _integration(forcing: Forcing) -> dict[str, float]:
    return {
        "duration": forcing.duration,
        "dt": forcing.dt,
        "substeps": forcing.substeps,
        "window": forcing.window,
    }


#: The swimmer's two array files and the names of their arrays, in order.
_SWIMMER_FILES = {
    "trajectory.npz": "t x y theta u v omega tau forces moment bound_circulation",
    "wake.npz": "times sizes positions circulations final_positions final_circulations",
}
#: The ForcedRun attribute of each array whose name in the file differs from it.
_RUN_ATTRIBUTES = {
    "forces": "force",
    "times": "snapshot_times",
    "sizes": "snapshot_sizes",
    "positions": "snapshot_positions",
    "circulations": "snapshot_circulations",
    "final_positions": "wake_positions",
    "final_circulations": "wake_circulations",
}


def _save_swimmer_arrays(out: Path, run: ForcedRun) -> None:
    """``trajectory.npz`` (every sampled quantity) and ``wake.npz`` (the wake snapshots)."""
    for file, names in _SWIMMER_FILES.items():
        arrays = {name: getattr(run, _RUN_ATTRIBUTES.get(name, name)) for name in names.split()}
        save_npz(out / file, **arrays)
