"""``report.md`` of ``kutta reproduce``: each of the paper's numbers beside kutta's.

Reads the stages' ``stage.json`` summaries and the training runs' ``metrics.csv`` (for their
wall times), so the report can be rewritten at any time from a (partial) reproduction; a
stage not yet run shows as such.
"""

from __future__ import annotations

import json
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from kutta._version import __version__
from kutta.agents.config import CURVE_TARGETS, EVALUATION_TARGETS
from kutta.experiments import runs
from kutta.experiments.context import Context
from kutta.experiments.training_jobs import read_metrics
from kutta.fileio import write_text

#: The paper's values the report compares against (Rodwell & Tallapragada 2023).
PAPER = {
    "swimmer u0, A = 1.0 [BL/s]": "0.606",
    "swimmer u0, A = 1.2 [BL/s]": "1.90",
    "low-speed fit (m, I, b, c_u, c_w)": "0.93, 0.98, 0.068, 0.041, 0.0043",
    "high-speed fit (m, I, b, c_u, c_w)": "0.36, 0.93, 0.17, 0.026, 0.058",
    "low-speed u0 error": "0.066",
    "high-speed u0 error": "3.11e-5",
    "epoch reward at u_t = 0.8, pre-trained": "about -350",
    "epoch reward at u_t = 0.8, random init": "about -800",
    "reward per step on the swimmer, curriculum": "better than -1",
    "reward per step on the swimmer, direct RL": "about -3",
}
#: The paper's costs (Intel Xeon Gold 6148F, TensorFlow/Keras).
PAPER_COSTS = {
    "one 100 s swimmer trajectory": "5.49 min",
    "1000 DPG updates": "16.1 min",
    "10 sleigh trajectories": "6.1 s",
    "fluid stage (150 trajectories, 7500 updates)": "about 16 h",
    "surrogate DPG run (3000 iterations, 30000 updates)": "not given (about 8 h at 16.1 min "
    "per 1000 updates)",
}


def _summaries(out: Path, stages: Sequence[str]) -> dict[str, dict[str, Any]]:
    found = {}
    for name in stages:
        marker = out / name / "stage.json"
        if marker.is_file():
            found[name] = json.loads(marker.read_text(encoding="utf-8"))
    return found


def _fmt(value: Any, digits: int = 3) -> str:
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def _median_metric(evaluations: dict[str, Any], family: str, index: int, key: str) -> str:
    values = [
        metrics[index][key]
        for name, metrics in evaluations.items()
        if runs.family_of(name) == family
    ]
    values = [v for v in values if v is not None]
    return _spread(values) if values else "-"


def _identification_rows(summary: dict[str, Any]) -> list[tuple[str, str]]:
    rows = []
    for label, fit in zip(("low-speed", "high-speed"), summary["fits"], strict=True):
        p = fit["params"]
        values = ", ".join(
            _fmt(p[k])
            for k in ("mass", "inertia", "constraint_distance", "damping_u", "damping_omega")
        )
        rows.append((f"{label} fit (m, I, b, c_u, c_w)", values))
        rows.append((f"{label} u0 error", _fmt(fit["u0"]["error"])))
    return rows


def _learning_rows(summary: dict[str, Any]) -> list[tuple[str, str]]:
    rows = []
    for init, label in (("pretrain", "pre-trained"), ("random", "random init")):
        target = CURVE_TARGETS[0]
        curve = summary["curves"][f"{init}, u_t = {target}"]
        rows.append(
            (
                f"epoch reward at u_t = {target}, {label}",
                f"{_spread(curve['final'], spec='.0f')}; within 10 % of it from iteration "
                f"{curve['first_within_10_percent']}",
            )
        )
    return rows


#: The stages beyond the paper, whose wall times the pipeline's total leaves out.
BEYOND_THE_PAPER = ("improved", "baselines")


