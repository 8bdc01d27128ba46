"""Executors: in-process, a local process pool, and Ray (an optional extra)."""

from __future__ import annotations

import abc
import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent import futures
from concurrent.futures.process import BrokenProcessPool
from typing import Any, TypeVar

from kutta import checks
from kutta.errors import KuttaError, ParameterError
from kutta.parallel.threads import pin_worker_threads, single_threaded_environment

T = TypeVar("T")
R = TypeVar("R")

#: Names accepted by :func:`make_executor`.
BACKENDS = ("auto", "inprocess", "process", "ray")
#: Times an item is retried after its worker died or it raised, before it is reported.
DEFAULT_RETRIES = 2


class WorkerError(KuttaError, RuntimeError):
    """An item failed on every attempt; the message names the item and the last error."""


class Executor(abc.ABC):
    """Maps a function over items, returning results in the items' order."""

    #: Number of items that run at the same time.
    workers: int = 1

    @abc.abstractmethod
    def map(self, function: Callable[[T], R], items: Sequence[T]) -> list[R]:
        """``[function(item) for item in items]``, computed by this executor's workers."""

    def close(self) -> None:  # noqa: B027 - most executors hold nothing to release
        """Release the workers (idempotent)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()


class InProcessExecutor(Executor):
    """Runs every item in this process, in order (the default for one worker)."""

    def __init__(self, retries: int = DEFAULT_RETRIES) -> None:
        self.retries = checked_retries(retries)
        self.workers = 1

    def map(self, function: Callable[[T], R], items: Sequence[T]) -> list[R]:
        results: list[R] = []
        for index, item in enumerate(items):
            for attempt in range(self.retries + 1):
                try:
                    results.append(function(item))
                    break
                except ParameterError:
                    raise  # refused input fails the same way every time: report it as it is
                except KuttaError as error:
                    if attempt == self.retries:
                        raise WorkerError(failure_message(index, attempt + 1, error)) from error
        return results


class ProcessPoolExecutor(Executor):
    """A pool of ``workers`` local processes, each with one compute thread.

    Workers are started with the ``spawn`` method and live as long as the executor, so
    their start-up (importing kutta, loading compiled kernels) is paid once. When a
    worker dies mid-item the pool is rebuilt and only the unfinished items run again;
    finished results are kept.
    """

    def __init__(
        self,
        workers: int | None = None,
        retries: int = DEFAULT_RETRIES,
        warm_up: Callable[[], object] | None = None,
    ) -> None:
        count = os.cpu_count() or 1 if workers is None else workers
        self.workers = checks.positive_int("workers", count)
        self.retries = checked_retries(retries)
        self.warm_up = warm_up
        self._pool: futures.ProcessPoolExecutor | None = None

    def _ensure_pool(self) -> futures.ProcessPoolExecutor:
        if self._pool is None:
            with single_threaded_environment():
                self._pool = futures.ProcessPoolExecutor(
                    max_workers=self.workers,
                    mp_context=multiprocessing.get_context("spawn"),
                    initializer=_start_worker,
                    initargs=(self.warm_up,),
                )
        return self._pool

    def map(self, function: Callable[[T], R], items: Sequence[T]) -> list[R]:
        results: dict[int, R] = {}
        attempts = dict.fromkeys(range(len(items)), 0)
        pending = list(range(len(items)))
        while pending:
            pool = self._ensure_pool()
            submitted = {pool.submit(function, items[i]): i for i in pending}
            pending = []
            broken = False
            last: BaseException
            for future in futures.as_completed(submitted):
                index = submitted[future]
                try:
                    results[index] = future.result()
                    continue
                except BrokenProcessPool as error:
                    broken, last = True, error
                except ParameterError:
                    self._discard_pool(wait=True)
                    raise  # refused input fails the same way every time: report it as it is
                except Exception as error:  # reported with the item below
                    last = error
                attempts[index] += 1
                if attempts[index] > self.retries:
                    self._discard_pool(wait=not broken)
                    raise WorkerError(failure_message(index, attempts[index], last)) from last
                pending.append(index)
            if broken:
                self._discard_pool(wait=False)
            pending.sort()
        return [results[i] for i in range(len(items))]

    def _discard_pool(self, wait: bool) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=wait, cancel_futures=True)
            self._pool = None

    def close(self) -> None:
        self._discard_pool(wait=True)


def _start_worker(warm_up: Callable[[], object] | None) -> None:
    """Initializer of a pool worker: one compute thread, then the optional warm-up."""
    pin_worker_threads()
    if warm_up is not None:
        warm_up()


def checked_retries(value: Any) -> int:
    """``value`` if it is a whole number >= 0 (retries of a failed item), else ParameterError."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ParameterError(f"retries must be a whole number >= 0, got {value!r}")
    return value


def failure_message(index: int, attempts: int, error: BaseException) -> str:
    """The message of a :class:`WorkerError`: which item, how many attempts, the last error."""
    return (
        f"item {index} failed on {attempts} attempt(s); last error: {type(error).__name__}: {error}"
    )
