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
   direct-RL baseline on the swimmer with the same budget. When both training stages
   run, the swimmer's runs start during the ``surrogate`` stage, each as soon as its
   input exists (the direct runs at once), so no worker idles while work is left;
6. ``fig678``: the swimmer policies before and after fine-tuning, and the baseline;
7. ``fig9``: path tracking of a line, a sinusoid and a circle by the fine-tuned swimmer;
8. ``improved`` (beyond the paper; on by default with the full budget only): kutta's
   improved controller, the surrogate and swimmer runs of stages 3 and 5 with the reward
   of deviations 45, on the swimmer's evaluation grid beside the fine-tuned pipeline
   policies. Its wall time is reported on its own;
9. ``baselines`` (beyond the paper; on by default with the full budget only): the tuned
   gait and stock SB3 TD3 / SAC beside the pipeline's (and the improved controller's)
   policies on one evaluation grid on the swimmer (:mod:`.baselines_stage`). Its wall time
   is reported on its own.

``report.md`` sets each of the paper's numbers beside kutta's (:mod:`.report`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from kutta._version import __version__
from kutta.experiments.baselines_stage import STAGE as BASELINES_STAGE
from kutta.experiments.budgets import Budget
from kutta.experiments.context import Context
from kutta.experiments.progress import StageClock
from kutta.experiments.report import write_report
from kutta.experiments.runs import IMPROVED_STAGE
from kutta.experiments.stages import STAGES as STAGE_FUNCTIONS
from kutta.fileio import write_json
from kutta.parallel.executors import Executor, InProcessExecutor

#: Stage names in the order they run.
STAGES = tuple(STAGE_FUNCTIONS)


def default_stages(
    budget: Budget, baselines: bool | None = None, improved: bool | None = None
) -> tuple[str, ...]:
    """Every stage, the ``baselines`` stage only if ``baselines`` and the ``improved`` stage
    only if ``improved`` (defaults: the budget's ``baselines_by_default`` and
    ``improved_by_default``)."""
    skipped = set()
    if not (budget.baselines_by_default if baselines is None else baselines):
        skipped.add(BASELINES_STAGE)
    if not (budget.improved_by_default if improved is None else improved):
        skipped.add(IMPROVED_STAGE)
    return tuple(name for name in STAGES if name not in skipped)


def run_stage(context: Context, name: str, stage: Callable[[Context], dict[str, Any]]) -> bool:
    """Run ``stage`` unless its marker shows it finished with this budget; True if it ran.

    The marker's ``seconds`` is the stage's wall time over every invocation that worked
    on it (a killed and resumed stage counts both; :class:`~.progress.StageClock`).
    """
    marker = context.out / name / "stage.json"
    recorded = context.finished_record(name)
    if recorded is not None:
        context.log(f"[{name}] done earlier ({recorded['seconds']:.0f} s): reused")
        return False
    context.log(f"[{name}] running")
    with StageClock(context.out / name / "wall.json") as clock:
        summary = stage(context)
    write_json(
        marker,
        {
            "budget": context.budget.name,
            "kutta_version": __version__,
            "seconds": clock.seconds,
            "summary": summary,
        },
    )
    context.log(f"[{name}] finished in {clock.seconds:.0f} s")
    return True


def reproduce(
    out: str | Path,
    budget: Budget,
    executor: Executor | None = None,
    log: Callable[[str], None] = print,
    stages: tuple[str, ...] | None = None,
    progress: bool = False,
) -> Path:
    """Run the pipeline's ``stages`` into ``out`` and write ``out/report.md``; return its path.

    ``stages`` defaults to :func:`default_stages` of ``budget``.

    ``progress`` shows a bar inside each stage (training iterations, evaluations).
    """
    stages = default_stages(budget) if stages is None else tuple(stages)
    context = Context(Path(out), budget, executor or InProcessExecutor(), log, stages, progress)
    context.out.mkdir(parents=True, exist_ok=True)
    write_json(context.out / "budget.json", {"budget": budget.as_dict(), "stages": list(stages)})
    for name in stages:
        run_stage(context, name, STAGE_FUNCTIONS[name])
    return write_report(context, STAGES)  # the report covers every finished stage
