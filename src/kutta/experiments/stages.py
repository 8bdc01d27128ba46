"""The stages of ``kutta reproduce`` (see :mod:`kutta.experiments.reproduce`).

Each stage takes the :class:`~kutta.experiments.context.Context`, writes its files into
its own directory and returns a JSON-ready summary of the numbers the report needs.
:data:`STAGES` lists them in the order they run. The training runs' names and places are
those of :mod:`kutta.experiments.runs`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from kutta.agents.config import CURVE_TARGETS, EVALUATION_TARGETS, TrainConfig, load_config
from kutta.experiments import baselines_stage, runs
from kutta.experiments.context import Context
from kutta.experiments.progress import TrainingProgress
from kutta.experiments.training_jobs import TrainJob, estimated_seconds, read_metrics, run_all


def fig2(context: Context) -> dict[str, Any]:
    """Limit cycles: the sleigh (Fig. 2a, deviations 4) and the swimmer (Fig. 2b)."""
    from kutta.analysis import analyse
    from kutta.experiments.forced import Forcing, forced_sleigh, sleigh_figure, swimmer_figure
    from kutta.panel import DEFAULT_PANELS
    from kutta.panel.forcing import simulate_forced
    from kutta.panel.swimmer import SwimmerParams
    from kutta.plotting.common import save_png
    from kutta.sleigh import SleighParams

    directory = context.directory("fig2")
    summary: dict[str, Any] = {"sleigh_u0": {}, "swimmer": {}}
    for preset, amplitude in (("low-speed", 1.0), ("high-speed", 1.2)):
        forcing = Forcing(amplitude=amplitude, duration=400.0)
        t, states, _ = forced_sleigh(SleighParams.preset(preset), forcing)
        summary["sleigh_u0"][f"{preset}, A = {amplitude}"] = analyse(
            t, states[:, 0], states[:, 1], 100.0
        ).mean_u
        if preset == "high-speed":
            shown = t <= 100.0
            cycle = analyse(t[shown], states[shown, 0], states[shown, 1], 50.0)
            title = "Chaplygin sleigh, tau = 1.2 sin t"
            figure = sleigh_figure(t[shown], states[shown], cycle, forcing.frequency, title)
            save_png(figure, directory / "fig2a.png")
    for amplitude in (1.0, 1.2):
        run = simulate_forced(SwimmerParams(), amplitude, context.budget.limit_cycle_seconds)
        window = context.budget.limit_cycle_window()
        cycle = analyse(run.t, run.u, run.omega, window)
        summary["swimmer"][f"A = {amplitude}"] = {**cycle.as_dict(), "seconds": run.wall_seconds}
        if amplitude == 1.0:
            title = f"Free swimmer (NACA 0018, {DEFAULT_PANELS} panels), tau = sin t"
            save_png(swimmer_figure(run, window, title), directory / "fig2b.png")
    return summary


def fig3(context: Context) -> dict[str, Any]:
    """The swimmer's data sets at A = 1.0 and 1.2 and the fitted surrogates (Fig. 3)."""
    from kutta.identify.dataset import DatasetRequest, build_datasets, save_dataset
    from kutta.identify.report import fit_report, write_fit_report

    directory = context.directory(runs.FITS_STAGE)
    requests = [
        DatasetRequest("swimmer", amplitude, 100.0, command="kutta reproduce")
        for amplitude in (1.0, 1.2)
    ]
    datasets = build_datasets(requests, context.executor)
    paths = [directory / f"swimmer-a{r.amplitude:g}.npz" for r in requests]
    for path, data in zip(paths, datasets, strict=True):
        save_dataset(path, data)
    report = fit_report(paths, datasets, "step")
    write_fit_report(report, directory)
    (directory / "params.toml").replace(runs.fit_file(context.out, "low"))
    (directory / "params-2.toml").replace(runs.fit_file(context.out, "high"))
    return {
        "fits": [{key: fit[key] for key in ("params", "u0", "residual")} for fit in report.fits]
    }


def _config(stage: str, **changes: Any) -> TrainConfig:
    """The stage's paper configuration with ``changes``, quietly (no progress bar)."""
    return dataclasses.replace(load_config(stage), progress_bar=False, **changes)


