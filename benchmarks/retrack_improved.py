"""Rerun the improved stage's path tracks of a published reproduction from its published
checkpoints, and put them into its stage summary and report.

``kutta reproduce`` runs the tracks inside the ``improved`` stage (``stages.improved_tracks``),
after training. When the stage gains a track set after a paper-budget run, this reruns every
set with that same function on the published best checkpoints (``policies/<budget>/``,
copies of the runs' ``checkpoints/best``) into ``--work``. It prints how far each metric of
a set the published summary already holds moved (0 when the tracks reproduce) and the new
track table; with ``--write`` it then writes the tracks into ``RESULTS/improved/tracks``,
the stage summary's ``tracks`` and the report's track table. Training, the grid and the
other stages are left as they are.

Run: ``.venv/bin/python benchmarks/retrack_improved.py docs/results/full policies/full``
(about 5 min on 2 cores). Not a speed benchmark: ``./dev bench`` does not run it.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path
from typing import Any

from kutta.experiments import runs, stages
from kutta.experiments.budgets import budget
from kutta.experiments.context import Context
from kutta.experiments.report import improved_track_rows
from kutta.fileio import write_json, write_text
from kutta.parallel import ProcessPoolExecutor

TABLE_START = "Path tracking on the swimmer by the fine-tuned improved policies"


def largest_change(old: dict[str, Any], new: dict[str, Any]) -> float:
    """The largest absolute difference of a numeric metric between two track summaries of
    one set (``{path: {"sSEED": metrics}}``), over the entries both hold."""
    change = 0.0
    for path, per_seed in old.items():
        for seed, metrics in per_seed.items():
            for key, value in metrics.items():
                other = new[path][seed].get(key)
                if isinstance(value, float) and isinstance(other, float):
                    change = max(change, abs(value - other))
    return change


def replace_table(report: str, rows: list[str]) -> str:
    """``report`` with its improved track table (the paragraph that starts with
    :data:`TABLE_START`, and the table after it) replaced by ``rows``."""
    lines = report.split("\n")
    start = next(i for i, line in enumerate(lines) if line.startswith(TABLE_START))
    end = start + 2  # past the paragraph's blank line, to the end of the table
    while end < len(lines) and lines[end].startswith("|"):
        end += 1
    return "\n".join(lines[:start] + rows + lines[end:])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path, help="a published reproduction folder")
    parser.add_argument("policies", type=Path, help="its published policies")
    parser.add_argument("--work", type=Path, default=Path("runs/retrack-improved"))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--write", action="store_true", help="write into RESULTS (else: print)")
    args = parser.parse_args()
    record = json.loads((args.results / runs.IMPROVED_STAGE / "stage.json").read_text())
    context = Context(args.work, budget(record["budget"]), ProcessPoolExecutor(args.workers), print)
    directory = context.directory(runs.IMPROVED_STAGE)
    for seed in range(context.budget.seeds):
        name = runs.run_name(runs.IMPROVED_TRANSFER, seed)
        best = runs.best_checkpoint(directory / name)
        if not best.exists():
            shutil.copytree(args.policies / name, best)
    tracks = stages.improved_tracks(context, directory)
    for loops, published in record["summary"].get("tracks", {}).items():
        print(f"{loops}: largest change of a metric {largest_change(published, tracks[loops]):.3g}")
    rows = improved_track_rows({"tracks": tracks})
    print("\n".join(rows))
    if not args.write:
        return
    target = args.results / runs.IMPROVED_STAGE / "tracks"
    shutil.rmtree(target, ignore_errors=True)
    shutil.copytree(directory / "tracks", target)
    record["summary"]["tracks"] = tracks
    write_json(args.results / runs.IMPROVED_STAGE / "stage.json", record)
    report = args.results / "report.md"
    write_text(report, replace_table(report.read_text(encoding="utf-8"), rows[1:]))


if __name__ == "__main__":
    main()
