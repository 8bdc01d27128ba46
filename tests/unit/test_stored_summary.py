"""A tiny sleigh run against its stored summary, to a round-off tolerance.

Three DPG iterations of the surrogate stage on the Chaplygin sleigh (episodes, the one
rollout loop, the EnvironmentSpec, the replay buffer, the Adam fits, the curriculum, an
evaluation and the checkpoints), then one rollout chunk of the final actor with Gaussian
exploration. Every number of its summary is compared with
``tests/data/sleigh_quick_summary.json``: bit for bit on a CPU with the vector instruction
set the file was made on (it records it, :func:`vector_isa`), else to
:data:`RELATIVE_TOLERANCE`. A refactor that changes what the training computes fails here.
Across instruction sets the comparison cannot be exact: numba compiles the kernels for the
host CPU with fastmath, and the vector width (AVX2 or AVX-512) decides how a sum is split,
which moves the last digits; a real change moves the numbers by far more. The
swimmer is left out on purpose (its physics changes under the panel-method work; the
reproduction compares it).

After an intentional change of the numbers, regenerate the file and commit it with the
change that explains it::

    .venv/bin/python tests/unit/test_stored_summary.py
"""

from __future__ import annotations

import csv
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from kutta.agents import trainer
from kutta.agents.checkpoint import load_checkpoint
from kutta.agents.config import load_config
from kutta.agents.exploration import ExplorationSettings
from kutta.agents.rollout import EpisodeSpec, rollout_episodes
from kutta.envs.spec import EnvironmentSpec

SUMMARY_FILE = Path(__file__).resolve().parents[1] / "data" / "sleigh_quick_summary.json"

#: The run: 3 iterations of 3 ten-second trajectories, 2 updates of 100 samples each.
SETTINGS = [
    "seed=7",
    "iterations=3",
    "trajectories_per_iteration=3",
    "updates_per_iteration=2",
    "dpg.sample_size=100",
    "environment.episode_seconds=10.0",
    "checkpoint_every=3",
    "evaluate_every=3",
    "evaluation_targets=[1.0]",
    "init.actor=random",
    "tensorboard=false",
    "progress_bar=false",
    "curriculum.starts=[0, 2]",
    "curriculum.lows=[1.0, 0.8]",
    "curriculum.highs=[1.0, 1.2]",
    "curriculum.actor_freeze_iterations=1",
]


#: Relative tolerance of the comparison: round-off between CPUs is about 1e-11 here.
RELATIVE_TOLERANCE = 1e-8
#: Absolute floor of the comparison, for numbers near zero.
ABSOLUTE_TOLERANCE = 1e-10


def vector_isa() -> str:
    """The widest x86 vector instruction set LLVM targets here ("avx512", "avx2" or "other")."""
    import llvmlite.binding as llvm

    features = llvm.get_host_cpu_features()
    for name, key in (("avx512", "avx512f"), ("avx2", "avx2")):
        if features.get(key):
            return name
    return "other"


def _fingerprint(array: np.ndarray) -> list[float]:
    """Numbers that move when any entry of ``array`` does: sum, sum of squares, a weighted sum."""
    flat = np.ascontiguousarray(array, dtype=np.float64).ravel()
    ramp = np.linspace(1.0, 2.0, flat.size)
    return [float(flat.sum()), float(flat @ flat), float(ramp @ flat)]


def quick_summary(directory: Path) -> dict[str, Any]:
    """Run the tiny sleigh training in ``directory`` and summarise it (JSON-ready).

    Holds the metrics rows (without wall times, as ``metrics.csv`` writes them), a digest
    of every final weight, and for the rollout chunk each episode's total reward and final
    kinematics as exact float reprs.
    """
    config = load_config("surrogate-dpg", None, SETTINGS)
    result = trainer.train(config, directory / "run")
    with (directory / "run" / "metrics.csv").open() as handle:
        rows = [
            {key: value for key, value in row.items() if key not in trainer.TIME_COLUMNS}
            for row in csv.DictReader(handle)
        ]
    networks = load_checkpoint(directory / "run" / "checkpoints" / "final").networks
    weights = {
        f"{role}.{key}": _fingerprint(v) for role, net in networks.items() for key, v in net.items()
    }
    environment = EnvironmentSpec.sleigh("high-speed", episode_seconds=5.0)
    noise = ExplorationSettings("gaussian", deviation=0.2)
    episodes = [EpisodeSpec(seed, 0.5 + 0.4 * seed, exploration=noise) for seed in range(4)]
    trajectories = rollout_episodes(networks["actor"], environment, episodes)
    return {
        "vector_isa": vector_isa(),
        "best_reward": result.best_reward,
        "best_iteration": result.best_iteration,
        "metrics": [{key: float(value) for key, value in row.items() if value} for row in rows],
        "final_weights": weights,
        "rollout": [
            {
                "total_reward": t.total_reward,
                "final_observation": [float(v) for v in t.observations[-1]],
                "actions": _fingerprint(t.actions),
            }
            for t in trajectories
        ],
    }


def assert_close(actual: Any, expected: Any, where: str = "summary", exact: bool = False) -> None:
    """Equal structure, equal whole numbers and keys, floats equal (``exact``) or within
    the tolerances."""
    if isinstance(expected, dict):
        assert isinstance(actual, dict), where
        assert sorted(actual) == sorted(expected), f"{where}: keys differ"
        for key in expected:
            assert_close(actual[key], expected[key], f"{where}.{key}", exact)
    elif isinstance(expected, list):
        assert isinstance(actual, list), where
        assert len(actual) == len(expected), f"{where}: lengths differ"
        for index, (a, e) in enumerate(zip(actual, expected, strict=True)):
            assert_close(a, e, f"{where}[{index}]", exact)
    elif exact:
        assert actual == expected, f"{where}: {actual!r} != {expected!r} (bit for bit)"
    elif isinstance(expected, float) or isinstance(actual, float):
        assert abs(actual - expected) <= ABSOLUTE_TOLERANCE + RELATIVE_TOLERANCE * abs(expected), (
            f"{where}: {actual!r} != {expected!r}"
        )
    else:
        assert actual == expected, f"{where}: {actual!r} != {expected!r}"


def summary_text(summary: dict[str, Any]) -> str:
    """The summary as the stored file holds it."""
    return json.dumps(summary, indent=1, sort_keys=True) + "\n"


def test_tiny_sleigh_run_matches_the_stored_summary(tmp_path: Path) -> None:
    stored = json.loads(SUMMARY_FILE.read_text(encoding="utf-8"))
    # Through JSON, as stored: tuples become lists, floats keep every digit.
    actual = json.loads(summary_text(quick_summary(tmp_path)))
    same_isa = actual.pop("vector_isa") == stored.pop("vector_isa", None)
    try:
        assert_close(actual, stored, exact=same_isa)
    except AssertionError as error:
        raise AssertionError(
            f"the tiny sleigh run changed ({error}); if that is intended, regenerate "
            f"{SUMMARY_FILE.name} with `python {Path(__file__).name}` (see its docstring)"
        ) from None


def write_stored_summary() -> None:
    """Regenerate :data:`SUMMARY_FILE` from the current code."""
    with tempfile.TemporaryDirectory() as directory:
        SUMMARY_FILE.write_text(summary_text(quick_summary(Path(directory))), encoding="utf-8")
    print(f"wrote {SUMMARY_FILE}", file=sys.stderr)


if __name__ == "__main__":
    write_stored_summary()
