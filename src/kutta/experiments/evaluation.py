"""Deterministic evaluation of a trained actor at several target speeds (Figs. 5c/5d-8).

Each episode starts from rest and runs the actor without exploration. Its summary drops
the first ``transient`` seconds (the paper drops 50 s) and reports the limit cycle
(:func:`kutta.sleigh.analyse`), the speed error against u_t and the heading error.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kutta.agents.config import EVALUATION_SEED
from kutta.agents.rollout import EpisodeSpec, Trajectory, rollout_episodes
from kutta.analysis import analyse
from kutta.errors import ParameterError
from kutta.experiments.policy_environment import choose_environment
from kutta.fileio import save_npz, write_json, write_text
from kutta.frames import wrap_angle
from kutta.parallel.executors import Executor
from kutta.plotting.learning import EvaluationTrace
from kutta.policy import Policy


@dataclass(frozen=True)
class EvaluationReport:
    """Traces and per-target metrics of one evaluation."""

    traces: list[EvaluationTrace]
    metrics: list[dict[str, float | None]]
    transient: float
    environment: dict[str, Any] | None = None

    def summary(self) -> dict[str, Any]:
        """A JSON-ready summary (with the environment, when known)."""
        summary: dict[str, Any] = {"transient_seconds": self.transient, "targets": self.metrics}
        if self.environment is not None:
            summary["environment"] = self.environment
        return summary


def trace_of(trajectory: Trajectory, u_target: float, theta_target: float) -> EvaluationTrace:
    """The :class:`EvaluationTrace` of a rollout trajectory."""
    infos = trajectory.infos
    return EvaluationTrace(
        u_target,
        infos["time"],
        infos["u"],
        infos["omega"],
        infos["theta"],
        theta_target,
        trajectory.rewards,
        infos["torque"],
    )


def trace_metrics(trace: EvaluationTrace, transient: float) -> dict[str, float | None]:
    """Limit cycle, speed and heading errors of ``trace`` after ``transient`` seconds."""
    window = float(trace.times[-1] - transient)
    cycle = analyse(trace.times, trace.u, trace.omega, window)
    keep = trace.times >= transient
    heading = np.abs(wrap_angle(trace.theta_target - trace.theta[keep]))
    return {
        "u_target": trace.u_target,
        "mean_u": cycle.mean_u,
        "relative_speed_error": (cycle.mean_u - trace.u_target) / trace.u_target
        if trace.u_target > 0
        else None,
        "mean_abs_heading_error": float(np.mean(heading)),
        "reward_per_step": float(np.mean(trace.rewards)),
        "reward_per_step_after_transient": float(np.mean(trace.rewards[keep[1:]])),
        "total_reward": float(np.sum(trace.rewards)),
        # None when omega does not cross its mean twice (strict JSON has no NaN)
        "period": cycle.period if math.isfinite(cycle.period) else None,
        "omega_amplitude": cycle.omega_amplitude,
        "u_amplitude": cycle.u_amplitude,
        "mean_abs_torque": float(np.mean(np.abs(trace.torque))),
    }


def evaluate_policy(
    checkpoint: str | os.PathLike[str],
    backend: str | None,
    targets: list[float],
    sleigh_params: str | None = None,
    seconds: float = 100.0,
    transient: float = 50.0,
    theta_target: float = 0.0,
    executor: Executor | None = None,
) -> EvaluationReport:
    """Run the checkpoint's actor deterministically from rest at each u_t in ``targets``.

    ``backend`` and ``sleigh_params`` default (None) to the environment the policy was
    trained on (:func:`~kutta.experiments.policy_environment.choose_environment`); the
    report's ``environment`` says which one ran. ``executor`` runs the episodes
    (in-process when omitted; the results do not depend on it).
    """
    policy = Policy.load(checkpoint)
    if policy.actor is None:
        raise ParameterError(f"{checkpoint} is not a checkpoint directory")
    chosen = choose_environment(policy, seconds, backend, sleigh_params)
    specs = [EpisodeSpec(EVALUATION_SEED, float(u), theta_target) for u in targets]
    trajectories = rollout_episodes(policy.actor, chosen.spec, specs, executor)
    traces = [trace_of(t, u, theta_target) for t, u in zip(trajectories, targets, strict=True)]
    metrics = [trace_metrics(t, transient) for t in traces]
    return EvaluationReport(traces, metrics, transient, chosen.describe())


def write_evaluation(
    report: EvaluationReport, out: str | os.PathLike[str], title: str = ""
) -> None:
    """Write ``evaluation.png``, ``metrics.json``, ``metrics.csv`` and ``traces.npz``."""
    from kutta.plotting.common import save_png
    from kutta.plotting.learning import policy_evaluation

    directory = Path(out)
    directory.mkdir(parents=True, exist_ok=True)
    save_png(
        policy_evaluation(report.traces, report.transient, title), directory / "evaluation.png"
    )
    write_json(directory / "metrics.json", report.summary())
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(report.metrics[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(report.metrics)
    write_text(directory / "metrics.csv", text.getvalue())
    arrays: dict[str, np.ndarray] = {}
    for trace in report.traces:
        for name in ("times", "u", "omega", "theta", "rewards", "torque"):
            arrays[f"u{trace.u_target:g}.{name}"] = getattr(trace, name)
    save_npz(directory / "traces.npz", **arrays)