def write_report(context: Context, stages: Sequence[str]) -> Path:
    """Write ``OUT/report.md`` from the finished stages' summaries; return its path."""
    out, budget = context.out, context.budget
    found = _summaries(out, stages)
    lines = [
        "# kutta reproduction of Rodwell & Tallapragada (2023)",
        "",
        f"kutta {__version__}, budget **{budget.name}** ({_budget_note(budget.name)}).",
        f"Budget: {json.dumps(budget.as_dict())}.",
        "",
        "## The paper's numbers beside kutta's",
        "",
        "| quantity | paper | kutta |",
        "|---|---|---|",
    ]
    kutta: dict[str, str] = {}
    if "fig2" in found:
        swimmer = found["fig2"]["summary"]["swimmer"]
        kutta["swimmer u0, A = 1.0 [BL/s]"] = _fmt(swimmer["A = 1.0"]["mean_u"])
        kutta["swimmer u0, A = 1.2 [BL/s]"] = _fmt(swimmer["A = 1.2"]["mean_u"])
    if "fig3" in found:
        kutta.update(_identification_rows(found["fig3"]["summary"]))
    if "fig5" in found:
        kutta.update(_learning_rows(found["fig5"]["summary"]))
    if "fig678" in found:
        evaluations = found["fig678"]["summary"]["evaluations"]
        per_step = "reward_per_step"
        kutta["reward per step on the swimmer, curriculum"] = ", ".join(
            f"u_t = {u}: {_median_metric(evaluations, runs.transfer_family('low'), i, per_step)}"
            for i, u in enumerate(EVALUATION_TARGETS)
        )
        kutta["reward per step on the swimmer, direct RL"] = ", ".join(
            f"u_t = {u}: {_median_metric(evaluations, runs.DIRECT, i, per_step)}"
            for i, u in enumerate(EVALUATION_TARGETS)
        )
    for key, paper in PAPER.items():
        lines.append(f"| {key} | {paper} | {kutta.get(key, 'not run yet')} |")
    lines += _detail_sections(found)
    lines += ["", "## Costs", "", "| what | paper | kutta |", "|---|---|---|"]
    for stage, record in found.items():
        lines.append(f"| stage {stage} | - | {record['seconds']:.0f} s |")
    paper_stages = [s for s in found if s not in BEYOND_THE_PAPER]
    pipeline = sum(found[s]["seconds"] for s in paper_stages)
    lines.append(
        f"| the paper's pipeline ({', '.join(paper_stages)}) | - | "
        f"{pipeline:.0f} s ({pipeline / 60:.1f} min) |"
    )
    measured = _run_costs(out, found)
    for key, value in PAPER_COSTS.items():
        lines.append(f"| {key} | {value} | {measured.get(key, 'see benchmarks/RESULTS.md')} |")
    lines += [
        "",
        "Stage times are wall times over every invocation that worked on the stage. When the "
        "surrogate and swimmer stages run in one invocation, the swimmer's training runs share "
        "the workers with the surrogate's from the start (each fine-tuning run as soon as its "
        "surrogate run has finished), so the surrogate stage's time includes them.",
    ]
    lines += ["", "## Figures", ""]
    lines += [
        f"- `{p.relative_to(out)}`"
        for p in sorted(out.glob("*/**/*.png"))
        if "checkpoints" not in p.parts
    ]
    path = out / "report.md"
    write_text(path, "\n".join(lines) + "\n")
    return path


def _budget_note(name: str) -> str:
    if name == "quick":
        return "reduced budgets: numbers are indicative, not the paper's protocol"
    if name == "full":
        return "the paper's budgets"
    return "a custom budget, given below"


def _elapsed(run_dir: Path) -> float | None:
    """Wall time of a training run [s]: its last ``elapsed_seconds``, or None if unreadable."""
    try:
        _, elapsed = read_metrics(run_dir, "elapsed_seconds")
    except (OSError, KeyError, ValueError):
        return None
    return float(elapsed[-1]) if elapsed.size else None


def _spread(values: Sequence[float], unit: str = "", spec: str = ".3g") -> str:
    """``median [min, max]`` (just the value for one), each formatted with ``spec``."""
    median = f"{statistics.median(values):{spec}}"
    if len(values) == 1:
        return median + unit
    return f"{median} [{min(values):{spec}}, {max(values):{spec}}]{unit}"


def _run_costs(out: Path, found: dict[str, dict[str, Any]]) -> dict[str, str]:
    """The run's own wall times beside the paper's costs, where it has the same unit of work."""
    low_surrogate = {runs.surrogate_family("low", init) for init in ("pretrain", "random")}
    transfers = {runs.transfer_family(fit) for fit in runs.FITS}
    costs: dict[str, str] = {}
    surrogate_key = "surrogate DPG run (3000 iterations, 30000 updates)"
    swimmer_key = "fluid stage (150 trajectories, 7500 updates)"
    for stage, families, key, unit in (
        (runs.SURROGATE_STAGE, low_surrogate, surrogate_key, "iterations"),
        (runs.SWIMMER_STAGE, transfers, swimmer_key, "trajectories"),
    ):
        if stage not in found:
            continue
        done = [
            (name, record)
            for name, record in found[stage]["summary"].items()
            if runs.family_of(name) in families
        ]
        minutes = [t / 60 for t in (_elapsed(out / stage / name) for name, _ in done) if t]
        if not minutes:
            continue
        sizes = sorted({record["iterations"] for _, record in done if "iterations" in record})
        costs[key] = (
            f"{_spread(minutes, ' min')} per run ({unit}: {', '.join(map(str, sizes))}; "
            "runs side by side on the executor's workers)"
        )
    return costs


