"""Choosing an executor by name: in-process, a local process pool, or a Ray cluster."""

from __future__ import annotations

import os
from collections.abc import Callable

from kutta import checks
from kutta.errors import ParameterError
from kutta.parallel.executors import (
    BACKENDS,
    DEFAULT_RETRIES,
    Executor,
    InProcessExecutor,
    ProcessPoolExecutor,
)


def make_executor(
    backend: str = "auto",
    workers: int | None = None,
    address: str | None = None,
    retries: int = DEFAULT_RETRIES,
    warm_up: Callable[[], object] | None = None,
) -> Executor:
    """The executor called ``backend``.

    Args:
        backend: ``"auto"`` (a process pool when more than one worker is available,
            else in-process), ``"inprocess"``, ``"process"`` or ``"ray"``.
        workers: parallel workers; every core by default (``os.cpu_count()``).
        address: Ray only: the address of a running cluster (``ray start --head``);
            a local cluster of ``workers`` CPUs is started when omitted.
        retries: attempts after the first for an item whose worker died or that raised.
        warm_up: called once in each new pool worker (e.g. to load compiled kernels), so
            that no item pays for it.
    """
    if backend not in BACKENDS:
        raise ParameterError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if address is not None and backend != "ray":
        raise ParameterError(f"--address only applies to the ray backend, not {backend!r}")
    count = checks.positive_int("workers", workers) if workers is not None else os.cpu_count() or 1
    if backend == "ray":
        from kutta.parallel.ray_executor import RayExecutor

        return RayExecutor(workers=count, address=address, retries=retries, warm_up=warm_up)
    if backend == "process" or (backend == "auto" and count > 1):
        return ProcessPoolExecutor(count, retries, warm_up)
    return InProcessExecutor(retries)
