"""Speed of the panel method: free-swimmer trajectories, cost per step, prescribed motion.

Run: ``./dev bench`` or ``.venv/bin/python benchmarks/bench_swimmer.py``. Prints a table;
record the figures in benchmarks/RESULTS.md beside the paper's 5.49 min per trajectory.
"""

from __future__ import annotations

import math
import time

from kutta.panel import DEFAULT_PANELS, geometry
from kutta.panel.forcing import simulate_forced
from kutta.panel.prescribed import HarmonicMotion, simulate_prescribed
from kutta.panel.swimmer import Swimmer, default_geometry


def _warm_up() -> float:
    """Compile (or load from cache) every numba kernel; return the seconds it took."""
    started = time.perf_counter()
    simulate_forced(None, 1.0, 0.5, geometry=geometry.naca_symmetric(0.18, 20))
    simulate_prescribed(geometry.naca_symmetric(0.18, 20), HarmonicMotion(1.0, 0.1), 0.2, 0.1)
    return time.perf_counter() - started


def trajectory_seconds(repeats: int = 3) -> list[float]:
    """Wall seconds of 100 s free-swimming trajectories at the default resolution (1000 steps of
    0.1 s, DEFAULT_PANELS panels)."""
    return [simulate_forced(None, 1.0, 100.0).wall_seconds for _ in range(repeats)]


def step_cost(panels: int, wake_sizes: tuple[int, ...]) -> list[tuple[int, float]]:
    """Seconds per control step when the wake holds about M vortices."""
    swimmer = Swimmer(geometry=default_geometry("naca0018", panels))
    rows = []
    done = 0
    for size in wake_sizes:
        while done < size:
            swimmer.step(math.sin(0.1 * done))
            done += 1
        started = time.perf_counter()
        for k in range(20):
            swimmer.step(math.sin(0.1 * (done + k)))
        done += 20
        rows.append((size, (time.perf_counter() - started) / 20))
    return rows


def prescribed_seconds() -> float:
    """1000 steps of a heaving and pitching NACA 0018 (100 panels) in a uniform stream."""
    motion = HarmonicMotion(1.0, 0.0, heave_amplitude=0.25, pitch_amplitude=0.35, frequency=2.0)
    started = time.perf_counter()
    simulate_prescribed(geometry.naca_symmetric(0.18, 100), motion, 50.0, 0.05)
    return time.perf_counter() - started


def main() -> None:
    warm = _warm_up()
    print(f"numba warm-up (compile or cache load): {warm:.2f} s")
    runs = trajectory_seconds()
    print(
        f"\n100 s free-swimming trajectory (1000 steps of 0.1 s, {DEFAULT_PANELS} panels, "
        "full wake)"
    )
    print(f"  seconds: {', '.join(f'{r:.3f}' for r in runs)}  (best {min(runs):.3f}; paper 329 s)")
    print("\nseconds per step against wake size M and panel count N")
    print(f"  {'N':>5} {'M':>6} {'ms/step':>9}")
    for panels in (100, 200):
        for size, seconds in step_cost(panels, (0, 250, 500, 1000)):
            print(f"  {panels:>5} {size:>6} {1e3 * seconds:>9.3f}")
    print(
        f"\nprescribed heave + pitch, NACA 0018, 100 panels, 1000 steps: "
        f"{prescribed_seconds():.3f} s"
    )


if __name__ == "__main__":
    main()
