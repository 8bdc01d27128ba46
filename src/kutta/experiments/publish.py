"""A reproduction's trained policies as plain checkpoint folders, ready to use.

:func:`publish_policies` copies the ``best`` checkpoint (actor and critic, ``weights.npz``
and ``state.json``; no optimiser state) of each published run of a ``kutta reproduce``
folder into ``TO/<run name>/`` and writes ``TO/index.json`` and ``TO/README.md``, a table of
what each one is. Every folder is a kutta checkpoint: ``kutta evaluate``, ``kutta track``,
``kutta export``, ``kutta grid-eval`` and ``kutta.Policy.load`` take it as they take
``RUN/checkpoints/best``. ``policies/full/`` of the repository is the full reproduction's.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
from pathlib import Path
from typing import Any

from kutta.errors import ParameterError
from kutta.experiments import runs
from kutta.fileio import read_json_object, write_bytes, write_json, write_text

#: The published runs' families, by the stage directory that holds them: the surrogate
#: policies with pre-training, every swimmer policy (fine-tuned and direct RL), and
#: kutta's improved controller before and after fine-tuning.
PUBLISHED: dict[str, tuple[str, ...]] = {
    runs.SURROGATE_STAGE: (
        runs.surrogate_family("low", "pretrain"),
        runs.surrogate_family("high", "pretrain"),
    ),
    runs.SWIMMER_STAGE: (runs.transfer_family("low"), runs.transfer_family("high"), runs.DIRECT),
    runs.IMPROVED_STAGE: (runs.IMPROVED_SURROGATE, runs.IMPROVED_TRANSFER),
}
#: What each family is, for the index.
DESCRIPTIONS = {
    "low-pretrain": "DPG on the fitted low-speed surrogate, pre-trained actor (Fig. 5)",
    "high-pretrain": "DPG on the fitted high-speed surrogate, pre-trained actor",
    "transfer-low": "low-pretrain fine-tuned on the swimmer (Fig. 6)",
    "transfer-high": "high-pretrain fine-tuned on the swimmer (Fig. 7)",
    "direct": "DPG directly on the swimmer, no surrogate (Fig. 8)",
    "improved-low": "kutta's improved controller on the low-speed surrogate (deviations 45)",
    "improved-transfer-low": "improved-low fine-tuned on the swimmer, improved reward",
}
#: The files of a published checkpoint.
FILES = ("weights.npz", "state.json")


def publish_policies(
    out: str | os.PathLike[str], to: str | os.PathLike[str]
) -> list[dict[str, Any]]:
    """Copy the ``best`` checkpoint of every published run of reproduction ``out`` into
    ``to``; return the index entries (also written to ``to/index.json``).

    Each folder is replaced whole (written beside it, then renamed), so a killed call
    leaves every folder either the old one or the new one. A run without a ``best``
    checkpoint is skipped; a damaged one is refused.

    Raises:
        ParameterError: if ``out`` holds no published run, or a checkpoint is damaged.
    """
    from kutta.policy import Policy

    source, target = Path(out), Path(to)
    entries = []
    for stage, families in PUBLISHED.items():
        for run_dir in sorted((source / stage).glob("*-s*")):
            family = runs.family_of(run_dir.name)
            best = runs.best_checkpoint(run_dir)
            if family not in families or not (best / "weights.npz").is_file():
                continue
            policy = Policy.load(best)  # refuses a damaged checkpoint before copying it
            _replace_folder(best, target / run_dir.name)
            state = read_json_object(best / "state.json", "checkpoint state")
            environment = policy.environment
            entries.append(
                {
                    "name": run_dir.name,
                    "what": DESCRIPTIONS[family],
                    "source": f"{stage}/{run_dir.name}/checkpoints/best",
                    "backend": environment.backend if environment else None,
                    "reward": dataclasses.asdict(environment.task.reward) if environment else None,
                    "iteration": state.get("iteration"),
                    "best_reward": state.get("best_reward"),
                    "observation": list(policy.observation_fields),
                }
            )
    if not entries:
        raise ParameterError(f"{source} holds no trained run with a best checkpoint to publish")
    write_json(target / "index.json", {"reproduction": str(source), "policies": entries})
    write_text(target / "README.md", _readme(target, entries))
    return entries


def _replace_folder(best: Path, folder: Path) -> None:
    """``folder`` := the files of checkpoint ``best``, replaced in one rename."""
    folder.parent.mkdir(parents=True, exist_ok=True)
    fresh = folder.parent / f".{folder.name}.new"
    old = folder.parent / f".{folder.name}.old"
    for leftover in (fresh, old):
        shutil.rmtree(leftover, ignore_errors=True)
    fresh.mkdir()
    for name in FILES:
        write_bytes(fresh / name, (best / name).read_bytes())
    if folder.exists():
        folder.rename(old)
    fresh.rename(folder)
    shutil.rmtree(old, ignore_errors=True)


def _readme(target: Path, entries: list[dict[str, Any]]) -> str:
    swimmers = [e["name"] for e in entries if e["backend"] == "swimmer"]
    example = (target / (swimmers or [entries[0]["name"]])[0]).as_posix()
    lines = [
        "# Trained policies of a kutta reproduction",
        "",
        "Each folder is the `best` checkpoint (actor and critic) of one training run, copied by",
        "`kutta publish-policies`; `index.json` has the same table with the training reward",
        "weights. Use a folder as any checkpoint:",
        "",
        "```bash",
        f"kutta evaluate {example} --backend swimmer --out runs/eval",
        f"kutta track {example} --path circle --backend swimmer --out runs/track",
        "```",
        "",
        "| policy | what | trained on | iteration of best | best reward |",
        "|---|---|---|---|---|",
    ]
    for entry in entries:
        reward = entry["best_reward"]
        shown = f"{reward:.4g}" if isinstance(reward, int | float) else "-"
        lines.append(
            f"| `{entry['name']}` | {entry['what']} | {entry['backend']} | "
            f"{entry['iteration']} | {shown} |"
        )
    return "\n".join(lines) + "\n"
