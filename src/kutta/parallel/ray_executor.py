"""The Ray backend (``pip install kutta[ray]``): a local or remote Ray cluster.

Each item is a Ray task with one CPU. Ray retries a task whose worker process died
(``max_retries``) and, with ``retry_exceptions``, one that raised; after that the item is
reported as a :class:`~kutta.parallel.executors.WorkerError`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, TypeVar

from kutta import checks
from kutta.errors import ParameterError
from kutta.parallel.executors import (
    Executor,
    OnDone,
    WorkerError,
    checked_retries,
    failure_message,
)
from kutta.parallel.schedule import Schedule
from kutta.parallel.threads import THREAD_VARIABLES

T = TypeVar("T")
R = TypeVar("R")


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise ParameterError(
            "the ray backend needs Ray: install it with `pip install kutta[ray]`"
        ) from None
    return ray


class RayExecutor(Executor):
    """Runs items as Ray tasks on a cluster (started locally unless ``address`` is given)."""

    def __init__(
        self,
        workers: int,
        address: str | None = None,
        retries: int = 2,
        warm_up: Callable[[], object] | None = None,
    ) -> None:
        self.workers = checks.positive_int("workers", workers)
        self.warm_up = warm_up
        self.retries = checked_retries(retries)
        self._ray = _import_ray()
        self._started_here = False
        if not self._ray.is_initialized():
            runtime_env = {"env_vars": dict.fromkeys(THREAD_VARIABLES, "1")}
            if address is None:
                self._ray.init(
                    num_cpus=self.workers,
                    include_dashboard=False,
                    runtime_env=runtime_env,
                    log_to_driver=False,
                )
            else:
                self._ray.init(address=address, runtime_env=runtime_env, log_to_driver=False)
            self._started_here = True
        self._remote = self._ray.remote(
            num_cpus=1, max_retries=self.retries, retry_exceptions=True
        )(_call)

    def map_scheduled(
        self,
        function: Callable[[T], R],
        items: Sequence[T],
        after: Sequence[Sequence[int]] | None = None,
        cost: Sequence[float] | None = None,
        on_done: OnDone | None = None,
    ) -> list[R]:
        schedule = Schedule(len(items), after, cost, on_done)
        running: dict[Any, int] = {}
        while not schedule.finished:
            while schedule.has_ready() and len(running) < self.workers:
                index = schedule.pop()
                running[self._remote.remote(function, items[index], self.warm_up)] = index
            (reference,), _ = self._ray.wait(list(running), num_returns=1)
            index = running.pop(reference)
            try:
                result = self._ray.get(reference)
            except Exception as error:  # Ray wraps worker deaths and task errors
                for pending in running:
                    self._ray.cancel(pending)
                cause = getattr(error, "cause", None)  # RayTaskError wraps the task's own error
                original = cause if isinstance(cause, BaseException) else error
                if isinstance(original, ParameterError):
                    raise original from error
                raise WorkerError(failure_message(index, self.retries + 1, original)) from error
            schedule.finish(index, result)
        return schedule.results()

    def close(self) -> None:
        if self._started_here and self._ray.is_initialized():
            self._ray.shutdown()
            self._started_here = False


#: Whether this Ray worker process has run its warm-up.
_warmed = False


def _call(function: Callable[[Any], Any], item: Any, warm_up: Callable[[], object] | None) -> Any:
    """Run one item inside a Ray worker with one compute thread (warmed up once)."""
    global _warmed
    from kutta.parallel.threads import pin_worker_threads

    pin_worker_threads()
    if warm_up is not None and not _warmed:
        warm_up()
        _warmed = True
    return function(item)
