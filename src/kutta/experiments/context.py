"""What every stage of ``kutta reproduce`` gets: where to write, the budget, the executor."""

from __future__ import annotations

import contextlib
import json
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from tqdm import tqdm

from kutta.experiments.budgets import Budget
from kutta.parallel.executors import Executor

T = TypeVar("T")


@dataclass
class Context:
    """The output directory, the budget, the executor and a logger of one reproduction.

    ``stages`` are the stages this invocation runs (a stage may start work of a later
    one early, e.g. the swimmer's training runs beside the surrogate's); ``progress``
    shows progress bars inside the stages.
    """

    out: Path
    budget: Budget
    executor: Executor
    log: Callable[[str], None]
    stages: tuple[str, ...] = ()
    progress: bool = False

    def directory(self, stage: str) -> Path:
        """``OUT/<stage>``, created."""
        path = self.out / stage
        path.mkdir(parents=True, exist_ok=True)
        return path

    def finished_record(self, stage: str) -> dict[str, Any] | None:
        """The marker of ``stage`` if it finished in ``out`` with this budget, else None."""
        marker = self.out / stage / "stage.json"
        if not marker.is_file():
            return None
        record = json.loads(marker.read_text(encoding="utf-8"))
        return dict(record) if record.get("budget") == self.budget.name else None

    def finished(self, stage: str) -> bool:
        """True if ``stage`` has finished in ``out`` with this budget (its marker says so)."""
        return self.finished_record(stage) is not None

    def will_run(self, stage: str) -> bool:
        """True if this invocation is to run ``stage`` and it has not finished yet."""
        return stage in self.stages and not self.finished(stage)

    def bar(self, items: Iterable[T], label: str, total: int | None = None) -> Iterator[T]:
        """``items`` with a progress bar labelled ``label`` when progress is on."""
        yield from tqdm(
            items, desc=label, total=total, disable=not self.progress, dynamic_ncols=True
        )

    @contextlib.contextmanager
    def counter(self, label: str, total: int) -> Iterator[Callable[[int, Any], None]]:
        """A progress bar labelled ``label`` over ``total`` items finished in any order (when
        progress is on): yields the ``on_done`` callback of
        :meth:`~kutta.parallel.executors.Executor.map_scheduled`, which advances it."""
        with tqdm(total=total, desc=label, disable=not self.progress, dynamic_ncols=True) as bar:
            yield lambda _index, _result: bar.update(1)

    def summary(self, stage: str) -> dict[str, Any]:
        """The summary a finished stage recorded."""
        marker = json.loads((self.out / stage / "stage.json").read_text(encoding="utf-8"))
        return dict(marker["summary"])
