"""What every stage of ``kutta reproduce`` gets: where to write, the budget, the executor."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from kutta.experiments.budgets import Budget
from kutta.parallel.executors import Executor


@dataclass
class Context:
    """The output directory, the budget, the executor and a logger of one reproduction."""

    out: Path
    budget: Budget
    executor: Executor
    log: Callable[[str], None]

    def directory(self, stage: str) -> Path:
        """``OUT/<stage>``, created."""
        path = self.out / stage
        path.mkdir(parents=True, exist_ok=True)
        return path

    def summary(self, stage: str) -> dict[str, Any]:
        """The summary a finished stage recorded."""
        marker = json.loads((self.out / stage / "stage.json").read_text(encoding="utf-8"))
        return dict(marker["summary"])
