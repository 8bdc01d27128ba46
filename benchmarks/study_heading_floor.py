"""How little the free swimmer's heading can swing at a given speed (the controller issue's bar).

The issue asks for a steady speed within 5 % of u_t with a mean |theta_e| <= 0.2 rad at
constant heading, for u_t from 0.5 to 2.5 BL/s, with |tau| <= tau_m = 4. The swimmer, like
the sleigh (docs/rl.md, "The heading bar and what the torque limit allows"), gets its thrust
from yaw swing, so a speed costs some heading swing. This study scans two families of
open-loop periodic gaits on the swimmer the environments use (`kutta/Swimmer-v0`'s
converged swimmer, 0.1 s control steps, the torque held over each step):

- sine gaits tau = A sin(w t), and
- square waves tau = A sign(sin(w t)) (for A = 4 the bang-bang gait, the fastest turning a
  torque limit allows),

over amplitudes A and stroke frequencies w, from rest for ``--seconds`` (100 s, as the
evaluation grid), and measures over the last ``--window`` seconds (50 s, as the grid) the mean
u and the mean |theta - its linear fit| (the swing about the drifting mean heading, which a
controller could hold at no cost: a floor, generous to the gait). For each target it prints
the smallest swing of any gait whose mean u is within 5 % of u_t.

The gaits are open loop, so this bounds the two families, not every policy; a closed-loop
policy is compared against it in docs/rl.md.

Run: ``.venv/bin/python benchmarks/study_heading_floor.py [--workers 2] [--out DIR]``
(about 6 min on 2 cores); ``--quick`` scans a coarse grid in about a minute. Writes
``gaits.csv``, ``floor.md`` and ``floor.png`` to ``--out`` if given.
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe
from kutta.agents.config import load_config
from kutta.fileio import write_text

TORQUE_LIMIT = 4.0
TARGETS = (0.5, 1.0, 1.5, 2.0, 2.5)
#: The issue's bars: speed within this fraction of u_t, mean |theta_e| below HEADING_BAR.
SPEED_TOLERANCE = 0.05
HEADING_BAR = 0.2


def gait(case: tuple[str, float, float, float, float]) -> dict[str, float | str]:
    """One gait from rest on the environments' swimmer: its mean u and heading swing."""
    shape, amplitude, frequency, seconds, window = case
    environment = load_config("transfer").environment.spec()
    backend = environment.make_backend(1)
    backend.reset(np.zeros((1, 5)))
    dt = environment.task.dt
    steps = round(seconds / dt)
    kinematics = np.zeros((steps + 1, 5))
    kinematics[0] = backend.kinematics()[0]
    for k in range(steps):
        wave = math.sin(frequency * k * dt)
        tau = amplitude * (math.copysign(1.0, wave) if shape == "square" else wave)
        backend.step(np.array([tau]))
        kinematics[k + 1] = backend.kinematics()[0]
    times = np.arange(steps + 1) * dt
    keep = times >= seconds - window
    heading = kinematics[keep, 4]
    trend = np.polyval(np.polyfit(times[keep], heading, 1), times[keep])
    return {
        "shape": shape,
        "amplitude": amplitude,
        "frequency": frequency,
        "u": float(np.mean(kinematics[keep, 0])),
        "swing": float(np.mean(np.abs(heading - trend))),
        "drift": float(abs(heading[-1] - heading[0]) / window),
    }


def floor(rows: list[dict[str, float | str]], target: float) -> dict[str, float | str] | None:
    """The gait of least swing whose mean u is within SPEED_TOLERANCE of ``target``."""
    near = [r for r in rows if abs(float(r["u"]) / target - 1.0) <= SPEED_TOLERANCE]
    return min(near, key=lambda r: float(r["swing"])) if near else None


def table(rows: list[dict[str, float | str]]) -> str:
    lines = [
        "| u_t [BL/s] | gaits within 5 % | least mean swing [rad] | its gait | bar 0.2 rad |",
        "|---|---|---|---|---|",
    ]
    for target in TARGETS:
        count = sum(abs(float(r["u"]) / target - 1.0) <= SPEED_TOLERANCE for r in rows)
        best = floor(rows, target)
        if best is None:
            lines.append(f"| {target:g} | 0 | - | - | - |")
            continue
        swing = float(best["swing"])
        label = (
            f"{best['shape']}, A = {float(best['amplitude']):g}, "
            f"w = {float(best['frequency']):g} rad/s (u = {float(best['u']):.3f})"
        )
        reachable = "reachable" if swing <= HEADING_BAR else "not reachable"
        lines.append(f"| {target:g} | {count} | {swing:.3f} | {label} | {reachable} |")
    return "\n".join(lines) + "\n"


def figure(rows: list[dict[str, float | str]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for shape, marker in (("sine", "o"), ("square", "s")):
        chosen = [r for r in rows if r["shape"] == shape]
        ax.scatter(
            [float(r["u"]) for r in chosen],
            [float(r["swing"]) for r in chosen],
            s=10,
            marker=marker,
            label=f"{shape} gaits",
            alpha=0.6,
        )
    for target in TARGETS:
        ax.axvspan(target * (1 - SPEED_TOLERANCE), target * (1 + SPEED_TOLERANCE), alpha=0.15)
    ax.axhline(HEADING_BAR, color="k", linestyle="--", linewidth=1, label="bar (0.2 rad)")
    ax.set_xlabel("mean u over the window [BL/s]")
    ax.set_ylabel("mean |theta - linear fit| [rad]")
    ax.set_title("Heading swing of open-loop gaits on the swimmer (|tau| <= 4)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=100.0)
    parser.add_argument("--window", type=float, default=50.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--quick", action="store_true", help="a coarse grid (about a minute)")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    if args.quick:
        amplitudes = np.array([1.0, 2.0, 3.0, 4.0])
        frequencies = np.arange(1.0, 10.01, 1.5)
    else:
        amplitudes = np.arange(1.0, TORQUE_LIMIT + 1e-9, 0.25)
        frequencies = np.arange(1.0, 10.01, 0.5)
    cases = [
        (shape, float(a), float(w), args.seconds, args.window)
        for shape in ("sine", "square")
        for a in amplitudes
        for w in frequencies
    ]
    print(describe())
    print(f"{len(cases)} gaits of {args.seconds:g} s on {args.workers} worker(s)")
    started = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(gait, cases, chunksize=4))
    print(f"{time.perf_counter() - started:.0f} s")
    text = table(rows)
    print(text)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        stream = io.StringIO()
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
        write_text(args.out / "gaits.csv", stream.getvalue())
        write_text(args.out / "floor.md", text)
        figure(rows, args.out / "floor.png")


if __name__ == "__main__":
    main()
