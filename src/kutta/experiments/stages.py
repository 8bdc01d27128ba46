"""The stages of ``kutta reproduce`` (see :mod:`kutta.experiments.reproduce`).

Each stage takes the :class:`~kutta.experiments.reproduce.Context`, writes its files into
its own directory and returns a JSON-ready summary of the numbers the report needs.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from kutta.experiments.training_jobs import TrainJob, read_metrics, run_all

if TYPE_CHECKING:
    from kutta.experiments.reproduce import Context

#: Target speeds of the paper's evaluations (Fig. 5c, 6, 7, 8) [BL/s].
EVALUATION_TARGETS = (0.8, 1.5, 2.5)


def _sine(amplitude: float, times: np.ndarray) -> np.ndarray:
    """``A sin t``."""
    return np.asarray(amplitude * np.sin(times))


def fig2(context: Context) -> dict[str, Any]:
    """Limit cycles: the sleigh (Fig. 2a, PAPER-NOTES 4) and the swimmer (Fig. 2b)."""
    from kutta.panel.swimmer import SwimmerParams, simulate_forced
    from kutta.plotting.common import save_png
    from kutta.plotting.sleigh import serpentine_and_limit_cycle
    from kutta.plotting.swimmer import swimmer_figure
    from kutta.sleigh import SleighParams, analyse, simulate

    directory = context.directory("fig2")
    summary: dict[str, Any] = {"sleigh_u0": {}, "swimmer": {}}
    for preset, amplitude in (("low-speed", 1.0), ("high-speed", 1.2)):
        forcing = functools.partial(_sine, amplitude)
        t, states, _ = simulate(SleighParams.preset(preset), forcing, 400.0)
        summary["sleigh_u0"][f"{preset}, A = {amplitude}"] = analyse(
            t, states[:, 0], states[:, 1], 100.0
        ).mean_u
        if preset == "high-speed":
            shown = t <= 100.0
            cycle = analyse(t[shown], states[shown, 0], states[shown, 1], 50.0)
            figure = serpentine_and_limit_cycle(
                t[shown],
                states[shown],
                cycle,
                2 * math.pi,
                title="Chaplygin sleigh, tau = 1.2 sin t",
            )
            save_png(figure, directory / "fig2a.png")
    for amplitude in (1.0, 1.2):
        run = simulate_forced(SwimmerParams(), amplitude, 100.0)
        cycle = analyse(run.t, run.u, run.omega, 40.0)
        summary["swimmer"][f"A = {amplitude}"] = {**cycle.as_dict(), "seconds": run.wall_seconds}
        if amplitude == 1.0:
            start = int(np.searchsorted(run.t, run.t[-1] - 40.0))
            figure = swimmer_figure(
                run.x,
                run.y,
                run.u,
                run.omega,
                run.wake_positions,
                run.wake_circulations,
                window_start=start,
            )
            figure.suptitle("Free swimmer (NACA 0018, 100 panels), tau = sin t")
            save_png(figure, directory / "fig2b.png")
    return summary


def fig3(context: Context) -> dict[str, Any]:
    """The swimmer's data sets at A = 1.0 and 1.2 and the fitted surrogates (Fig. 3)."""
    from kutta.identify.dataset import DatasetRequest, build_datasets, save_dataset
    from kutta.identify.report import fit_report, write_fit_report

    directory = context.directory("fig3")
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
    (directory / "params.toml").replace(directory / "low-speed.toml")
    (directory / "params-2.toml").replace(directory / "high-speed.toml")
    return {
        "fits": [{key: fit[key] for key in ("params", "u0", "residual")} for fit in report.fits]
    }


def _surrogate_jobs(context: Context) -> dict[str, TrainJob]:
    budget, fits = context.budget, context.out / "fig3"
    common = (
        f"iterations={budget.surrogate_iterations}",
        f"curriculum.starts={list(budget.curriculum_starts)}",
        f"evaluate_every={budget.evaluate_every}",
    )
    runs = context.out / "surrogate"
    jobs = {}
    for seed in range(budget.seeds):
        low = (*common, f"environment.sleigh_params={fits / 'low-speed.toml'}", f"seed={seed}")
        jobs[f"low-pretrain-s{seed}"] = TrainJob(
            "surrogate-dpg", str(runs / f"low-pretrain-s{seed}"), low
        )
        jobs[f"low-random-s{seed}"] = TrainJob(
            "surrogate-dpg-random-init", str(runs / f"low-random-s{seed}"), low
        )
    high = (*common, f"environment.sleigh_params={fits / 'high-speed.toml'}", "seed=0")
    jobs["high-pretrain-s0"] = TrainJob("surrogate-dpg", str(runs / "high-pretrain-s0"), high)
    return jobs


def _run_jobs(context: Context, stage: str, jobs: dict[str, TrainJob]) -> dict[str, Any]:
    """Run a stage's named training jobs side by side; their results by name."""
    context.directory(stage)
    results = run_all(list(jobs.values()), context.executor)
    return dict(zip(jobs, results, strict=True))