#: The surrogate DPG runs' actor initialisations and their trainer stages.
SURROGATE_INITS = (("pretrain", "surrogate-dpg"), ("random", "surrogate-dpg-random-init"))


def _surrogate_config(context: Context, stage: str, fit: str, seed: int) -> TrainConfig:
    budget, base = context.budget, load_config(stage)
    fitted = str(runs.fit_file(context.out, fit))
    return _config(
        stage,
        iterations=budget.surrogate_iterations,
        curriculum=dataclasses.replace(base.curriculum, starts=tuple(budget.curriculum_starts)),
        evaluate_every=budget.evaluate_every,
        environment=dataclasses.replace(base.environment, sleigh_params=fitted),
        selection=budget.selection(budget.surrogate_iterations),
        seed=seed,
    )


def _surrogate_jobs(context: Context) -> dict[str, TrainJob]:
    seeds = range(context.budget.seeds)
    planned = [("low", init, stage, seed) for seed in seeds for init, stage in SURROGATE_INITS]
    planned.append(("high", "pretrain", "surrogate-dpg", 0))
    directory = context.out / runs.SURROGATE_STAGE
    jobs = {}
    for fit, init, stage, seed in planned:
        name = runs.run_name(runs.surrogate_family(fit, init), seed)
        config = _surrogate_config(context, stage, fit, seed)
        jobs[name] = TrainJob(config, str(directory / name))
    return jobs


def _run_jobs(
    context: Context,
    label: str,
    jobs: dict[str, TrainJob],
    needs: dict[str, str] | None = None,
) -> dict[str, Any]:
    """Run named training jobs side by side, longest first; their results by name.

    ``needs[name]`` names the job whose checkpoint job ``name`` starts from; it waits for
    it when both are here (when only ``name`` is, its input finished earlier).
    """
    names = list(jobs)
    position = {name: i for i, name in enumerate(names)}
    after = [
        [position[needed]] if (needed := (needs or {}).get(name)) in position else []
        for name in names
    ]
    progress = TrainingProgress(
        label,
        [(Path(job.run_dir), job.config.iterations) for job in jobs.values()],
        context.progress,
        [estimated_seconds(job.config) / job.config.iterations for job in jobs.values()],
    )
    with progress:
        results = run_all(list(jobs.values()), context.executor, after)
    for result in results:  # relative to the output folder, so a moved folder stays readable
        result["run_dir"] = Path(result["run_dir"]).relative_to(context.out).as_posix()
    return dict(zip(names, results, strict=True))


def surrogate(context: Context) -> dict[str, Any]:
    """DPG on the fitted surrogates: pre-trained and randomly initialised (Fig. 5a/5b).

    When the swimmer stage is to run too, its training runs share the workers from the
    start (each transfer as soon as its surrogate run finishes); the swimmer stage then
    finds them finished.
    """
    jobs = _surrogate_jobs(context)
    label = runs.SURROGATE_STAGE
    beside: dict[str, TrainJob] = {}
    needs: dict[str, str] = {}
    if context.will_run(runs.SWIMMER_STAGE):
        beside, needs = _swimmer_jobs(context)
        label = f"{runs.SURROGATE_STAGE} + {runs.SWIMMER_STAGE}"
    context.directory(runs.SURROGATE_STAGE)
    results = _run_jobs(context, label, {**jobs, **beside}, needs)
    return {name: results[name] for name in jobs}


