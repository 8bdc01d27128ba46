"""The ``baselines`` stage of ``kutta reproduce``: other controllers beside the paper's.

Beyond the paper (deviations 41, 42). On the fitted low-speed surrogate of the ``fig3``
stage it searches the tuned sine gait (:mod:`kutta.experiments.gait`) and trains stock
stable-baselines3 TD3 and SAC (:mod:`kutta.baselines`) for each seed, each then fine-tuned
on the swimmer; then every controller -- the paper pipeline's surrogate policy (the transfer
without fine-tuning) and its fine-tuned policy, the direct-RL policy, the gait, and each SB3
learner before and after fine-tuning, the fine-tuned policy chosen among its run's
checkpoints on the selection grid instead of by one exploratory episode, and kutta's
improved controller when the ``improved`` stage has run -- runs on one
evaluation grid on the swimmer
(:mod:`kutta.experiments.controller_grid`), and the summary says per target who wins.

The stage resumes: a finished SB3 run (its ``checkpoints/final``) is reused, a partial one
is started again, and the gait search is kept once its ``gait.json`` exists.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from kutta.experiments import runs
from kutta.experiments.context import Context

#: The stage's name (its directory under the reproduction's folder).
STAGE = "baselines"
#: The SB3 learners the stage trains.
ALGORITHMS = ("td3", "sac")


def sb3_job(job: tuple[str, int, str, str, str]) -> dict[str, Any]:
    """Train SB3 ``algorithm`` with ``seed`` on ``fit`` at the baseline budget ``budget``
    into ``out/surrogate``, then fine-tune it on the swimmer into ``out/fine-tuned``
    (:func:`~kutta.baselines.training.train_and_fine_tune`, resuming).

    ``job`` is ``(algorithm, seed, budget, fit, out)``; a picklable function for the
    executor. Returns, by run (``surrogate``, ``fine-tuned``), its checkpoint and its
    environment steps, gradient steps and wall time.
    """
    from kutta.agents.config import EnvironmentConfig
    from kutta.baselines.config import baseline_budget
    from kutta.baselines.training import train_and_fine_tune

    algorithm, seed, budget_name, fit, out = job
    surrogate, tuned = train_and_fine_tune(
        algorithm,
        baseline_budget(budget_name),
        seed,
        out=out,
        environment=EnvironmentConfig(sleigh_params=fit),
        resume=True,
    )
    done = {"surrogate": surrogate, "fine-tuned": tuned}
    return {
        stage: {
            "checkpoint": str(run.checkpoint),
            "env_steps": run.env_steps,
            "gradient_steps": run.gradient_steps,
            "wall_seconds": run.wall_seconds,
        }
        for stage, run in done.items()
        if run is not None
    }


def _pipeline_policies(context: Context) -> dict[str, Path]:
    """The paper pipeline's low-speed policies on the swimmer, by name, that exist."""
    surrogate_runs = context.out / runs.SURROGATE_STAGE
    swimmer_runs = context.out / runs.SWIMMER_STAGE
    found: dict[str, Path] = {}
    for seed in range(context.budget.seeds):
        source = runs.run_name(runs.surrogate_family("low", "pretrain"), seed)
        transfer = runs.run_name(runs.transfer_family("low"), seed)
        direct = runs.run_name(runs.DIRECT, seed)
        for name, run in (
            (runs.run_name(runs.surrogate_policy_family("low"), seed), surrogate_runs / source),
            (transfer, swimmer_runs / transfer),
            (direct, swimmer_runs / direct),
        ):
            checkpoint = runs.best_checkpoint(run)
            if checkpoint.exists():
                found[name] = checkpoint
    found.update(_improved_policies(context))
    return found


def _improved_policies(context: Context) -> dict[str, Path]:
    """The improved stage's policies (its surrogate and fine-tuned runs), that exist."""
    folder = context.out / runs.IMPROVED_STAGE
    found: dict[str, Path] = {}
    for run in sorted(folder.glob("improved-*-s*")):
        checkpoint = runs.best_checkpoint(run)
        if checkpoint.exists():
            found[run.name] = checkpoint
    return found


