"""One compute thread per worker: BLAS, OpenMP, numba and torch pinned before they start."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator

#: Environment variables that cap the thread pools of numpy's BLAS, OpenMP, MKL and numba.
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMBA_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
)


@contextlib.contextmanager
def single_threaded_environment() -> Iterator[None]:
    """Set the thread variables to 1 while workers are started (they inherit them)."""
    saved = {name: os.environ.get(name) for name in THREAD_VARIABLES}
    os.environ.update({name: "1" for name in THREAD_VARIABLES})
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def pin_worker_threads() -> None:
    """Initializer of a worker process: one thread for every library that has a pool.

    The variables cover libraries imported later (torch reads ``OMP_NUM_THREADS`` when
    it starts); a torch that is already imported is told directly.
    """
    os.environ.update({name: "1" for name in THREAD_VARIABLES})
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)
