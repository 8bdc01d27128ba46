"""Functions the executor tests run in worker processes (importable by name)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from kutta.errors import ParameterError, SimulationError


def seeded_draws(seed: int) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=5)


def die_once(item: tuple[int, str]) -> int:
    """Kill the worker process the first time item 2 runs (a marker file remembers)."""
    value, marker = item
    if value == 2 and not Path(marker).exists():
        Path(marker).write_text("died")
        os._exit(1)
    return value * 10


def fail_in_simulation(value: int) -> int:
    if value == 1:
        raise SimulationError("residual 1e-3 over tolerance at step 17")
    return value


def refuse_input(value: int) -> int:
    if value == 1:
        raise ParameterError("u_target must lie within [0, 10.0], got -1.0")
    return value


def log_start_and_finish(item: tuple[int, str, float]) -> int:
    """Append ``start i`` and ``end i`` to a log file around a sleep of ``item[2]`` s."""
    import time

    index, log, seconds = item
    with open(log, "a", encoding="utf-8") as handle:
        handle.write(f"start {index}\n")
    time.sleep(seconds)
    with open(log, "a", encoding="utf-8") as handle:
        handle.write(f"end {index}\n")
    return index


def sleep_and_report_pid(seconds: float) -> int:
    import time

    time.sleep(seconds)
    return os.getpid()