def _selected(context: Context, summary: dict[str, Any]) -> dict[str, Path]:
    """Each fine-tuned pipeline policy chosen on the selection grid instead of by one
    exploratory episode: among its run's ``best``, ``final`` and kept ``iteration-*``
    checkpoints (:func:`~kutta.experiments.controller_grid.select_best`)."""
    from kutta.envs.spec import EnvironmentSpec
    from kutta.experiments.controller_grid import select_best

    chosen: dict[str, Path] = {}
    summary["selection"] = {}
    for seed in range(context.budget.seeds):
        name = runs.run_name(runs.transfer_family("low"), seed)
        folder = context.out / runs.SWIMMER_STAGE / name / "checkpoints"
        candidates = [folder / "best", folder / "final"]
        candidates += sorted(p for p in folder.glob("iteration-*") if p.is_dir())
        candidates = [c for c in candidates if c.is_dir()]
        if not candidates:
            continue
        selection = select_best(candidates, EnvironmentSpec.swimmer(), executor=context.executor)
        chosen[f"{name}-grid-selected"] = selection.best
        summary["selection"][name] = {
            "chosen": selection.best.name,
            "scores": {path.name: score for path, score in selection.scores},
        }
    return chosen


def baselines(context: Context) -> dict[str, Any]:
    """The gait search, the SB3 runs and every controller on the swimmer's grid."""
    from kutta.envs.spec import EnvironmentSpec
    from kutta.experiments.controller_grid import PolicyController
    from kutta.experiments.gait import GaitSearchSettings, load_gait
    from kutta.experiments.grid_runs import run_gait_search, run_grid_eval
    from kutta.policy import Policy

    directory = context.directory(STAGE)
    budget = context.budget
    fit = str(runs.fit_file(context.out, "low"))
    gait_dir = directory / "gait"
    summary: dict[str, Any] = {"baseline_budget": budget.baseline_budget}
    if not (gait_dir / "gait.json").exists():
        context.log(f"[{STAGE}] the gait search on the low-speed fit")
        summary["gait_search"] = run_gait_search(
            fit, gait_dir, GaitSearchSettings(), context.executor
        )
    jobs = [
        (algorithm, seed, budget.baseline_budget, fit, str(directory / f"{algorithm}-s{seed}"))
        for algorithm in ALGORITHMS
        for seed in range(budget.seeds)
    ]
    context.log(f"[{STAGE}] {len(jobs)} SB3 runs ({budget.baseline_budget} baseline budget)")
    trained = context.executor.map(sb3_job, jobs)
    for record in trained:  # relative to the output folder, so a moved folder stays readable
        for run in record.values():
            run["checkpoint"] = Path(run["checkpoint"]).relative_to(context.out).as_posix()
    summary["sb3"] = {
        f"{algorithm}-s{seed}": record
        for (algorithm, seed, *_), record in zip(jobs, trained, strict=True)
    }
    controllers: list[Any] = []
    policies = {**_pipeline_policies(context), **_selected(context, summary)}
    for name, checkpoint in policies.items():
        controllers.append(PolicyController(Policy.load(checkpoint), name))
    gait = load_gait(gait_dir / "gait.json")
    gait.name = "tuned-gait"
    controllers.append(gait)
    for (algorithm, seed, *_), record in zip(jobs, trained, strict=True):
        for stage_name, run in record.items():
            policy = Policy.load(context.out / run["checkpoint"])
            controllers.append(PolicyController(policy, f"{algorithm}-{stage_name}-s{seed}"))
    context.log(f"[{STAGE}] {len(controllers)} controllers on the swimmer's evaluation grid")
    summary["grid"] = run_grid_eval(
        controllers,
        EnvironmentSpec.swimmer(),
        budget.grid(),
        directory / "grid",
        context.executor,
    )
    summary["grid"]["out"] = Path(summary["grid"]["out"]).relative_to(context.out).as_posix()
    return summary
