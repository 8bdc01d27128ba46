"""Executors: in-process, a local process pool, and Ray (an optional extra)."""

from __future__ import annotations

import abc
import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
import warnings
from collections.abc import Callable, Sequence
from concurrent import futures
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import resource_tracker
from typing import Any, TypeVar

from kutta import checks
from kutta.errors import KuttaError, ParameterError
from kutta.parallel.schedule import Schedule
from kutta.parallel.threads import pin_worker_threads, single_threaded_environment

T = TypeVar("T")
R = TypeVar("R")

#: Names accepted by :func:`make_executor`.
BACKENDS = ("auto", "inprocess", "process", "ray")
#: Times an item is retried after its worker died or it raised, before it is reported.
DEFAULT_RETRIES = 2


class WorkerError(KuttaError, RuntimeError):
    """An item failed on every attempt; the message names the item and the last error."""


#: Called with an item's index and result as soon as it finishes (e.g. a progress bar).
OnDone = Callable[[int, Any], None]


class Executor(abc.ABC):
    """Maps a function over items, returning results in the items' order."""

    #: Number of items that run at the same time.
    workers: int = 1

    def map(self, function: Callable[[T], R], items: Sequence[T]) -> list[R]:
        """``[function(item) for item in items]``, computed by this executor's workers."""
        return self.map_scheduled(function, items)

    @abc.abstractmethod
    def map_scheduled(
        self,
        function: Callable[[T], R],
        items: Sequence[T],
        after: Sequence[Sequence[int]] | None = None,
        cost: Sequence[float] | None = None,
        on_done: OnDone | None = None,
    ) -> list[R]:
        """:meth:`map` with dependencies and priorities (:class:`~.schedule.Schedule`).

        Item i starts only after every item in ``after[i]`` has finished; among the items
        that may start, the one with the largest ``cost[i]`` goes first. At most
        :attr:`workers` items run at once, so a long item that becomes ready late still
        starts before the short ones queued earlier. ``on_done(i, result)`` is called
        in this process as each item finishes. Results are in the items' order.
        """

    def close(self) -> None:  # noqa: B027 - most executors hold nothing to release
        """Release the workers (idempotent)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()


class InProcessExecutor(Executor):
    """Runs every item in this process, one after another (the default for one worker)."""

    def __init__(self, retries: int = DEFAULT_RETRIES) -> None:
        self.retries = checked_retries(retries)
        self.workers = 1

    def map_scheduled(
        self,
        function: Callable[[T], R],
        items: Sequence[T],
        after: Sequence[Sequence[int]] | None = None,
        cost: Sequence[float] | None = None,
        on_done: OnDone | None = None,
    ) -> list[R]:
        schedule = Schedule(len(items), after, cost, on_done)
        while not schedule.finished:
            index = schedule.pop()
            schedule.finish(index, self._attempts(function, items[index], index))
        return schedule.results()

    def _attempts(self, function: Callable[[T], R], item: T, index: int) -> R:
        for attempt in range(self.retries + 1):
            try:
                return function(item)
            except ParameterError:
                raise  # refused input fails the same way every time: report it as it is
            except KuttaError as error:
                if attempt == self.retries:
                    raise WorkerError(failure_message(index, attempt + 1, error)) from error
        raise AssertionError("unreachable")  # the loop returns or raises


class ProcessPoolExecutor(Executor):
    """A pool of ``workers`` local processes, each with one compute thread.

    Workers are started with the ``spawn`` method and live as long as the executor, so
    their start-up (importing kutta, loading compiled kernels) is paid once. When a
    worker dies mid-item the pool is rebuilt and only the unfinished items run again;
    finished results are kept. A worker whose parent process dies (killed, even by
    SIGKILL) exits within a second (:func:`_watch_parent`): nothing is left orphaned.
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
                    initargs=(self.warm_up, os.getpid()),
                )
        return self._pool

    def map_scheduled(
        self,
        function: Callable[[T], R],
        items: Sequence[T],
        after: Sequence[Sequence[int]] | None = None,
        cost: Sequence[float] | None = None,
        on_done: OnDone | None = None,
    ) -> list[R]:
        _relaunch_tracker_quietly()
        schedule = Schedule(len(items), after, cost, on_done)
        attempts = dict.fromkeys(range(len(items)), 0)
        running: dict[futures.Future[R], int] = {}
        # Items that were in flight when a worker died: any of them may have killed it, so
        # they run one at a time until each has finished or died alone (and only a death
        # alone counts as an attempt): an item is never blamed for its neighbour's crash.
        suspects: set[int] = set()
        while not schedule.finished:
            pool = self._ensure_pool()
            limit = 1 if suspects else self.workers
            while schedule.has_ready() and len(running) < limit:
                index = schedule.pop()
                running[pool.submit(function, items[index])] = index
            done, _ = futures.wait(running, return_when=futures.FIRST_COMPLETED)
            broken = False
            for future in sorted(done, key=running.__getitem__):
                index = running.pop(future)
                try:
                    result = future.result()
                except BrokenProcessPool as error:
                    broken = True
                    if limit == 1:  # it died alone: it killed its worker
                        suspects.discard(index)
                        self._retry_or_raise(schedule, attempts, index, error, wait=False)
                    else:
                        suspects.add(index)
                        schedule.requeue(index)
                except ParameterError:
                    self._discard_pool(wait=True)
                    raise  # refused input fails the same way every time: report it as it is
                except Exception as error:  # reported with the item
                    suspects.discard(index)
                    self._retry_or_raise(schedule, attempts, index, error, wait=True)
                else:
                    suspects.discard(index)
                    schedule.finish(index, result)
            if broken:  # every item still on the broken pool fails too: run them again
                for future, index in running.items():
                    future.cancel()
                    suspects.add(index)
                    schedule.requeue(index)
                running.clear()
                self._discard_pool(wait=False)
        return schedule.results()

    def _retry_or_raise(
        self,
        schedule: Schedule,
        attempts: dict[int, int],
        index: int,
        error: BaseException,
        wait: bool,
    ) -> None:
        attempts[index] += 1
        if attempts[index] > self.retries:
            self._discard_pool(wait=wait)
            raise WorkerError(failure_message(index, attempts[index], error)) from error
        schedule.requeue(index)

    def _discard_pool(self, wait: bool) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=wait, cancel_futures=True)
            self._pool = None

    def close(self) -> None:
        _relaunch_tracker_quietly()
        self._discard_pool(wait=True)


