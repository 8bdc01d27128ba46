"""``kutta grid-eval`` and ``kutta gait-search``: a run, its files, and refused input."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from kutta.cli import app
from kutta.envs.spec import EnvironmentSpec
from kutta.errors import ParameterError
from kutta.experiments.controller_grid import SELECTION_GRID
from kutta.experiments.gait import GaitSearchSettings, GaitTable, TunedGait, save_gait
from kutta.experiments.grid_runs import (
    grid_spec,
    load_controllers,
    resolve_grid,
    run_gait_search,
    search_settings,
)

SHIPPED = Path(__file__).resolve().parents[3] / "policies" / "quick-low-speed"
runner = CliRunner()


@pytest.fixture
def gait_file(tmp_path: Path) -> Path:
    path = tmp_path / "gait.json"
    save_gait(path, TunedGait(GaitTable((0.5, 2.5), (2.0, 4.0), (4.0, 3.0), (1.0, 1.0))))
    return path


def test_grid_eval_compares_a_policy_and_a_gait(tmp_path: Path, gait_file: Path) -> None:
    out = tmp_path / "out"
    result = runner.invoke(
        app,
        [
            "grid-eval",
            str(SHIPPED),
            "--gait",
            str(gait_file),
            "--grid",
            "selection",
            "--out",
            str(out),
            "--executor",
            "inprocess",
        ],
    )
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    names = [str(SHIPPED), str(gait_file)]
    assert set(summary["controllers"]) == set(names)
    assert summary["episodes_per_controller"] == len(SELECTION_GRID.episodes())
    assert set(summary["wins"]) == {c.name for c in SELECTION_GRID.cases} | {"all"}
    rows = list(csv.DictReader((out / "grid.csv").read_text().splitlines()))
    assert [r["controller"] for r in rows] == [n for n in names for _ in range(5)]
    best = max(names, key=lambda n: summary["controllers"][n]["reward_per_step"])
    assert summary["wins"]["all"] == [best]
    assert f"winner: {best}" in result.stderr
    assert (out / "wins.md").is_file()


CASES = {
    "nothing to evaluate": (["grid-eval", "--out", "run"], "at least one CHECKPOINT"),
    "bad backend": (
        ["grid-eval", str(SHIPPED), "--out", "run", "--backend", "robot"],
        "--backend must be one of sleigh, swimmer, got 'robot'",
    ),
    "sleigh params on the swimmer": (
        ["grid-eval", str(SHIPPED), "--out", "run", "--backend", "swimmer", "--sleigh-params", "x"],
        "--sleigh-params applies to --backend sleigh only",
    ),
    "sleigh params neither": (
        ["grid-eval", str(SHIPPED), "--out", "run", "--sleigh-params", "medium"],
        "--sleigh-params must be a preset (low-speed, high-speed) or a .toml file",
    ),
    "unknown grid": (
        ["grid-eval", str(SHIPPED), "--out", "run", "--grid", "tiny"],
        "--grid must be one of default, selection, got 'tiny'",
    ),
    "negative seed": (
        ["grid-eval", str(SHIPPED), "--out", "run", "--seed", "-1"],
        "--seed must be a whole number >= 0, got -1",
    ),
    "twice": (
        ["grid-eval", str(SHIPPED), str(SHIPPED), "--out", "run"],
        "given twice",
    ),
    "negative speed gain": (
        ["grid-eval", str(SHIPPED), "--out", "run", "--speed-gain", "-0.1"],
        "--speed-gain must be >= 0",
    ),
    "not a gait": (["grid-eval", "--gait", "file", "--out", "run"], "cannot read the gait file"),
    "not a checkpoint": (
        ["grid-eval", "file", "--out", "run"],
        "is neither a checkpoint directory",
    ),
    "out is a file": (["grid-eval", str(SHIPPED), "--out", "file"], "--out 'file' is a file"),
    "search params": (
        ["gait-search", "--out", "run", "--params", "medium"],
        "--params must be a preset",
    ),
    "search params missing": (
        ["gait-search", "--out", "run", "--params", "none.toml"],
        "--params 'none.toml' does not exist",
    ),
    "search target": (
        ["gait-search", "--out", "run", "--target", "0"],
        "--target must lie in (0, 10.0] BL/s, got 0.0",
    ),
    "search rounds": (
        ["gait-search", "--out", "run", "--rounds", "-1"],
        "--rounds must be a whole number >= 0, got -1",
    ),
    "search out": (["gait-search", "--out", "file"], "--out 'file' is a file"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_command_lines_are_refused_before_any_work(
    case: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    Path("file").write_text("not a policy\n")
    arguments, message = CASES[case]
    result = runner.invoke(app, [*arguments, "--executor", "inprocess"])
    assert result.exit_code == 2, result.output
    assert message in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_flags_become_environments_grids_and_settings(gait_file: Path) -> None:
    assert grid_spec("swimmer").backend == "swimmer"
    assert grid_spec("sleigh", "high-speed").params == EnvironmentSpec.sleigh("high-speed").params
    assert resolve_grid("default", [4, 5]).seeds == (4, 5)
    with pytest.raises(ParameterError, match="values must differ"):
        resolve_grid("default", [4, 4])
    settings = search_settings([2.0, 1.0], 3)
    assert settings.targets == (1.0, 2.0)
    assert settings.rounds == 3
    controllers = load_controllers([SHIPPED], [gait_file], grid_spec("sleigh"))
    assert [c.name for c in controllers] == [str(SHIPPED), str(gait_file)]
    with pytest.raises(ParameterError, match=r"dt = 0\.1 s; the grid runs at"):
        load_controllers([SHIPPED], [], EnvironmentSpec.sleigh("low-speed", dt=0.2))


def test_run_gait_search_writes_the_gait_and_its_table(tmp_path: Path) -> None:
    settings = GaitSearchSettings(
        targets=(1.0,),
        amplitudes=(1.0, 2.0),
        frequencies=(3.0,),
        gains=(1.0,),
        rounds=1,
        episodes=((5, 0.0),),
        episode_seconds=10.0,
        step_time=5.0,
    )
    summary = run_gait_search("low-speed", tmp_path / "search", settings)
    assert summary["episodes"] == 2 + 26
    assert summary["simulated_seconds"] == pytest.approx(280.0)
    rows = list(csv.DictReader((tmp_path / "search" / "search.csv").read_text().splitlines()))
    assert len(rows) == 1
    assert float(rows[0]["reward_per_step"]) >= float(rows[0]["coarse_reward_per_step"])
    assert summary["name"] == "tuned-gait-low-speed"
    gait = json.loads((tmp_path / "search" / "gait.json").read_text())
    assert gait["table"]["amplitude"] == [float(rows[0]["amplitude"])]
    assert math.isfinite(gait["search"]["wall_seconds"])
