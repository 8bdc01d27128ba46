"""Where the time of one surrogate DPG run goes (performance issue), and its end-to-end time.

Runs the paper's surrogate stage (``kutta train surrogate-dpg`` on the fitted low-speed
surrogate, its deterministic evaluations at u_t = 0.8 and 2.5 every 10 iterations, CSV,
TensorBoard and checkpoints included) for ``--iterations`` iterations in this process (one
core) under cProfile, and prints the wall time and the share of the main parts: rollouts,
DPG updates (critic and actor fits, targets), evaluations, checkpoints and logging.

Run: ``.venv/bin/python benchmarks/profile_surrogate_run.py --iterations 300 [--precision
float64]`` (the default is the trainer's, float32); with ``--no-profile`` it only measures
the wall time (for the full 3000).
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import pstats
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe
from kutta.agents.config import load_config
from kutta.agents.dpg import DPGSettings
from kutta.agents.trainer import train

ROOT = Path(__file__).resolve().parents[1]

#: (label, file, function) of the parts reported: cumulative time of that function.
PARTS = (
    ("rollouts and evaluations (compiled loop)", "agents/rollout.py", "sleigh_rollout"),
    ("DPG updates", "agents/dpg.py", "update"),
    ("  critic and actor fits", "agents/fitting.py", "fit"),
    ("  critic targets, eq. (15)", "agents/dpg.py", "critic_targets"),
    ("  actor targets, eq. (16)", "agents/dpg.py", "actor_targets"),
    ("  sampling the buffer", "agents/buffer.py", "batch"),
    ("checkpoints", "agents/trainer.py", "save"),
    ("TensorBoard", "torch/utils/tensorboard/writer.py", "add_scalar"),
    ("metrics.csv", "kutta/fileio.py", "append_text"),
    ("pre-training", "agents/trainer.py", "_pretrain_stage"),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=300)
    parser.add_argument("--precision", default=DPGSettings().precision)
    parser.add_argument("--no-profile", action="store_true")
    args = parser.parse_args()
    base = load_config("surrogate-dpg")
    config = dataclasses.replace(
        base,
        iterations=args.iterations,
        progress_bar=False,
        environment=dataclasses.replace(
            base.environment,
            sleigh_params=str(ROOT / "configs" / "surrogates" / "kutta-low-speed.toml"),
        ),
        dpg=dataclasses.replace(base.dpg, precision=args.precision),
    )
    print(describe())
    with tempfile.TemporaryDirectory() as directory:
        run = Path(directory) / "run"
        started = time.perf_counter()
        if args.no_profile:
            train(config, run)
        else:
            profile = cProfile.Profile()
            profile.runcall(train, config, run)
        wall = time.perf_counter() - started
    print(f"{args.iterations} iterations ({args.precision}): {wall:.1f} s wall, one core")
    if args.no_profile:
        return
    stats = pstats.Stats(profile)
    total = max(v[3] for v in stats.stats.values())  # type: ignore[attr-defined]
    for label, file, name in PARTS:
        seconds = sum(
            v[3]
            for (path, _, function), v in stats.stats.items()  # type: ignore[attr-defined]
            if function == name and path.endswith(file)
        )
        print(f"{label:<40} {seconds:8.1f} s  {100 * seconds / total:5.1f} %")


if __name__ == "__main__":
    main()