def _detail_sections(found: dict[str, dict[str, Any]]) -> list[str]:
    lines: list[str] = []
    if "fig2" in found:
        lines += ["", "## Limit cycles (Fig. 2)", "", "| case | u0 |", "|---|---|"]
        expected = {"low-speed, A = 1.0": "0.794", "high-speed, A = 1.2": "1.862"}
        for case, u0 in found["fig2"]["summary"]["sleigh_u0"].items():
            note = expected.get(case, "-")
            lines.append(f"| sleigh {case} (deviations 4: {note}) | {u0:.4f} |")
        for case, cycle in found["fig2"]["summary"]["swimmer"].items():
            lines.append(
                f"| swimmer {case} | {cycle['mean_u']:.4f} (omega amplitude "
                f"{cycle['omega_amplitude']:.3f}, period {cycle['period']:.3f}) |"
            )
    if "fig5" in found:
        lines += [
            "",
            "## Trained surrogate policies (Fig. 5c/5d): mean u, |theta_e|",
            "",
            "| policy | u_t = 0.8 | u_t = 1.5 | u_t = 2.5 |",
            "|---|---|---|---|",
        ]
        for name, metrics in found["fig5"]["summary"]["trained"].items():
            cells = [f"{m['mean_u']:.3g}, {m['mean_abs_heading_error']:.3g} rad" for m in metrics]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    if "fig678" in found:
        summary = found["fig678"]["summary"]
        lines += [
            "",
            "## Swimmer policies (Fig. 6-8): reward per step, mean u, "
            "low-frequency share of u's variance (burst-and-coast)",
            "",
            "| policy | u_t = 0.8 | u_t = 1.5 | u_t = 2.5 |",
            "|---|---|---|---|",
        ]
        for name, metrics in summary["evaluations"].items():
            burst = summary["burst_and_coast"][name]
            cells = [
                f"{m['reward_per_step']:.3g}, u {m['mean_u']:.3g}, lf {b:.2f}"
                for m, b in zip(metrics, burst, strict=True)
            ]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    if "improved" in found:
        lines += _improved_section(found["improved"])
    if "baselines" in found:
        lines += _baselines_section(found["baselines"])
    if "fig9" in found:
        lines += [
            "",
            "## Path tracking (Fig. 9): median [range] over the fine-tuned policies' seeds",
            "",
            "| path | mean cross-track [BL] | max cross-track [BL] | mean abs(u - u_ref) "
            "[BL/s] | mean u - u_ref [BL/s] | completed |",
            "|---|---|---|---|---|---|",
        ]
        for name, per_seed in found["fig9"]["summary"].items():
            if "mean_cross_track" in per_seed:  # an older summary: seed 0 only
                per_seed = {"s0": per_seed}
            cells = [
                _spread([m[key] for m in per_seed.values()], spec=spec)
                for key, spec in (
                    ("mean_cross_track", ".3g"),
                    ("max_cross_track", ".3g"),
                    ("mean_speed_error", ".3g"),
                    ("mean_speed_bias", ".2f"),
                    ("fraction_completed", ".2f"),
                )
            ]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def _grid_rows(grid: dict[str, Any]) -> list[str]:
    """One table row per controller of a grid summary, then who wins each case."""
    lines = []
    for name, row in grid["controllers"].items():
        lines.append(
            f"| {name} | {row['reward_per_step']:.4f} | "
            f"{_fmt(row.get('abs_relative_speed_error'))} | {_fmt(row.get('heading_error'))} |"
        )
    if "win_table" in grid:
        lines += ["", "Who wins each case:", "", grid["win_table"].rstrip("\n")]
    return lines


_GRID_HEADER = [
    "| controller | reward per step | mean abs relative speed error | mean abs theta_e [rad] |",
    "|---|---|---|---|",
]


def _improved_section(record: dict[str, Any]) -> list[str]:
    """kutta's improved controller beside the pipeline's fine-tuned policies."""
    summary = record["summary"]
    grid = summary["grid"]
    weights = ", ".join(f"{k} = {v:g}" for k, v in summary["reward"].items())
    loop = summary.get("speed_gain")
    looped = (
        f" The rows `+ speed loop {loop:g}/s` put the constant-heading speed loop around the "
        "fine-tuned improved policies (deviations 48)."
        if loop
        else ""
    )
    lines = [
        "",
        "## kutta's improved controller on the swimmer's grid (beyond the paper)",
        "",
        f"Stage wall time {record['seconds']:.0f} s (not part of the pipeline's). The "
        f"pipeline's surrogate and transfer runs with the reward {weights} (deviations 45); "
        f"{grid['episodes_per_controller']} episodes per controller, scored with the paper's "
        f"eq. (13) weights whatever the training reward.{looped}",
        "",
        *_GRID_HEADER,
    ]
    return lines + _grid_rows(grid) + _target_rows(grid) + improved_track_rows(summary)


