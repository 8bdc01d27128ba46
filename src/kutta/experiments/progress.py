"""Progress and wall time of ``kutta reproduce``'s stages, resumable.

:class:`TrainingProgress` shows one bar over the work of every training run of a stage
(iterations weighted by their estimated cost), with tqdm's estimate of the time left. The
runs execute in pool workers (or on Ray), so the bar does not ask them: a thread in this
process counts the rows of each run's ``metrics.csv`` once a second. :class:`StageClock`
keeps a stage's wall time across invocations: it rewrites ``OUT/<stage>/wall.json`` every
few seconds, so the time of a reproduction killed mid-stage is counted when it resumes (to
within one interval).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType

from tqdm import tqdm

from kutta.errors import ParameterError
from kutta.fileio import read_json_object, write_json

#: Seconds between the progress thread's looks at the runs' metrics files.
POLL_SECONDS = 1.0
#: Seconds between rewrites of a stage's ``wall.json``.
CLOCK_SECONDS = 10.0


def finished_iterations(run_dir: Path) -> int:
    """Iterations a training run has logged: the data rows of its ``metrics.csv``."""
    try:
        data = (run_dir / "metrics.csv").read_bytes()
    except OSError:
        return 0
    return max(0, data.count(b"\n") - 1)


class _Ticker:
    """A daemon thread calling ``tick`` every ``seconds`` until stopped (and once at stop)."""

    def __init__(self, seconds: float) -> None:
        self._seconds = seconds
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="kutta-progress", daemon=True)

    def tick(self) -> None:
        raise NotImplementedError

    def _run(self) -> None:
        while not self._stop.wait(self._seconds):
            self.tick()

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()
        self.tick()

    def end(self) -> None:
        """What leaving the ``with`` block does (subclasses)."""
        self.stop()

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self.end()


class TrainingProgress(_Ticker):
    """One bar over the work of ``runs``: (run directory, iterations it will reach).

    ``costs`` (one per run) are the runs' estimated seconds per iteration on one core
    (:func:`kutta.experiments.training_jobs.estimated_seconds` over its iterations): the
    bar then fills with the estimated work done, not the iterations, so its estimate of the
    time left holds when a stage mixes cheap and costly iterations (a sleigh iteration of
    a surrogate run takes about 0.2 s, a swimmer iteration 2-4 s). The iterations done
    are shown beside it. Without ``costs`` every iteration counts the same.

    Use as a context manager around the stage's training; disabled, it does nothing.
    """

    def __init__(
        self,
        label: str,
        runs: Sequence[tuple[Path, int]],
        enabled: bool,
        costs: Sequence[float] | None = None,
    ) -> None:
        super().__init__(POLL_SECONDS)
        self._runs = [(Path(run_dir), int(total)) for run_dir, total in runs]
        weights = [1.0] * len(self._runs) if costs is None else [float(c) for c in costs]
        if len(weights) != len(self._runs) or not all(w > 0.0 for w in weights):
            raise ParameterError(f"costs must be {len(self._runs)} positive numbers, got {costs!r}")
        self._weights = weights
        self._enabled = enabled
        self._bar: tqdm[None] | None = None
        self._label = label
        self._iterations = sum(total for _, total in self._runs)

    def _done(self) -> tuple[int, float]:
        """(iterations done, their estimated work) over the runs, each capped at its total."""
        counts = [min(finished_iterations(d), total) for d, total in self._runs]
        work = sum(count * weight for count, weight in zip(counts, self._weights, strict=True))
        return sum(counts), work

    def tick(self) -> None:
        if self._bar is not None:
            iterations, work = self._done()
            self._bar.n = work
            self._bar.set_postfix_str(f"{iterations}/{self._iterations} iterations", False)
            self._bar.refresh()

    def __enter__(self) -> TrainingProgress:
        if self._enabled and self._runs:
            self._bar = tqdm(
                total=sum(t * w for (_, t), w in zip(self._runs, self._weights, strict=True)),
                initial=self._done()[1],  # resumed runs: the rate counts only new work
                desc=f"[{self._label}] {len(self._runs)} runs",
                bar_format="{desc}: {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}{postfix}]",
                dynamic_ncols=True,
            )
            self.tick()
            self.start()
        return self

    def end(self) -> None:
        if self._bar is not None:
            self.stop()
            self._bar.close()


class StageClock(_Ticker):
    """A stage's wall time [s] summed over every invocation, kept in ``path``."""

    def __init__(self, path: Path) -> None:
        super().__init__(CLOCK_SECONDS)
        self._path = path
        self._earlier = 0.0
        if path.is_file():
            self._earlier = float(read_json_object(path).get("seconds", 0.0))
        self._started = time.perf_counter()
        self._stopped: float | None = None

    @property
    def seconds(self) -> float:
        """Wall time of the stage so far (until the block ended), earlier invocations included."""
        end = time.perf_counter() if self._stopped is None else self._stopped
        return self._earlier + end - self._started

    def tick(self) -> None:
        write_json(self._path, {"seconds": self.seconds})

    def __enter__(self) -> StageClock:
        self._path.parent.mkdir(parents=True, exist_ok=True)
        self._started = time.perf_counter()
        self.start()
        return self

    def end(self) -> None:
        self._stopped = time.perf_counter()
        self.stop()
