"""The ``baselines`` stage of ``kutta reproduce``: other controllers beside the paper's.

Beyond the paper (deviations 41, 42). On the fitted low-speed surrogate of the ``fig3``
stage it searches the tuned sine gait (:mod:`kutta.experiments.gait`) and trains stock
stable-baselines3 TD3 and SAC (:mod:`kutta.baselines`) for each seed, each then fine-tuned
on the swimmer; then every controller -- the paper pipeline's surrogate policy (the transfer
without fine-tuning) and its fine-tuned policy, the direct-RL policy, the gait, and each SB3
learner before and after fine-tuning, and the fine-tuned policy chosen among its run's
checkpoints on the selection grid instead of by one exploratory episode -- runs on one
evaluation grid on the swimmer
(:mod:`kutta.experiments.controller_grid`), and the summary says per target who wins.

The stage resumes: a finished SB3 run (its ``checkpoints/final``) is reused, a partial one
is started again, and the gait search is kept once its ``gait.json`` exists.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

from kutta.experiments import runs
from kutta.experiments.context import Context

#: The stage's name (its directory under the reproduction's folder).
STAGE = "baselines"
#: The SB3 learners the stage trains.
ALGORITHMS = ("td3", "sac")


def _finished(run_dir: Path) -> dict[str, Any] | None:
    """The baseline entry of a finished SB3 run in ``run_dir``, or None."""
    from kutta.baselines.weights import read_baseline

    checkpoint = run_dir / "checkpoints" / "final"
    if not checkpoint.exists():
        return None
    state, _ = read_baseline(checkpoint)
    entry = state.get("baseline")
    return dict(entry) if isinstance(entry, dict) else None


def _fresh(run_dir: Path) -> None:
    """Remove a partial run (killed before its final checkpoint) so it can start again."""
    if run_dir.exists():
        shutil.rmtree(run_dir)


def sb3_job(job: tuple[str, int, str, str, str]) -> dict[str, Any]:
    """Train SB3 ``algorithm`` with ``seed`` on ``fit`` at the baseline budget ``budget``
    into ``out/surrogate``, then fine-tune it on the swimmer into ``out/fine-tuned``.

    ``job`` is ``(algorithm, seed, budget, fit, out)``; a picklable function for the
    executor. Returns the two checkpoints and each run's environment steps, gradient
    steps and wall time.
    """
    from kutta.agents.config import EnvironmentConfig
    from kutta.baselines.config import baseline_budget
    from kutta.baselines.training import fine_tune_sb3, train_sb3

    algorithm, seed, budget_name, fit, out = job
    budget = baseline_budget(budget_name)
    surrogate_dir, tuned_dir = Path(out) / "surrogate", Path(out) / "fine-tuned"
    if _finished(surrogate_dir) is None:
        _fresh(surrogate_dir)
        train_sb3(
            algorithm,
            EnvironmentConfig(sleigh_params=fit),
            seed=seed,
            out=surrogate_dir,
            progress_bar=False,
            **budget.surrogate_changes(),
        )
    changes = budget.swimmer_changes()
    steps = changes.pop("env_steps")
    record: dict[str, Any] = {"surrogate": _costs(surrogate_dir)}
    if steps:
        if _finished(tuned_dir) is None:
            _fresh(tuned_dir)
            fine_tune_sb3(
                surrogate_dir / "checkpoints" / "final",
                steps,
                out=tuned_dir,
                progress_bar=False,
                **changes,
            )
        record["fine-tuned"] = _costs(tuned_dir)
    return record


def _costs(run_dir: Path) -> dict[str, Any]:
    entry = _finished(run_dir) or {}
    return {
        "checkpoint": str(run_dir / "checkpoints" / "final"),
        **{key: entry.get(key) for key in ("env_steps", "gradient_steps", "wall_seconds")},
    }


def _pipeline_policies(context: Context) -> dict[str, Path]:
    """The paper pipeline's low-speed policies on the swimmer, by name, that exist."""
    surrogate_runs = context.out / runs.SURROGATE_STAGE
    swimmer_runs = context.out / runs.SWIMMER_STAGE
    found: dict[str, Path] = {}
    for seed in range(context.budget.seeds):
        source = runs.run_name(runs.surrogate_family("low", "pretrain"), seed)
        for name, run in (
            (runs.run_name(runs.surrogate_policy_family("low"), seed), surrogate_runs / source),
            (
                runs.run_name(runs.transfer_family("low"), seed),
                swimmer_runs / runs.run_name(runs.transfer_family("low"), seed),
            ),
            (runs.run_name(runs.DIRECT, seed), swimmer_runs / runs.run_name(runs.DIRECT, seed)),
        ):
            checkpoint = runs.best_checkpoint(run)
            if checkpoint.exists():
                found[name] = checkpoint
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
    summary["sb3"] = {
        f"{job[0]}-s{job[1]}": record for job, record in zip(jobs, trained, strict=True)
    }
    controllers: list[Any] = []
    policies = {**_pipeline_policies(context), **_selected(context, summary)}
    for name, checkpoint in policies.items():
        controllers.append(PolicyController(Policy.load(checkpoint), name))
    gait = load_gait(gait_dir / "gait.json")
    gait.name = "tuned-gait"
    controllers.append(gait)
    for run_name, record in summary["sb3"].items():
        for stage_name, run in record.items():
            label = f"{run_name.split('-')[0]}-{stage_name}-{run_name.split('-')[1]}"
            controllers.append(PolicyController(Policy.load(run["checkpoint"]), label))
    context.log(f"[{STAGE}] {len(controllers)} controllers on the swimmer's evaluation grid")
    summary["grid"] = run_grid_eval(
        controllers,
        EnvironmentSpec.swimmer(),
        budget.grid(),
        directory / "grid",
        context.executor,
    )
    return summary
