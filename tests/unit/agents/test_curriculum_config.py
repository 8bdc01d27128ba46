"""The curriculum schedule and the configuration's validation messages."""

from __future__ import annotations

import pytest

from kutta.agents.config import config_to_toml, load_config, parse_override
from kutta.agents.curriculum import Curriculum
from kutta.errors import ParameterError


def test_paper_schedule() -> None:
    curriculum = Curriculum()
    assert curriculum.target_range(0) == curriculum.target_range(499) == (1.0, 1.0)
    assert curriculum.target_range(500) == (0.8, 1.2)
    assert curriculum.target_range(1000) == (0.6, 1.6)
    assert curriculum.target_range(1500) == curriculum.target_range(2499) == (0.4, 2.0)
    assert curriculum.target_range(2500) == curriculum.target_range(10_000) == (0.2, 3.0)
    assert curriculum.alpha(9, 0.01) == 0.0
    assert curriculum.alpha(10, 0.01) == 0.01


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["dpg.gamma=2"], "dpg.gamma must lie in \\[0, 1\\], got 2.0"),
        (["dpg.precision=float16"], "dpg.precision must be one of float64, float32"),
        (["dpg.gama=0.9"], "unknown setting\\(s\\) gama in \\[dpg\\]; allowed: .*gamma"),
        (["seed=1.5"], "seed must be a whole number, got 1.5"),
        (["exploration.kind=greedy"], "exploration.kind must be one of epsilon-greedy"),
        (["iterations=0"], "iterations must be a whole number >= 1, got 0"),
        (["curriculum.starts=[0, 10]"], "must be non-empty lists of one length"),
        (
            ["curriculum.starts=[5]", "curriculum.lows=[1]", "curriculum.highs=[1]"],
            "must begin at 0",
        ),
        (["environment.backend=fluid"], "environment.backend must be one of sleigh, swimmer"),
        (["init.actor=checkpoint"], "init.checkpoint must name a checkpoint"),
        (["stage=transfer"], "stage cannot be overridden"),
        (["alpha"], "--set expects key=value"),
    ],
)
def test_bad_settings_are_named(overrides: list[str], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        load_config("surrogate-dpg", None, overrides)


def test_stage_defaults_and_round_trip(tmp_path) -> None:  # type: ignore[no-untyped-def]
    transfer = load_config("transfer")
    budget = (transfer.trajectories_per_iteration, transfer.updates_per_iteration)
    assert (transfer.environment.backend, *budget, transfer.iterations) == ("swimmer", 1, 50, 150)
    assert (transfer.exploration.kind, transfer.exploration.deviation) == ("gaussian", 0.2)
    config = load_config(
        "surrogate-dpg", None, ["dpg.alpha=0.02", "curriculum.lows=[1, 0.8, 0.6, 0.4, 0.1]"]
    )
    assert config.dpg.alpha == 0.02
    assert config.curriculum.lows[-1] == 0.1
    path = tmp_path / "config.toml"
    path.write_text(config_to_toml(config))
    assert load_config("surrogate-dpg", path) == config
    with pytest.raises(ParameterError, match="is a 'surrogate-dpg' config, not 'transfer'"):
        load_config("transfer", path)


def test_override_values_are_toml() -> None:
    assert parse_override("dpg.alpha=0.5") == ("dpg.alpha", 0.5)
    assert parse_override("init.checkpoint=runs/x") == ("init.checkpoint", "runs/x")
    assert parse_override("curriculum.lows=[1, 2]") == ("curriculum.lows", [1, 2])


def test_every_shipped_config_loads_for_its_stage() -> None:
    import tomllib
    from dataclasses import replace
    from pathlib import Path

    from kutta.agents.config import load_config

    directory = Path(__file__).resolve().parents[3] / "configs"
    files = sorted(directory.glob("*.toml"))
    assert len(files) >= 10
    for file in files:
        stage = tomllib.loads(file.read_text(encoding="utf-8"))["stage"]
        config = load_config(stage, file)
        if file.name == "transfer-heading-curriculum.toml":
            # The paper's transfer with the heading curriculum on: nothing else differs.
            plain = load_config("transfer", directory / "transfer.toml")
            assert config.heading_curriculum.enabled
            assert replace(config, heading_curriculum=plain.heading_curriculum) == plain