def relative_progress_speed(metrics: dict[str, Any]) -> float:
    """A tracking run's mean progress speed over its mean u_ref, minus 1 (u_ref being the
    progress speed minus that speed's bias), from its ``metrics.json`` metrics."""
    progress = float(metrics["mean_progress_speed"])
    return progress / (progress - float(metrics["mean_progress_speed_bias"])) - 1.0


def improved_track_rows(summary: dict[str, Any]) -> list[str]:
    """The improved policies' path tracking, per speed gain and path: the pursuit floor,
    the cross-track error above it and the progress speed against u_ref, over the seeds."""
    tracks = summary.get("tracks")
    if not tracks:
        return []
    lines = [
        "",
        "Path tracking on the swimmer by the fine-tuned improved policies (pure pursuit, "
        "d = 10 BL), without (k = 0, the paper's tracker) and with the speed loop of gain k "
        "(deviations 47), and with the heading trim of gain k_h (deviations 49): the ideal "
        "pursuer's mean cross-track error (the floor), the policies' mean cross-track error "
        "above it and their progress speed along the path against u_ref, median [range] over "
        "the seeds:",
        "",
        "| k [1/s] | k_h [1/s] | path | floor [BL] | above the floor [BL] | progress vs u_ref |",
        "|---|---|---|---|---|---|",
    ]
    for per_path in tracks.values():
        for name, per_seed in per_path.items():
            metrics = list(per_seed.values())
            gains = (metrics[0]["speed_gain"], metrics[0].get("heading_gain", 0.0))
            labels = " | ".join(f"{gain:g}" for gain in gains)
            floor = _spread([m["ideal_mean_cross_track"] for m in metrics], spec=".2f")
            above = [m["mean_cross_track"] - m["ideal_mean_cross_track"] for m in metrics]
            progress = [100 * relative_progress_speed(m) for m in metrics]
            lines.append(
                f"| {labels} | {name} | {floor} | {_spread(above, spec='+.2f')} "
                f"| {_spread(progress, ' %', spec='+.1f')} |"
            )
    return lines


def _target_rows(grid: dict[str, Any]) -> list[str]:
    """Per constant-heading target: each controller's steady speed error and mean
    abs(theta_e), the two numbers the improved controller's bars are on."""
    cases = grid.get("cases")
    if not cases:  # a summary written before the cases were kept
        return []
    targets = sorted(
        {
            (row["u_target"], case)
            for per_case in cases.values()
            for case, row in per_case.items()
            if row["u_target"] is not None and not row["heading_step_deg"]
        }
    )
    if not targets:
        return []
    lines = [
        "",
        "At constant heading, the steady speed error (u - u_t) / u_t and the mean abs(theta_e) "
        "[rad], per target:",
        "",
        "| controller | " + " | ".join(f"u_t = {u:g}" for u, _ in targets) + " |",
        "|---|" + "---|" * len(targets),
    ]
    for name, per_case in cases.items():
        cells = []
        for _, case in targets:
            row = per_case.get(case)
            if row is None or row["relative_speed_error"] is None:
                cells.append("-")
            else:
                error = 100 * row["relative_speed_error"]
                cells.append(f"{error:+.1f} % / {_fmt(row['heading_error'])}")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


def _baselines_section(record: dict[str, Any]) -> list[str]:
    """The controllers of the ``baselines`` stage on the swimmer's grid, and who wins."""
    summary = record["summary"]
    grid = summary["grid"]
    lines = [
        "",
        "## Controllers on one evaluation grid on the swimmer (beyond the paper)",
        "",
        f"Stage wall time {record['seconds']:.0f} s (not part of the pipeline's). "
        f"{grid['episodes_per_controller']} episodes per controller (docs/evaluation.md); "
        "reward per step of eq. (13) with the paper's weights, steady speed error after the "
        "transient, mean abs(theta_e).",
        "",
        *_GRID_HEADER,
    ]
    lines += _grid_rows(grid)
    costs = [
        f"{name} {stage}: {run['env_steps']} environment steps, {run['gradient_steps']} "
        f"gradient steps, {run['wall_seconds']:.0f} s"
        for name, per_stage in summary.get("sb3", {}).items()
        for stage, run in per_stage.items()
        if run.get("wall_seconds") is not None
    ]
    if costs:
        lines += ["", "SB3 budgets: " + "; ".join(costs) + "."]
    return lines
