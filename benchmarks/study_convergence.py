"""Convergence study of the free swimmer in panel count and time step (docs/convergence.md).

Run: ``.venv/bin/python benchmarks/study_convergence.py [--quick]``. Prints one row per
(amplitude, panels, dt): u0 (mean u over the last 40 s of 100 s from rest under
tau = A sin t), the omega amplitude and period (kutta.analysis.analyse), and the
free-body momentum drift (no dissipation, tau = sin t, 10 s; kutta.validation.cases).
Not a speed benchmark: ``./dev bench`` does not run it.
"""

from __future__ import annotations

import sys
import time

from kutta.analysis import analyse
from kutta.panel import geometry
from kutta.panel.forcing import simulate_forced
from kutta.validation.cases import momentum_drift

PANELS = (50, 100, 200, 400)
SUBSTEPS = (1, 2, 4)


def main() -> None:
    quick = "--quick" in sys.argv
    panels = PANELS[:3] if quick else PANELS
    substeps = SUBSTEPS[:2] if quick else SUBSTEPS
    print(
        "| A | panels | dt [s] | u0 [BL/s] | omega amplitude [rad/s] | period [s] | "
        "momentum drift 10 s | wall [s] |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    for amplitude in (1.0, 1.2):
        for count in panels:
            for sub in substeps:
                started = time.perf_counter()
                run = simulate_forced(
                    None,
                    amplitude,
                    100.0,
                    substeps=sub,
                    geometry=geometry.naca_symmetric(0.18, count),
                )
                cycle = analyse(run.t, run.u, run.omega, window=40.0)
                drift = momentum_drift(count, 100, sub) if amplitude == 1.0 else float("nan")
                wall = time.perf_counter() - started
                print(
                    f"| {amplitude:.1f} | {count} | {0.1 / sub:.3f} | {cycle.mean_u:.4f} | "
                    f"{cycle.omega_amplitude:.4f} | {cycle.period:.3f} | {100 * drift:.2f} % | "
                    f"{wall:.1f} |",
                    flush=True,
                )


if __name__ == "__main__":
    main()
