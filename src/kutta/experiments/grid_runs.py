"""What ``kutta grid-eval`` and ``kutta gait-search`` run: environments from flags,
controllers from files, and their output folders (``docs/evaluation.md``)."""

from __future__ import annotations

import csv
import dataclasses
import io
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from kutta import checks
from kutta.envs.spec import BACKENDS, EnvironmentSpec
from kutta.envs.task import TARGET_SPEED_MAX
from kutta.errors import ParameterError
from kutta.experiments.controller_grid import (
    ALL_CASES,
    DEFAULT_GRID,
    SELECTION_GRID,
    Controller,
    EvaluationGrid,
    PolicyController,
    SpeedLoopController,
    check_policy_fits,
    evaluate_grid,
    format_win_table,
    win_table,
    write_grid_results,
)
from kutta.experiments.gait import (
    PARAMETERS,
    GaitSearchSettings,
    load_gait,
    search_gait,
    write_search,
)
from kutta.fileio import write_text
from kutta.parallel.executors import Executor
from kutta.policy import Policy
from kutta.sleigh import PRESET_NAMES, resolve_params

#: The grids ``kutta grid-eval --grid`` names.
GRIDS = {"default": DEFAULT_GRID, "selection": SELECTION_GRID}


def grid_spec(backend: str, sleigh_params: str | None = None) -> EnvironmentSpec:
    """The environment of ``--backend`` (the paper's dt, tau_m; ``--sleigh-params`` a preset
    or a ``.toml`` file for the sleigh, the low-speed preset by default)."""
    if backend not in BACKENDS:
        raise ParameterError(f"--backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if backend == "swimmer":
        if sleigh_params is not None:
            raise ParameterError("--sleigh-params applies to --backend sleigh only")
        return EnvironmentSpec.swimmer()
    return EnvironmentSpec.sleigh(sleigh_parameters("--sleigh-params", sleigh_params))


def sleigh_parameters(flag: str, value: str | None) -> Any:
    """A sleigh preset name or an existing ``.toml`` file, checked for the flag ``flag``."""
    if value is None:
        return "low-speed"
    if value in PRESET_NAMES:
        return value
    if Path(value).suffix != ".toml":
        raise ParameterError(
            f"{flag} must be a preset ({', '.join(PRESET_NAMES)}) or a .toml file, got {value!r}"
        )
    return resolve_params(checks.input_file(flag, value))


def resolve_grid(name: str, seeds: Sequence[int] | None = None) -> EvaluationGrid:
    """The grid ``--grid`` names, with ``--seed`` values instead of its seeds if given."""
    if name not in GRIDS:
        raise ParameterError(f"--grid must be one of {', '.join(GRIDS)}, got {name!r}")
    grid = GRIDS[name]
    bad = [seed for seed in seeds or () if seed < 0]
    if bad:
        raise ParameterError(f"--seed must be a whole number >= 0, got {bad[0]}")
    if seeds and len(set(seeds)) != len(seeds):
        raise ParameterError(f"--seed values must differ, got {list(seeds)}")
    if seeds:
        return EvaluationGrid(**{**grid.describe(), "seeds": tuple(seeds)})
    return grid


def load_controllers(
    checkpoints: Sequence[str | os.PathLike[str]],
    gaits: Sequence[str | os.PathLike[str]],
    spec: EnvironmentSpec,
    speed_gain: float = 0.0,
) -> list[Controller]:
    """Controllers of checkpoint folders / exported policies and gait files, each named
    by its path; with ``speed_gain`` k > 0 each policy runs inside a
    :class:`~kutta.experiments.controller_grid.SpeedLoopController` of gain k (the gaits
    as they are: they choose their stroke by u_t).

    Raises:
        ParameterError: none given, a path given twice, a damaged file, a policy
            whose dt or tau_m is not ``spec``'s, or a negative ``speed_gain``.
    """
    gain = checks.non_negative("--speed-gain", speed_gain)
    paths = [str(p) for p in (*checkpoints, *gaits)]
    if not paths:
        raise ParameterError("give at least one CHECKPOINT or --gait GAIT.json to evaluate")
    repeated = sorted({p for p in paths if paths.count(p) > 1})
    if repeated:
        raise ParameterError(f"each controller once, please: {', '.join(repeated)} given twice")
    controllers: list[Controller] = []
    for path in checkpoints:
        policy = Policy.load(path)
        check_policy_fits(policy, spec)
        controller: Controller = PolicyController(policy, str(path))
        if gain > 0.0:
            controller = SpeedLoopController(controller, gain, spec.dt)
        controllers.append(controller)
    for path in gaits:
        gait = load_gait(path)
        gait.name = str(path)
        controllers.append(gait)
    return controllers


#: The fields of each case that :func:`run_grid_eval`'s summary keeps.
CASE_FIELDS = (
    "u_target",
    "heading_step_deg",
    "reward_per_step",
    "relative_speed_error",
    "heading_error",
)


def run_grid_eval(
    controllers: Sequence[Controller],
    spec: EnvironmentSpec,
    grid: EvaluationGrid,
    out: str | os.PathLike[str],
    executor: Executor | None = None,
) -> dict[str, Any]:
    """Evaluate every controller on ``grid``, write ``out`` (:func:`write_grid_results`)
    and return a JSON-ready summary: each controller's aggregate row and wall time, and
    the win table when there are several."""
    results = [evaluate_grid(c, spec, grid, executor) for c in controllers]
    write_grid_results(results, out)
    summary: dict[str, Any] = {
        "out": str(out),
        "environment": results[0].environment,
        "episodes_per_controller": len(grid.episodes()),
        "controllers": {
            r.controller: {
                **{k: v for k, v in r.to_rows()[-1].items() if k not in ("controller", "case")},
                "wall_seconds": r.wall_seconds,
            }
            for r in results
        },
    }
    summary["cases"] = {  # each case's row, without the aggregate
        r.controller: {row["case"]: {k: row[k] for k in CASE_FIELDS} for row in r.to_rows()[:-1]}
        for r in results
    }
    if len(results) > 1:
        wins = win_table(results)
        summary["wins"] = {w.case: list(w.winners) for w in wins}
        summary["win_table"] = format_win_table(wins)
    return summary


def winner_of_all(summary: dict[str, Any]) -> str:
    """One line naming who wins over all cases (or that there is one controller)."""
    wins = summary.get("wins")
    if not wins:
        return f"one controller: {next(iter(summary['controllers']))}"
    winners = wins[ALL_CASES]
    return ("tie: " if len(winners) > 1 else "winner: ") + ", ".join(winners)


def search_settings(targets: Sequence[float] | None, rounds: int) -> GaitSearchSettings:
    """The default search with ``--target`` values (if given) and ``--rounds``."""
    if rounds < 0:
        raise ParameterError(f"--rounds must be a whole number >= 0, got {rounds}")
    bad = [u for u in targets or () if not 0.0 < u <= TARGET_SPEED_MAX]
    if bad:
        raise ParameterError(f"--target must lie in (0, {TARGET_SPEED_MAX}] BL/s, got {bad[0]}")
    settings = dataclasses.replace(GaitSearchSettings(), rounds=rounds)
    if targets:
        settings = dataclasses.replace(settings, targets=tuple(targets))
    return settings


def run_gait_search(
    params: str | None,
    out: str | os.PathLike[str],
    settings: GaitSearchSettings,
    executor: Executor | None = None,
) -> dict[str, Any]:
    """Search the gait on the sleigh ``params`` (``--params``), write ``gait.json`` and
    ``search.csv`` into ``out``; return a JSON-ready summary with the search's cost. The
    gait is called ``tuned-gait-<preset or file stem>``."""
    spec = EnvironmentSpec.sleigh(sleigh_parameters("--params", params))
    name = f"tuned-gait-{Path(params or 'low-speed').stem}"
    result = search_gait(spec, settings, executor, name)
    path = write_search(result, out)
    described = result.describe()
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(["u_target", *PARAMETERS, "coarse_reward_per_step", "reward_per_step"])
    for row in described["targets"]:
        tuned = row["tuned"]
        values = [tuned[name] for name in PARAMETERS]
        writer.writerow(
            [row["u_target"], *values, row["coarse_reward_per_step"], row["reward_per_step"]]
        )
    write_text(Path(out) / "search.csv", text.getvalue())
    return {
        "gait": str(path),
        "name": name,
        "params": params or "low-speed",
        "episodes": result.episodes,
        "simulated_seconds": result.episodes * settings.episode_seconds,
        "wall_seconds": result.wall_seconds,
        "table": result.gait.table.to_dict(),
    }
