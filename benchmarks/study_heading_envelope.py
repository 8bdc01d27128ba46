"""The swimmer's heading swing at a given speed under |tau| <= 4 (the controller issue's
heading bar, docs/rl.md "The heading bar and what the torque limit allows").

A controller at constant heading swims by swinging its yaw, so its mean |theta_e| cannot
fall below the swing its speed needs. This study measures that swing on the swimmer itself
(the defaults of ``SwimmerParams``, the default geometry, the 0.1 s control interval of
``kutta/Swimmer-v0``) for the two extreme families of periodic gaits a torque limit allows:
square waves (bang-bang, the fastest reversal of the yaw rate) and sine waves, each over
stroke frequencies and amplitudes up to the limit, held over each control interval as the
environment holds an action. Each gait runs from rest for ``LIMIT_CYCLE_DURATION``; over its
last ``LIMIT_CYCLE_WINDOW`` it has a mean speed u0 and a swing: the mean |theta - theta_m|,
where theta_m is the median heading, which is the mean |theta_e| the gait would score with
a perfect constant trim of its heading (no controller at constant heading can do better
with that gait). Where two neighbouring amplitudes of one (family, frequency) straddle a
target speed, the amplitude between them is bisected until a gait swims within 2 % of it;
a bracket that closes without one is a jump between two branches of limit cycles (the
swimmer has a slow and a fast one), and that curve has no gait at that speed.

With ``--optimise U_T ...`` it then starts from the best square gait at each of those targets
and lets Powell's method choose the torque held in every control interval of its half stroke
(bounded to the torque limit, the other half the negative), for the least swing at a speed
within 2 % of the target: a wider family than the two waves, at one stroke rate.

Run: ``.venv/bin/python benchmarks/study_heading_envelope.py --cache
runs/heading-envelope.json --optimise 1.0 1.5`` (about 28 min on 2 cores for the scan and the
brackets, which the cache keeps, and 25 min for the two optimisations).
Not a speed benchmark: ``./dev bench`` does not run it.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe
from kutta.analysis import LIMIT_CYCLE_DURATION, LIMIT_CYCLE_WINDOW
from kutta.fileio import write_json
from kutta.panel.swimmer import Swimmer

TORQUE_LIMIT = 4.0  # tau_m of kutta/Swimmer-v0
CONTROL_DT = 0.1  # [s], the environment's control interval
HEADING_BAR = 0.2  # [rad], the controller issue's bar for mean |theta_e|
TARGETS = (0.5, 1.0, 1.5, 2.0, 2.5)  # [BL/s], the constant-heading grid's targets
SPEED_TOLERANCE = 0.02  # a gait "swims at u_t" when |u0 - u_t| <= this times u_t
MAX_BISECTIONS = 7  # amplitude halvings of a bracket before it counts as a jump

#: One gait: (family, frequency [rad/s], amplitude, u0 [BL/s], swing [rad], drift [rad/s]).
Gait = tuple[str, float, float, float, float, float]


def swim(torques: np.ndarray) -> tuple[float, float, float]:
    """(u0, swing, drift) of the swimmer from rest holding ``torques`` (P,) over consecutive
    control intervals, repeated, for LIMIT_CYCLE_DURATION: u0 and the swing over the last
    LIMIT_CYCLE_WINDOW; drift [rad/s] is the window's mean yaw rate, which the swing leaves
    out (a symmetric gait's is 0 up to the transient)."""
    swimmer = Swimmer(control_dt=CONTROL_DT)
    steps = round(LIMIT_CYCLE_DURATION / CONTROL_DT)
    keep = round(LIMIT_CYCLE_WINDOW / CONTROL_DT)
    u = np.empty(keep)
    theta = np.empty(keep)
    for k in range(steps):
        swimmer.step(float(torques[k % torques.size]))
        if k >= steps - keep:
            u[k - steps + keep], theta[k - steps + keep] = swimmer.u, swimmer.theta
    t = np.arange(keep) * CONTROL_DT
    drift = float(np.polyfit(t, theta, 1)[0])
    trimmed = theta - drift * t
    return float(np.mean(u)), float(np.mean(np.abs(trimmed - np.median(trimmed)))), drift


def gait(case: tuple[str, float, float]) -> Gait:
    """One gait from rest on the swimmer (:func:`swim`), its torque sampled mid-interval
    (so that an even number of intervals per stroke gives odd half-waves)."""
    family, frequency, amplitude = case
    steps = round(LIMIT_CYCLE_DURATION / CONTROL_DT)
    wave = np.sin(frequency * (np.arange(steps) + 0.5) * CONTROL_DT)
    torques = amplitude * (np.where(wave >= 0.0, 1.0, -1.0) if family == "square" else wave)
    return family, frequency, amplitude, *swim(torques)


def held_wave(half: np.ndarray) -> tuple[float, float]:
    """(u0, swing) of the stroke that holds ``half`` (K,) over K control intervals and then
    -half over the next K, repeated from rest (:func:`swim`)."""
    u0, swing, _ = swim(np.concatenate([half, -half]))
    return u0, swing


def optimise(case: tuple[float, Gait, int]) -> tuple[float, Gait, float, float, np.ndarray]:
    """The least swing at ``target`` over every held waveform of the square gait's stroke.

    ``case`` is (target, a square gait of the scan or a bracket that swims at it, function
    evaluations). Powell's method, bounded to |tau| <= TORQUE_LIMIT, varies the torque held
    in each control interval of the half stroke (the other half is its negative, so the gait
    stays symmetric), from the square gait; a stroke off the target speed by more than
    SPEED_TOLERANCE is penalised. Returns (target, start, u0, swing, half) of the best
    waveform that swims at the target.
    """
    from scipy.optimize import minimize

    target, start, evaluations = case
    size = round(math.pi / (start[1] * CONTROL_DT))  # half a stroke, in control intervals
    best = (start[3], start[4], np.full(size, start[2]))

    def objective(x: np.ndarray) -> float:
        nonlocal best
        half = np.clip(x, -TORQUE_LIMIT, TORQUE_LIMIT)
        u0, swing = held_wave(half)
        miss = abs(u0 - target) / target
        if miss <= SPEED_TOLERANCE and swing < best[1]:
            best = (u0, swing, half.copy())
        return swing + 5.0 * max(0.0, miss - SPEED_TOLERANCE)

    minimize(
        objective,
        np.full(size, start[2]),
        method="Powell",
        bounds=[(-TORQUE_LIMIT, TORQUE_LIMIT)] * size,
        options={"maxfev": evaluations, "xtol": 1e-2, "ftol": 1e-4},
    )
    return target, start, best[0], best[1], best[2]


def _key(case: tuple[str, float, float]) -> str:
    """The cache key of a gait (family, frequency, amplitude)."""
    return "{}|{!r}|{!r}".format(*case)


def refine(
    case: tuple[Gait, Gait, float, dict[str, Gait]],
) -> tuple[Gait | None, list[Gait]]:
    """Bisect the amplitude between two gaits of one (family, frequency) whose speeds bracket
    ``target`` until a gait swims at it (within SPEED_TOLERANCE); None when the bracket
    closes without one: the speed jumps there (two branches of limit cycles), and no gait of
    this curve swims at the target. ``case`` is (low, high, target, known gaits by key);
    returns the result and every gait it ran."""
    low, high, target, known = case
    ran = []
    for _ in range(MAX_BISECTIONS):
        amplitude = (low[0], low[1], 0.5 * (low[2] + high[2]))
        middle = known.get(_key(amplitude)) or gait(amplitude)
        ran.append(middle)
        if abs(middle[3] - target) <= SPEED_TOLERANCE * target:
            return middle, ran
        if (middle[3] < target) == (low[3] < target):
            low = middle
        else:
            high = middle
    return None, ran


def brackets(rows: list[Gait], target: float) -> list[tuple[Gait, Gait, float]]:
    """Neighbouring amplitudes of each (family, frequency) whose speeds straddle ``target``."""
    found = []
    for family, frequency in sorted({(r[0], r[1]) for r in rows}):
        curve = sorted((r for r in rows if r[:2] == (family, frequency)), key=lambda r: r[2])
        for low, high in itertools.pairwise(curve):
            if (low[3] - target) * (high[3] - target) < 0:
                found.append((low, high, target))
    return found


def load_cache(cache: Path | None) -> dict[str, Gait]:
    """The gaits of earlier runs by key (empty without a cache file)."""
    if cache is None or not cache.is_file():
        return {}
    return {key: tuple(value) for key, value in json.loads(cache.read_text()).items()}  # type: ignore[misc]


def cached_map(
    pool: ProcessPoolExecutor, cases: list[tuple[str, float, float]], known: dict[str, Gait]
) -> list[Gait]:
    """gait() of every case, taking the ``known`` ones and adding the others to it."""
    missing = [case for case in cases if _key(case) not in known]
    for case, row in zip(missing, pool.map(gait, missing), strict=True):
        known[_key(case)] = row
    return [known[_key(case)] for case in cases]


def print_gaits(rows: list[Gait]) -> None:
    print("\n| family | f [rad/s] | A | u0 [BL/s] | swing [rad] | u0 / swing | drift [rad/s] |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for family, frequency, amplitude, u0, swing, drift in rows:
        ratio = u0 / swing if swing > 0 else math.inf
        cells = f"{frequency:.3g} | {amplitude:.4g} | {u0:.3f} | {swing:.3f} | {ratio:.2f}"
        print(f"| {family} | {cells} | {drift:+.4f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--strokes",
        nargs="+",
        type=int,
        default=[6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 32, 40, 62],
        help="control intervals per stroke period (even: the held torque is antisymmetric)",
    )
    parser.add_argument(
        "--amplitudes",
        nargs="+",
        type=float,
        default=[0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0],
    )
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--cache", type=Path, help="JSON file of finished gaits, read and extended")
    parser.add_argument(
        "--optimise",
        nargs="*",
        type=float,
        default=[],
        metavar="U_T",
        help="targets at which to optimise the held waveform of the best square gait",
    )
    parser.add_argument("--evaluations", type=int, default=300, help="per optimised target")
    args = parser.parse_args()
    if max(args.amplitudes) > TORQUE_LIMIT or min(args.amplitudes) <= 0:
        parser.error(f"amplitudes must lie in (0, {TORQUE_LIMIT}]")
    if any(steps < 2 or steps % 2 for steps in args.strokes):
        parser.error("strokes must be even numbers of control intervals, at least 2")
    frequencies = [2.0 * math.pi / (steps * CONTROL_DT) for steps in args.strokes]
    cases = [
        (family, frequency, amplitude)
        for family in ("square", "sine")
        for frequency in frequencies
        for amplitude in sorted(args.amplitudes)
    ]
    start = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        known = load_cache(args.cache)
        rows = cached_map(pool, cases, known)
        straddles = [case for target in TARGETS for case in brackets(rows, target)]
        results = list(pool.map(refine, [(*case, known) for case in straddles]))
        refined = [result for result, _ in results]
        for _, ran in results:
            known.update((_key(row[:3]), row) for row in ran)  # type: ignore[arg-type]
        if args.cache is not None:
            write_json(args.cache, known)
    print(
        f"# {describe()}; {len(rows)} gaits and {len(straddles)} brackets refined "
        f"in {time.perf_counter() - start:.0f} s"
    )
    print_gaits(rows)
    tolerance = f"{SPEED_TOLERANCE:.0%}"
    print(f"\nAt each target, the gaits of the scan or of a refined bracket within {tolerance}")
    print("of u_t, the least swing first; brackets that closed across a jump are 'jumps':")
    print("\n| u_t [BL/s] | least swing [rad] | gait (family, f, A, u0) | next | jumps | bar |")
    print("|---:|---:|---|---|---:|---|")
    squares: dict[float, Gait | None] = {}
    for target in TARGETS:
        near = [r for r in rows if abs(r[3] - target) <= SPEED_TOLERANCE * target]
        near += [r for (_, _, t), r in zip(straddles, refined, strict=True) if t == target and r]
        jumps = sum(
            1 for (_, _, t), r in zip(straddles, refined, strict=True) if t == target and r is None
        )
        if not near:
            print(f"| {target:g} | none swims at it | | | {jumps} | |")
            continue
        near.sort(key=lambda r: r[4])
        squares[target] = next((r for r in near if r[0] == "square"), None)
        label = [f"{r[0]}, {r[1]:.3g} rad/s, A = {r[2]:.3g}, u0 = {r[3]:.3f}" for r in near[:2]]
        following = f"{near[1][4]:.3f} ({label[1]})" if len(near) > 1 else ""
        verdict = "reachable" if near[0][4] <= HEADING_BAR else "above the bar"
        print(f"| {target:g} | {near[0][4]:.3f} | {label[0]} | {following} | {jumps} | {verdict} |")

    cases = [(t, start, args.evaluations) for t in args.optimise if (start := squares.get(t))]
    if not cases:
        return
    with ProcessPoolExecutor(args.workers) as pool:
        found = list(pool.map(optimise, cases))
    print("\nThe held waveform of the best square gait's stroke, optimised (Powell):")
    print("\n| u_t | start: square | u0, swing | optimised u0, swing | half stroke [torque] |")
    print("|---:|---|---|---|---|")
    for target, start, u0, swing, half in found:
        gait_cells = f"{start[1]:.3g} rad/s, A = {start[2]:.3g} | {start[3]:.3f}, {start[4]:.3f}"
        held = ", ".join(f"{value:.2f}" for value in half)
        print(f"| {target:g} | {gait_cells} | {u0:.3f}, {swing:.3f} | {held} |")


if __name__ == "__main__":
    main()
