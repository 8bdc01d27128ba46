"""Re-calibration of the swimmer's undetermined parameters (docs/panel-method.md, "Swimmer
defaults"): the search that chose the defaults of SwimmerParams at the default resolution.

The paper gives the swimmer's limit cycles (u0 = 0.606 BL/s at A = 1.0, 1.90 at A = 1.2
under tau = A sin t) but not its mass, inertia or damping. For each sway damping c_v of a
scan, the surge damping c_u is solved (secant on log c_u) so that u0(A = 1.2) = 1.90; the
row reports u0(A = 1.0) there. Run: ``.venv/bin/python benchmarks/study_calibration.py``.
Not a speed benchmark: ``./dev bench`` does not run it.
"""

from __future__ import annotations

import math
import sys
from dataclasses import replace

from kutta.analysis import LIMIT_CYCLE_DURATION, LIMIT_CYCLE_WINDOW, analyse
from kutta.panel.forcing import simulate_forced
from kutta.panel.swimmer import SwimmerParams, default_geometry

#: The paper's mean speeds [BL/s] under tau = A sin t (its Fig. 3).
TARGETS = {1.0: 0.606, 1.2: 1.90}


def mean_speed(params: SwimmerParams, amplitude: float) -> float:
    """u0 [BL/s] of the limit cycle under tau = amplitude sin t at the default resolution: the
    mean over the last LIMIT_CYCLE_WINDOW of LIMIT_CYCLE_DURATION from rest."""
    run = simulate_forced(params, amplitude, LIMIT_CYCLE_DURATION, geometry=default_geometry())
    return analyse(run.t, run.u, run.omega, window=LIMIT_CYCLE_WINDOW).mean_u


def solve_surge_damping(params: SwimmerParams, amplitude: float, target: float) -> SwimmerParams:
    """params with damping_u chosen so that u0(amplitude) = target (secant on log c_u)."""
    logs = [math.log(params.damping_u), math.log(params.damping_u * 1.15)]
    errors = []
    for value in logs:
        candidate = replace(params, damping_u=math.exp(value))
        errors.append(math.log(mean_speed(candidate, amplitude) / target))
    for _ in range(6):
        if abs(errors[-1]) < 0.003 or errors[-1] == errors[-2]:
            break
        step = errors[-1] * (logs[-1] - logs[-2]) / (errors[-1] - errors[-2])
        logs.append(logs[-1] - max(min(step, 0.5), -0.5))
        candidate = replace(params, damping_u=math.exp(logs[-1]))
        errors.append(math.log(mean_speed(candidate, amplitude) / target))
    best = min(range(len(errors)), key=lambda k: abs(errors[k]))
    return replace(params, damping_u=math.exp(logs[best]))


def _overrides(text: str) -> dict[str, float]:
    """``"mass=0.3,inertia=1.2"`` as a dict of SwimmerParams fields."""
    pairs = (item.split("=") for item in text.split(",") if item)
    return {key: float(value) for key, value in pairs}


def main() -> None:
    """Each argument is one row: comma-separated SwimmerParams overrides, e.g. mass=0.3."""
    rows = sys.argv[1:] or ["damping_v=0.1", "damping_v=0.05", "damping_v=0.025"]
    print("| overrides | c_u | u0 (A = 1.0) | u0 (A = 1.2) |")
    print("|---|---:|---:|---:|")
    for row in rows:
        start = replace(SwimmerParams(), **_overrides(row))  # type: ignore[arg-type]
        params = solve_surge_damping(start, 1.2, TARGETS[1.2])
        low, high = mean_speed(params, 1.0), mean_speed(params, 1.2)
        print(f"| {row} | {params.damping_u:.4f} | {low:.4f} | {high:.4f} |", flush=True)


if __name__ == "__main__":
    main()
