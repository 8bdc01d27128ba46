"""Time-step convergence of the free swimmer against the trailing-edge angle (docs/convergence.md).

Run: ``.venv/bin/python benchmarks/study_trailing_edge.py``. For four foils of 200 panels, the
NACA 0018 and a Karman-Trefftz foil with the same trailing-edge angle, a Karman-Trefftz foil
with a thin one and the cusped Joukowski foil, prints u0 (mean u over the last 40 s of 100 s
from rest under tau = A sin t, ``SwimmerParams()``) at dt = 0.1, 0.05 and 0.025 s, the change
of each halving, and the observed order log2(|change 1| / |change 2|). About a minute on one
core. Not a speed benchmark: ``./dev bench`` does not run it.
"""

from __future__ import annotations

import math
import time

import numpy as np

from kutta.analysis import analyse
from kutta.panel import geometry
from kutta.panel.forcing import simulate_forced
from kutta.panel.geometry import Contour

PANELS = 200
SUBSTEPS = (1, 2, 4)
AMPLITUDES = (1.0, 1.2)


def foils() -> dict[str, Contour]:
    """The compared foils in their chord frames, by name."""
    return {
        "NACA 0018": geometry.naca_symmetric(0.18, PANELS),
        "Karman-Trefftz, 0.42 rad": geometry.karman_trefftz(1.0, 0.1, 0.42, PANELS).contour,
        "Karman-Trefftz, 0.1 rad": geometry.karman_trefftz(1.0, 0.1, 0.1, PANELS).contour,
        "Joukowski 12 % (cusp)": geometry.joukowski(1.0, -0.10202, PANELS).contour,
    }


def trailing_edge_angle(contour: Contour) -> float:
    """The interior angle between the two surfaces at the trailing edge [rad]."""
    inward_upper, inward_lower = -contour.tangents[-1], contour.tangents[0]
    return math.acos(float(np.clip(inward_upper @ inward_lower, -1.0, 1.0)))


def mean_speeds(contour: Contour, amplitude: float) -> list[float]:
    """u0 [BL/s] at each of SUBSTEPS solver steps per 0.1 s control step."""
    speeds = []
    for sub in SUBSTEPS:
        run = simulate_forced(None, amplitude, 100.0, substeps=sub, geometry=contour)
        speeds.append(analyse(run.t, run.u, run.omega, window=40.0).mean_u)
    return speeds


def main() -> None:
    print(
        "| foil | TE angle [deg] | A | u0, dt 0.1 / 0.05 / 0.025 s [BL/s] | "
        "changes of the halvings | observed order | wall [s] |"
    )
    print("|---|---:|---:|---|---|---:|---:|")
    for name, contour in foils().items():
        angle = math.degrees(trailing_edge_angle(contour))
        for amplitude in AMPLITUDES:
            started = time.perf_counter()
            u = mean_speeds(contour, amplitude)
            changes = [u[1] - u[0], u[2] - u[1]]
            order = math.log2(abs(changes[0]) / abs(changes[1]))
            listed = " / ".join(f"{value:.4f}" for value in u)
            relative = ", ".join(
                f"{100 * change / base:+.2f} %" for change, base in zip(changes, u, strict=False)
            )
            print(
                f"| {name} | {angle:.1f} | {amplitude:.1f} | {listed} | {relative} | "
                f"{order:.2f} | {time.perf_counter() - started:.0f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