def _curve_summary(run_dirs: list[str], column: str) -> dict[str, Any]:
    """Final level (mean of the last fifth) and first iteration within 10 % of it."""
    finals, reached = [], []
    for run_dir in run_dirs:
        iterations, values = read_metrics(run_dir, column)
        tail = values[-max(1, len(values) // 5) :]
        final = float(np.mean(tail))
        finals.append(final)
        near = np.nonzero(values >= final - 0.1 * abs(final))[0]
        reached.append(int(iterations[near[0]]) if near.size else None)
    return {
        "final": finals,
        "median_final": float(np.median(finals)),
        "first_within_10_percent": reached,
    }


def fig5(context: Context) -> dict[str, Any]:
    """Learning curves with and without pre-training; the trained policy's limit cycles."""
    from kutta.agents.trainer import evaluation_column
    from kutta.experiments.evaluation import evaluate_policy, write_evaluation
    from kutta.plotting.common import save_png
    from kutta.plotting.learning import learning_curves

    directory = context.directory("fig5")
    trained, seeds = context.out / runs.SURROGATE_STAGE, range(context.budget.seeds)
    low_fit = str(runs.fit_file(context.out, "low"))
    summary: dict[str, Any] = {"curves": {}, "trained": {}}
    for target in CURVE_TARGETS:
        column = evaluation_column(target)
        curves, bands = {}, {}
        for init in ("pretrain", "random"):
            family = runs.surrogate_family("low", init)
            dirs = [str(trained / runs.run_name(family, seed)) for seed in seeds]
            series = [read_metrics(d, column) for d in dirs]
            length = min(len(values) for _, values in series)
            stacked = np.array([values[:length] for _, values in series])
            label = "pre-trained" if init == "pretrain" else "random init"
            curves[label] = (series[0][0][:length], np.median(stacked, axis=0))
            bands[label] = (stacked.min(axis=0), stacked.max(axis=0))
            summary["curves"][f"{init}, u_t = {target}"] = _curve_summary(dirs, column)
        figure = learning_curves(
            curves,
            ylabel=f"episode reward at u_t = {target}",
            title=f"DPG on the low-speed surrogate (median, range over {len(seeds)} seed(s))",
            band=bands,
        )
        save_png(figure, directory / f"fig5ab-u{target:g}.png")
    policies = [(seed, init) for seed in seeds for init in ("pretrain", "random")]
    for seed, init in context.bar(policies, "[fig5] evaluations", len(policies)):
        report = evaluate_policy(
            runs.best_checkpoint(trained / runs.run_name(runs.surrogate_family("low", init), seed)),
            "sleigh",
            list(EVALUATION_TARGETS),
            low_fit,
            context.budget.evaluation_seconds,
            context.budget.evaluation_seconds / 2,
            executor=context.executor,
        )
        summary["trained"][f"{init}-s{seed}"] = report.metrics
        if seed == 0:
            write_evaluation(
                report,
                directory / f"fig5cd-{init}",
                title=f"trained on the low-speed surrogate ({init})",
            )
    return summary


def _swimmer_config(context: Context, stage: str, seed: int, start: Path | None) -> TrainConfig:
    """Swimmer stage ``stage`` at the budget's swimmer size, from checkpoint ``start`` (a
    transfer) or from its stage's own initialisation (None)."""
    budget = context.budget
    changes: dict[str, Any] = {}
    if start is not None:
        changes["init"] = dataclasses.replace(load_config(stage).init, checkpoint=str(start))
    return _config(
        stage,
        iterations=budget.swimmer_trajectories,
        updates_per_iteration=budget.swimmer_updates,
        selection=budget.selection(budget.swimmer_trajectories),
        seed=seed,
        **changes,
    )


def _swimmer_jobs(context: Context) -> tuple[dict[str, TrainJob], dict[str, str]]:
    """The swimmer stage's runs by name, and the surrogate run each transfer starts from."""
    budget, directory = context.budget, context.out / runs.SWIMMER_STAGE
    planned = []
    for seed in range(budget.seeds):
        planned += [(runs.transfer_family("low"), "low", seed), (runs.DIRECT, "", seed)]
    planned.append((runs.transfer_family("high"), "high", 0))
    jobs, needs = {}, {}
    for family, fit, seed in planned:
        name = runs.run_name(family, seed)
        if fit:
            source = runs.run_name(runs.surrogate_family(fit, "pretrain"), seed)
            best = runs.best_checkpoint(context.out / runs.SURROGATE_STAGE / source)
            config = _swimmer_config(context, "transfer", seed, best)
            needs[name] = source
        else:
            config = _swimmer_config(context, "direct-swimmer", seed, None)
        jobs[name] = TrainJob(config, str(directory / name))
    return jobs, needs


def swimmer(context: Context) -> dict[str, Any]:
    """Fine-tuning on the swimmer from both surrogates, and direct RL on the swimmer."""
    jobs, needs = _swimmer_jobs(context)
    context.directory(runs.SWIMMER_STAGE)
    return _run_jobs(context, runs.SWIMMER_STAGE, jobs, needs)


def _low_frequency_fraction(trace: Any, transient: float) -> float:
    """Share of u's variance below half the stroke frequency: burst-and-coast shows here."""
    keep = trace.times >= transient
    u = trace.u[keep] - np.mean(trace.u[keep])
    power = np.abs(np.fft.rfft(u)) ** 2
    frequencies = np.fft.rfftfreq(u.size, d=float(trace.times[1] - trace.times[0]))
    stroke = 1.0 / (2.0 * math.pi)  # the gaits' stroke frequency is near 1 rad/s
    total = float(power[1:].sum())
    return float(power[1:][frequencies[1:] < 0.5 * stroke].sum() / total) if total else 0.0


def fig678(context: Context) -> dict[str, Any]:
    """The swimmer policies before and after fine-tuning, and direct RL (Fig. 6-8)."""
    from kutta.experiments.evaluation import evaluate_policy, write_evaluation
    from kutta.plotting.common import save_png
    from kutta.plotting.learning import learning_curves

    directory = context.directory("fig678")
    surrogate_runs = context.out / runs.SURROGATE_STAGE
    swimmer_runs = context.out / runs.SWIMMER_STAGE
    planned = [(fit, seed) for seed in range(context.budget.seeds) for fit in ("low", "")]
    planned.append(("high", 0))
    policies = {}
    for fit, seed in planned:
        if not fit:
            policies[runs.run_name(runs.DIRECT, seed)] = swimmer_runs / runs.run_name(
                runs.DIRECT, seed
            )
            continue
        source = runs.run_name(runs.surrogate_family(fit, "pretrain"), seed)
        policies[runs.run_name(runs.surrogate_policy_family(fit), seed)] = surrogate_runs / source
        tuned = runs.run_name(runs.transfer_family(fit), seed)
        policies[tuned] = swimmer_runs / tuned
    summary: dict[str, Any] = {"evaluations": {}, "burst_and_coast": {}}
    for name, run in context.bar(policies.items(), "[fig678] policies", len(policies)):
        report = evaluate_policy(
            runs.best_checkpoint(run),
            "swimmer",
            list(EVALUATION_TARGETS),
            seconds=context.budget.evaluation_seconds,
            transient=context.budget.evaluation_seconds / 2,
            executor=context.executor,
        )
        summary["evaluations"][name] = report.metrics
        summary["burst_and_coast"][name] = [
            _low_frequency_fraction(trace, context.budget.evaluation_seconds / 2)
            for trace in report.traces
        ]
        if name.endswith("s0"):
            write_evaluation(report, directory / name, title=f"{name} on the swimmer")
    for figure_name, family in (
        ("fig6a", runs.transfer_family("low")),
        ("fig7a", runs.transfer_family("high")),
        ("fig8a", runs.DIRECT),
    ):
        curves = {}
        for run_dir in sorted(swimmer_runs.glob(runs.run_name(family, "*"))):
            iterations, values = read_metrics(run_dir, "episode_reward")
            curves[run_dir.name] = (iterations, values)
        save_png(
            learning_curves(
                curves, ylabel="episode reward (exploratory)", title=f"{family} on the swimmer"
            ),
            directory / f"{figure_name}.png",
        )
    return summary


def _track_case(case: tuple[str, str, str, float, float, float]) -> dict[str, Any]:
    """One track on the swimmer, ``(checkpoint, path, out, max_seconds, speed_gain,
    heading_gain)``: its metrics (picklable, for the executor's workers)."""
    from kutta.experiments.track_checkpoint import TrackingSettings, track_to_directory

    checkpoint, name, out, seconds, gain, heading_gain = case
    settings = TrackingSettings(
        "swimmer", max_seconds=seconds, speed_gain=gain, heading_gain=heading_gain
    )
    metrics: dict[str, Any] = track_to_directory(checkpoint, name, out, settings=settings)
    return metrics


def fig9(context: Context) -> dict[str, Any]:
    """Path tracking of a line, a sinusoid and a circle by the fine-tuned swimmer (Fig. 9).

    Every seed's fine-tuned low-speed policy tracks the three paths, the tracks side by side
    on the executor's workers; seed 0's runs are in ``fig9/PATH``, the others' in
    ``fig9/sSEED/PATH``. The summary maps each path to the metrics of every seed
    (``{path: {"s0": metrics, ...}}``).
    """
    from kutta.experiments.track_checkpoint import BUILTIN_PATHS

    directory = context.directory("fig9")
    summary: dict[str, Any] = {name: {} for name in BUILTIN_PATHS}
    planned = [(seed, name) for seed in range(context.budget.seeds) for name in BUILTIN_PATHS]
    cases = []
    seconds = context.budget.tracking_seconds
    for seed, name in planned:
        run = context.out / runs.SWIMMER_STAGE / runs.run_name(runs.transfer_family("low"), seed)
        out = directory / name if seed == 0 else directory / f"s{seed}" / name
        cases.append((str(runs.best_checkpoint(run)), name, str(out), seconds, 0.0, 0.0))
    with context.counter("[fig9] paths", len(cases)) as done:
        records = context.executor.map_scheduled(_track_case, cases, on_done=done)
    for (seed, name), record in zip(planned, records, strict=True):
        summary[name][f"s{seed}"] = record["metrics"]
    return summary


#: The reward of kutta's improved controller (beyond the paper, deviations 45): eq. (13)
#: with twice the paper's heading weights and the undershoot term, the weights the
#: ablation chose (docs/rl.md, "kutta's improved controller"; the same as
#: ``configs/improved-surrogate-dpg.toml``).
IMPROVED_REWARD = {"speed_undershoot": 2.0, "heading_squared": 1.0, "heading_absolute": 0.2}
#: Gain k [1/s] of the constant-heading speed loop the improved stage also puts around its
#: fine-tuned policies on the grid (deviations 48; docs/rl.md measured 0.02-0.1 alike).
IMPROVED_SPEED_GAIN = 0.05
#: Gain k_h [1/s] of the tracker's heading trim (deviations 49) in the improved stage's third
#: set of tracks (docs/tracking.md, "The heading trim").
IMPROVED_HEADING_GAIN = 0.05
#: The improved stage's track sets, (speed gain k, heading gain k_h): the paper's tracker,
#: the speed loop, and the speed loop with the heading trim.
IMPROVED_TRACK_LOOPS = (
    (0.0, 0.0),
    (IMPROVED_SPEED_GAIN, 0.0),
    (IMPROVED_SPEED_GAIN, IMPROVED_HEADING_GAIN),
)


def _improved(config: TrainConfig) -> TrainConfig:
    """``config`` with the improved controller's reward."""
    environment = dataclasses.replace(config.environment, reward=dict(IMPROVED_REWARD))
    return dataclasses.replace(config, environment=environment)


def _improved_jobs(context: Context) -> tuple[dict[str, TrainJob], dict[str, str]]:
    """The improved stage's runs by name, and the surrogate run each transfer starts from:
    the paper's surrogate and transfer runs (same budgets, seeds and pre-training) with
    :data:`IMPROVED_REWARD`."""
    budget, directory = context.budget, context.out / runs.IMPROVED_STAGE
    jobs, needs = {}, {}
    for seed in range(budget.seeds):
        source = runs.run_name(runs.IMPROVED_SURROGATE, seed)
        jobs[source] = TrainJob(
            _improved(_surrogate_config(context, "surrogate-dpg", "low", seed)),
            str(directory / source),
        )
        tuned = runs.run_name(runs.IMPROVED_TRANSFER, seed)
        config = _swimmer_config(
            context, "transfer", seed, runs.best_checkpoint(directory / source)
        )
        jobs[tuned] = TrainJob(_improved(config), str(directory / tuned))
        needs[tuned] = source
    return jobs, needs


def improved(context: Context) -> dict[str, Any]:
    """kutta's improved controller (beyond the paper): trained as the paper's pipeline is,
    with :data:`IMPROVED_REWARD`, then on the swimmer's evaluation grid beside the
    pipeline's fine-tuned policies (every one scored with the paper's eq. 13 weights)."""
    from kutta.envs.spec import EnvironmentSpec
    from kutta.experiments.controller_grid import PolicyController, SpeedLoopController
    from kutta.experiments.grid_runs import run_grid_eval
    from kutta.policy import Policy

    jobs, needs = _improved_jobs(context)
    directory = context.directory(runs.IMPROVED_STAGE)
    trained = _run_jobs(context, runs.IMPROVED_STAGE, jobs, needs)
    candidates = {name: directory / name for name in jobs}
    for seed in range(context.budget.seeds):
        name = runs.run_name(runs.transfer_family("low"), seed)
        candidates[name] = context.out / runs.SWIMMER_STAGE / name
    controllers: list[Any] = [
        PolicyController(Policy.load(runs.best_checkpoint(run)), name)
        for name, run in candidates.items()
        if runs.best_checkpoint(run).exists()
    ]
    spec = EnvironmentSpec.swimmer()
    controllers += [  # the fine-tuned improved policies with the speed loop around them
        SpeedLoopController(controller, IMPROVED_SPEED_GAIN, spec.dt)
        for controller in list(controllers)
        if controller.name.startswith(runs.IMPROVED_TRANSFER)
    ]
    context.log(f"[{runs.IMPROVED_STAGE}] {len(controllers)} controllers on the swimmer's grid")
    grid = run_grid_eval(
        controllers,
        spec,
        context.budget.grid(),
        directory / "grid",
        context.executor,
    )
    grid["out"] = Path(grid["out"]).relative_to(context.out).as_posix()  # as the run_dirs
    return {
        "reward": dict(IMPROVED_REWARD),
        "speed_gain": IMPROVED_SPEED_GAIN,
        "runs": trained,
        "grid": grid,
        "tracks": improved_tracks(context, directory),
    }


def track_set_names(gain: float, heading_gain: float) -> tuple[str, str]:
    """(key in the improved stage's summary, folder under ``tracks/``) of a track set:
    ``("k=K", "kK")`` or, with a heading trim, ``("k=K,k_h=H", "kK-hH")``."""
    if not heading_gain:
        return f"k={gain:g}", f"k{gain:g}"
    return f"k={gain:g},k_h={heading_gain:g}", f"k{gain:g}-h{heading_gain:g}"


def improved_tracks(context: Context, directory: Path) -> dict[str, Any]:
    """Every fine-tuned improved policy on every built-in path (the paper's three, the square
    and the figure-eight) with each of :data:`IMPROVED_TRACK_LOOPS`: the paper's tracker
    (k = 0), the speed loop (:data:`IMPROVED_SPEED_GAIN`) and the speed loop with the
    heading trim (:data:`IMPROVED_HEADING_GAIN`), into ``tracks/kK[-hH]/sSEED/PATH``.
    Returns ``{key: {path: {"sSEED": metrics}}}``, the keys of :func:`track_set_names`."""
    from kutta.experiments.track_checkpoint import TRACKING_PATHS

    planned = [
        (loops, seed, name)
        for loops in IMPROVED_TRACK_LOOPS
        for seed in range(context.budget.seeds)
        for name in TRACKING_PATHS
    ]
    cases: list[tuple[str, str, str, float, float, float]] = []
    summary: dict[str, dict[str, dict[str, Any]]] = {}
    seconds = context.budget.tracking_seconds
    for (gain, heading_gain), seed, name in planned:
        run = directory / runs.run_name(runs.IMPROVED_TRANSFER, seed)
        out = directory / "tracks" / track_set_names(gain, heading_gain)[1] / f"s{seed}" / name
        cases.append((str(runs.best_checkpoint(run)), name, str(out), seconds, gain, heading_gain))
    with context.counter(f"[{runs.IMPROVED_STAGE}] paths", len(cases)) as done:
        records = context.executor.map_scheduled(_track_case, cases, on_done=done)
    for (loops, seed, name), record in zip(planned, records, strict=True):
        per_path = summary.setdefault(track_set_names(*loops)[0], {}).setdefault(name, {})
        per_path[f"s{seed}"] = record["metrics"]
    return summary


#: The stages in the order they run, each with the function that runs it.
STAGES: dict[str, Callable[[Context], dict[str, Any]]] = {
    "fig2": fig2,
    "fig3": fig3,
    "surrogate": surrogate,
    "fig5": fig5,
    "swimmer": swimmer,
    "fig678": fig678,
    "fig9": fig9,
    runs.IMPROVED_STAGE: improved,
    baselines_stage.STAGE: baselines_stage.baselines,
}
