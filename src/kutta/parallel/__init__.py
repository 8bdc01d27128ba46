"""Parallel and distributed execution of rollouts and simulations.

An :class:`Executor` maps a picklable function over a list of items and returns the
results in the order of the items, whatever runs them: this process, a local process
pool using every core, or a Ray cluster. Workers that die have their items retried
elsewhere; an item that keeps failing is reported with its error.
"""

from kutta.parallel.executors import (
    BACKENDS,
    Executor,
    InProcessExecutor,
    ProcessPoolExecutor,
    WorkerError,
)
from kutta.parallel.factory import make_executor

__all__ = [
    "BACKENDS",
    "Executor",
    "InProcessExecutor",
    "ProcessPoolExecutor",
    "WorkerError",
    "make_executor",
]