def _relaunch_tracker_quietly() -> None:
    """Restart multiprocessing's resource tracker, if it died, with its output discarded.

    A tracker killed from outside is relaunched by the next semaphore operation; the new one
    then prints a KeyError traceback for every semaphore of the pool it never saw being
    registered (harmless: the results are unaffected). Relaunching it here, with stderr
    pointed at /dev/null while it starts, keeps those tracebacks off the user's terminal;
    a tracker that is alive is left as it is.
    """
    tracker = getattr(resource_tracker, "_resource_tracker", None)
    pid = getattr(tracker, "_pid", None)
    if tracker is None or pid is None:
        return
    try:
        ended, _ = os.waitpid(pid, os.WNOHANG)
    except ChildProcessError:
        ended = pid
    if not ended:
        return
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as sink, warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "process died unexpectedly, relaunching"
            os.dup2(sink.fileno(), 2)
            tracker.ensure_running()
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def _start_worker(warm_up: Callable[[], object] | None, parent: int) -> None:
    """Initializer of a pool worker: a parent watch, one compute thread, the warm-up."""
    _watch_parent(parent)
    pin_worker_threads()
    if warm_up is not None:
        warm_up()


#: Seconds between a worker's checks that its parent process still lives.
PARENT_POLL_SECONDS = 0.5


def _watch_parent(parent: int) -> None:
    """Exit this worker as soon as the process ``parent`` is gone.

    On Linux the kernel does it: ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` kills the worker when
    the thread that started it ends, which for kutta's pools is the main thread of the
    parent (pools are created and used from the main thread), i.e. when the parent dies,
    even by SIGKILL and even while this worker holds the GIL (numba compiling, a long
    kernel). Everywhere, a daemon thread also polls the parent pid and exits once this
    process has been re-parented. Either way no 400 MB worker outlives its run.
    """
    _set_parent_death_signal()
    if os.getppid() != parent:  # the parent died before the signal was armed
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_SECONDS)
        os._exit(1)

    threading.Thread(target=watch, name="kutta-parent-watch", daemon=True).start()


#: ``PR_SET_PDEATHSIG`` of Linux's ``prctl(2)``.
_PR_SET_PDEATHSIG = 1


def _set_parent_death_signal() -> None:
    """Ask Linux to SIGKILL this process when its parent thread ends (no-op elsewhere)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # no prctl: the polling thread still watches
        pass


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
