"""Path tracking of published policies on the swimmer, with and without the speed loop.

``--heading-gain k_h`` adds the tracker's heading trim (deviations 49) to every run.

For each policy folder given (e.g. ``policies/full/improved-transfer-low-s0``), each of the
five built-in paths (default speeds) and each speed gain, runs ``kutta track`` on the
swimmer for ``--max-seconds`` and prints, per path, the median [range] over the policies of
the mean cross-track error above the ideal pursuer's (the pursuit-geometry floor) and of
the progress speed against u_ref (mean v_p over mean u_ref, minus 1), with the mean boost
the speed loop asked for. The controller issue's bars: within 0.3 BL of the floor, and
progress within 10 % of u_ref.

Run: ``.venv/bin/python benchmarks/study_tracking.py policies/full/improved-transfer-low-s*
--gains 0 0.1 --out runs/tracking-study`` (about 2 min per gain for three policies on 2
cores). Each run's folder is ``OUT/k<gain>/<policy>/<path>``; finished ones are reused.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe
from kutta.experiments.report import relative_progress_speed
from kutta.experiments.track_checkpoint import TRACKING_PATHS, TrackingSettings, track_to_directory


def run(case: tuple[str, str, float, float, str, float]) -> dict[str, float]:
    """One tracking run; its metrics (read back when it finished earlier)."""
    policy, path, gain, seconds, out, heading_gain = case
    metrics_file = Path(out) / "metrics.json"
    if not metrics_file.is_file():
        settings = TrackingSettings(
            "swimmer", max_seconds=seconds, speed_gain=gain, heading_gain=heading_gain
        )
        track_to_directory(policy, path, Path(out), None, settings)
    metrics: dict[str, float] = json.loads(metrics_file.read_text())["metrics"]
    return metrics


def summary(values: list[float], percent: bool = False) -> str:
    scale, unit, digits = (100.0, " %", 0) if percent else (1.0, "", 2)
    median, low, high = (scale * f(values) for f in (np.median, np.min, np.max))
    return f"{median:+.{digits}f}{unit} [{low:+.{digits}f}, {high:+.{digits}f}]"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policies", nargs="+", type=Path)
    parser.add_argument("--gains", nargs="+", type=float, default=[0.0, 0.1])
    parser.add_argument("--heading-gain", type=float, default=0.0)
    parser.add_argument("--max-seconds", type=float, default=300.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("runs/tracking-study"))
    args = parser.parse_args()
    paths = list(TRACKING_PATHS)
    trim = f"-h{args.heading_gain:g}" if args.heading_gain > 0 else ""
    cases = [
        (
            str(policy),
            path,
            gain,
            args.max_seconds,
            str(args.out / f"k{gain:g}{trim}" / policy.name / path),
            args.heading_gain,
        )
        for gain in args.gains
        for policy in args.policies
        for path in paths
    ]
    print(describe())
    started = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(run, cases))
    elapsed = time.perf_counter() - started
    print(f"{len(cases)} runs of up to {args.max_seconds:g} s in {elapsed:.0f} s")
    print(f"heading gain k_h = {args.heading_gain:g} / s")
    print(
        "| k [1/s] | path | above the floor [BL] (each policy) | progress vs u_ref "
        "| mean boost [BL/s] |"
    )
    print("|---|---|---|---|---|")
    for gain in args.gains:
        for path in paths:
            chosen = [
                m
                for (_, p, g, *_), m in zip(cases, results, strict=True)
                if p == path and g == gain
            ]
            above = [m["mean_cross_track"] - m["ideal_mean_cross_track"] for m in chosen]
            progress = [relative_progress_speed(m) for m in chosen]
            boost = [m.get("mean_speed_boost", 0.0) for m in chosen]
            each = " / ".join(f"{a:+.2f}" for a in above)
            print(
                f"| {gain:g} | {path} | {summary(above)} ({each}) | {summary(progress, True)} | "
                f"{float(np.median(boost)):.2f} |"
            )


if __name__ == "__main__":
    main()
