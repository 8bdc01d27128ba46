"""Parallel and distributed execution of rollouts and simulations.

An :class:`Executor` maps a picklable function over a list of items and returns the
results in the order of the items, whatever runs them: this process, a local process
pool using every core, or a Ray cluster. Workers that die have their items retried
elsewhere; an item that keeps failing is reported with its error.
:meth:`Executor.map_scheduled` adds dependencies between items and starts the longest
ready item first (:class:`Schedule`).
"""

from kutta.parallel.executors import (
    BACKENDS,
    Executor,
    InProcessExecutor,
    ProcessPoolExecutor,
    WorkerError,
)
from kutta.parallel.factory import make_executor
from kutta.parallel.schedule import Schedule

__all__ = [
    "BACKENDS",
    "Executor",
    "InProcessExecutor",
    "ProcessPoolExecutor",
    "Schedule",
    "WorkerError",
    "make_executor",
]
