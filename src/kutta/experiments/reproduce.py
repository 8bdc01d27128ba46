"""``kutta reproduce``: the paper's pipeline, stage by stage, resumable.

Stages, in order (each writes into ``OUT/<stage>/`` and finishes by writing
``OUT/<stage>/stage.json``; a stage whose marker names the same budget is reused, so a
killed reproduction resumes where it stopped, and a killed training run resumes from its
last checkpoint):

1. ``fig2``: the sleigh's and the swimmer's limit cycles under ``tau = A sin t``;
2. ``fig3``: the swimmer's data sets at A = 1.0 and 1.2 and the two surrogate fits;
3. ``surrogate``: DPG on the fitted low-speed surrogate with and without pre-training
   (``budget.seeds`` seeds each) and on the high-speed surrogate with pre-training;
4. ``fig5``: their learning curves and the trained policy's limit cycles;
5. ``swimmer``: transfer of both surrogate policies to the swimmer, fine-tuning, and the
   direct-RL baseline on the swimmer with the same budget;
6. ``fig678``: the swimmer policies before and after fine-tuning, and the baseline;
7. ``fig9``: path tracking of a line, a sinusoid and a circle by the fine-tuned swimmer.

``report.md`` sets each of the paper's numbers beside kutta's (:mod:`.report`).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from kutta._version import __version__
from kutta.experiments.budgets import Budget
from kutta.experiments.context import Context
from kutta.experiments.report import write_report
from kutta.experiments.stages import STAGES as STAGE_FUNCTIONS
from kutta.fileio import write_json
from kutta.parallel.executors import Executor, InProcessExecutor

#: Stage names in the order they run.
STAGES = tuple(STAGE_FUNCTIONS)


def run_stage(context: Context, name: str, stage: Callable[[Context], dict[str, Any]]) -> bool:
    """Run ``stage`` unless its marker shows it finished with this budget; True if it ran."""
    marker = context.out / name / "stage.json"
    if marker.is_file():
        recorded = json.loads(marker.read_text(encoding="utf-8"))
        if recorded.get("budget") == context.budget.name:
            context.log(f"[{name}] done earlier ({recorded['seconds']:.0f} s): reused")
            return False
    context.log(f"[{name}] running")
    started = time.perf_counter()
    summary = stage(context)
    seconds = time.perf_counter() - started
    write_json(
        marker,
        {
            "budget": context.budget.name,
            "kutta_version": __version__,
            "seconds": seconds,
            "summary": summary,
        },
    )
    context.log(f"[{name}] finished in {seconds:.0f} s")
    return True


def reproduce(
    out: str | Path,
    budget: Budget,
    executor: Executor | None = None,
    log: Callable[[str], None] = print,
    stages: tuple[str, ...] = STAGES,
) -> Path:
    """Run the pipeline's ``stages`` into ``out`` and write ``out/report.md``; return its path."""
    context = Context(Path(out), budget, executor or InProcessExecutor(), log)
    context.out.mkdir(parents=True, exist_ok=True)
    write_json(context.out / "budget.json", {"budget": budget.as_dict(), "stages": list(stages)})
    for name in stages:
        run_stage(context, name, STAGE_FUNCTIONS[name])
    return write_report(context, STAGES)  # the report covers every finished stage