def surrogate(context: Context) -> dict[str, Any]:
    """DPG on the fitted surrogates: pre-trained and randomly initialised (Fig. 5a/5b)."""
    return _run_jobs(context, "surrogate", _surrogate_jobs(context))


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
    from kutta.agents.evaluation import evaluate_policy, write_evaluation
    from kutta.agents.trainer import evaluation_column
    from kutta.plotting.common import save_png
    from kutta.plotting.learning import learning_curves

    directory = context.directory("fig5")
    runs, seeds = context.out / "surrogate", range(context.budget.seeds)
    low_fit = str(context.out / "fig3" / "low-speed.toml")
    summary: dict[str, Any] = {"curves": {}, "trained": {}}
    for target in (0.8, 2.5):
        column = evaluation_column(target)
        curves, bands = {}, {}
        for init in ("pretrain", "random"):
            dirs = [str(runs / f"low-{init}-s{seed}") for seed in seeds]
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
    for seed in seeds:
        for init in ("pretrain", "random"):
            report = evaluate_policy(
                runs / f"low-{init}-s{seed}" / "checkpoints" / "best",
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


def _swimmer_jobs(context: Context) -> dict[str, TrainJob]:
    budget, runs = context.budget, context.out / "swimmer"
    common = (
        f"iterations={budget.swimmer_trajectories}",
        f"updates_per_iteration={budget.swimmer_updates}",
    )
    surrogate_runs = context.out / "surrogate"
    jobs = {}
    for seed in range(budget.seeds):
        best = surrogate_runs / f"low-pretrain-s{seed}" / "checkpoints" / "best"
        jobs[f"transfer-low-s{seed}"] = TrainJob(
            "transfer",
            str(runs / f"transfer-low-s{seed}"),
            (*common, f"init.checkpoint={best}", f"seed={seed}"),
        )
        jobs[f"direct-s{seed}"] = TrainJob(
            "direct-swimmer", str(runs / f"direct-s{seed}"), (*common, f"seed={seed}")
        )
    best = surrogate_runs / "high-pretrain-s0" / "checkpoints" / "best"
    jobs["transfer-high-s0"] = TrainJob(
        "transfer", str(runs / "transfer-high-s0"), (*common, f"init.checkpoint={best}", "seed=0")
    )
    return jobs


def swimmer(context: Context) -> dict[str, Any]:
    """Fine-tuning on the swimmer from both surrogates, and direct RL on the swimmer."""
    return _run_jobs(context, "swimmer", _swimmer_jobs(context))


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
    from kutta.agents.evaluation import evaluate_policy, write_evaluation
    from kutta.plotting.common import save_png
    from kutta.plotting.learning import learning_curves

    directory = context.directory("fig678")
    surrogate_runs, swimmer_runs = context.out / "surrogate", context.out / "swimmer"
    policies = {}
    for seed in range(context.budget.seeds):
        policies[f"low-surrogate-s{seed}"] = surrogate_runs / f"low-pretrain-s{seed}"
        policies[f"transfer-low-s{seed}"] = swimmer_runs / f"transfer-low-s{seed}"
        policies[f"direct-s{seed}"] = swimmer_runs / f"direct-s{seed}"
    policies["high-surrogate-s0"] = surrogate_runs / "high-pretrain-s0"
    policies["transfer-high-s0"] = swimmer_runs / "transfer-high-s0"
    summary: dict[str, Any] = {"evaluations": {}, "burst_and_coast": {}}
    for name, run in policies.items():
        report = evaluate_policy(
            run / "checkpoints" / "best",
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
    for figure_name, runs in (
        ("fig6a", "transfer-low"),
        ("fig7a", "transfer-high"),
        ("fig8a", "direct"),
    ):
        curves = {}
        for run_dir in sorted(swimmer_runs.glob(f"{runs}-s*")):
            iterations, values = read_metrics(run_dir, "episode_reward")
            curves[run_dir.name] = (iterations, values)
        save_png(
            learning_curves(
                curves, ylabel="episode reward (exploratory)", title=f"{runs} on the swimmer"
            ),
            directory / f"{figure_name}.png",
        )
    return summary


def fig9(context: Context) -> dict[str, Any]:
    """Path tracking of a line, a sinusoid and a circle by the fine-tuned swimmer (Fig. 9).

    Every seed's fine-tuned low-speed policy tracks the three paths; seed 0's runs are in
    ``fig9/PATH``, the others' in ``fig9/sSEED/PATH``. The summary maps each path to the
    metrics of every seed (``{path: {"s0": metrics, ...}}``).
    """
    from kutta.experiments.track_checkpoint import BUILTIN_PATHS, track_to_directory

    directory = context.directory("fig9")
    summary: dict[str, Any] = {name: {} for name in BUILTIN_PATHS}
    for seed in range(context.budget.seeds):
        run = context.out / "swimmer" / f"transfer-low-s{seed}"
        for name in BUILTIN_PATHS:
            record = track_to_directory(
                run / "checkpoints" / "best",
                name,
                directory / name if seed == 0 else directory / f"s{seed}" / name,
                backend="swimmer",
                max_seconds=context.budget.tracking_seconds,
            )
            summary[name][f"s{seed}"] = record["metrics"]
    return summary


def relative(path: Path, root: Path) -> str:
    """``path`` relative to ``root`` (for links in the report)."""
    return str(path.relative_to(root))
