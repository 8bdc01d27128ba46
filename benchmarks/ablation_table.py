"""The ablation table of kutta's improved controller from a ``kutta grid-eval`` grid.csv.

Usage: ``.venv/bin/python benchmarks/ablation_table.py runs/ablation-grid/grid.csv``

Each controller named ``.../<variant>-s<seed>/checkpoints/<which>`` is a seed of a variant;
any other controller (the gait) is a row of its own. Per variant, the mean over its seeds of
the reward per step of eq. (13) with the paper's weights (the grid's) at each constant-heading
target, over the four heading steps and over the whole grid ([lowest, highest] seed), the
signed and absolute relative steady-speed error (mean over the targets, and the worst
target's absolute error) and the mean |theta_e| at constant heading.
Prints a Markdown table.
"""

from __future__ import annotations

import csv
import re
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

CONSTANT = ("u0.5", "u1", "u1.5", "u2", "u2.5")
NAME = re.compile(r"(?P<variant>[^/]+)-s(?P<seed>\d+)/checkpoints/(?P<which>\w+)$")


def _number(text: str) -> float:
    return float(text) if text not in ("", "None") else float("nan")


def summarise(rows: list[dict[str, str]]) -> dict[str, dict[str, list[float]]]:
    """Per variant, each column's values over its seeds."""
    by_controller: dict[str, dict[str, dict[str, str]]] = defaultdict(dict)
    for row in rows:
        by_controller[row["controller"]][row["case"]] = row
    table: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for controller, cases in by_controller.items():
        match = NAME.search(controller)
        variant = (
            f"{match['variant']} ({match['which']})"
            if match
            else f"tuned gait ({Path(controller).parent.name})"
        )
        column = table[variant]
        for case in CONSTANT:
            column[case].append(_number(cases[case]["reward_per_step"]))
        steps = [c for c in cases if c.startswith("u1.5 step")]
        column["steps"].append(
            float(np.mean([_number(cases[c]["reward_per_step"]) for c in steps]))
        )
        column["all"].append(_number(cases["all"]["reward_per_step"]))
        column["speed"].append(
            float(np.mean([_number(cases[c]["relative_speed_error"]) for c in CONSTANT]))
        )
        column["abs_speed"].append(
            float(np.mean([_number(cases[c]["abs_relative_speed_error"]) for c in CONSTANT]))
        )
        for case in CONSTANT:
            column[f"abs_speed {case}"].append(_number(cases[case]["abs_relative_speed_error"]))
        column["heading"].append(
            float(np.mean([_number(cases[c]["heading_error"]) for c in CONSTANT]))
        )
    return table


def markdown(table: dict[str, dict[str, list[float]]]) -> str:
    header = (
        "| variant | seeds | "
        + " | ".join(f"r/step {c}" for c in CONSTANT)
        + " | r/step steps | r/step all [range] | speed err | abs speed err | worst abs speed err"
        + " | mean abs theta_e |"
    )
    lines = [header, "|" + "---|" * (header.count("|") - 1)]
    for variant, column in table.items():
        cells = [f"{np.mean(column[c]):.3f}" for c in (*CONSTANT, "steps")]
        every = column["all"]
        cells.append(f"{np.mean(every):.3f} [{min(every):.3f}, {max(every):.3f}]")
        cells.append(f"{100 * np.mean(column['speed']):+.1f} %")
        cells.append(f"{100 * np.mean(column['abs_speed']):.1f} %")
        worst = max(float(np.mean(column[f"abs_speed {case}"])) for case in CONSTANT)
        cells.append(f"{100 * worst:.1f} %")
        cells.append(f"{np.mean(column['heading']):.3f}")
        lines.append(f"| {variant} | {len(every)} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(path: str) -> None:
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    sys.stdout.write(markdown(summarise(rows)))


if __name__ == "__main__":
    main(sys.argv[1])
