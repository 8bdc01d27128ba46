"""``kutta baseline train`` and ``kutta baseline fine-tune``: stock SB3 TD3 / SAC baselines."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from kutta import checks
from kutta.cli.app import app, print_json, reports_errors
from kutta.errors import ParameterError

if TYPE_CHECKING:
    from kutta.baselines.config import BaselineConfig
    from kutta.baselines.training import BaselineRun

baseline_app = typer.Typer(
    name="baseline",
    help="Stock stable-baselines3 TD3 / SAC on the surrogate, fine-tuned on the swimmer "
    "(needs the optional extra kutta[baselines]; docs/baselines.md).",
    no_args_is_help=True,
    rich_markup_mode=None,
)
app.add_typer(baseline_app, name="baseline", short_help="SB3 TD3 / SAC baselines.")

OutOption = Annotated[
    Path, typer.Option(help="New run directory (config.toml, progress.csv, checkpoints/final).")
]
SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        help="Override a setting, key=value (TOML value; e.g. sb3.learning_rate=3e-4, "
        "action_noise=0.1, environment.episode_seconds=50).",
    ),
]
NEnvsOption = Annotated[int | None, typer.Option(help="Bodies stepped together.")]
GradientOption = Annotated[
    int | None, typer.Option(help="Gradient steps per update (-1: one per transition).")
]
ProgressOption = Annotated[bool | None, typer.Option(help="Show a progress bar [default: yes].")]


@baseline_app.command("train", short_help="Train SB3 TD3 or SAC on the sleigh surrogate.")
@reports_errors
def train(
    algorithm: Annotated[str, typer.Option(help="td3 or sac.")],
    out: OutOption,
    steps: Annotated[
        int | None, typer.Option(help="Environment steps [default: the budget's].")
    ] = None,
    seed: Annotated[
        int | None, typer.Option(help="Seed (SB3; body i gets seed + i) [default: 0].")
    ] = None,
    params: Annotated[
        str | None,
        typer.Option(
            help="Surrogate: sleigh preset (low-speed, high-speed) or a .toml fit "
            "[default: low-speed]."
        ),
    ] = None,
    budget: Annotated[str, typer.Option(help="quick or full: steps, n_envs, updates.")] = "quick",
    n_envs: NEnvsOption = None,
    train_freq: Annotated[int | None, typer.Option(help="Vector steps between updates.")] = None,
    gradient_steps: GradientOption = None,
    config: Annotated[Path | None, typer.Option(help="TOML file of settings.")] = None,
    set_: SetOption = None,
    progress: ProgressOption = None,
) -> None:
    """Train stock SB3 TD3 or SAC on the surrogate at the u_t range the paper's curriculum
    ends on, with the paper's 5 x 40 ReLU networks; the actor is saved as a kutta checkpoint
    (RUN/checkpoints/final) that kutta evaluate, track and export take."""
    from kutta.baselines.config import BaselineConfig, baseline_budget, load_baseline_config

    checks.output_directory("--out", out)
    if config is not None:
        checks.input_file("--config", config)
    if params is not None and (params.endswith(".toml") or "/" in params):
        checks.input_file("--params", params)
    base = dataclasses.replace(BaselineConfig(), **baseline_budget(budget).surrogate_changes())
    flags = _given(
        algorithm=algorithm,
        seed=seed,
        env_steps=steps,
        n_envs=n_envs,
        train_freq=train_freq,
        gradient_steps=gradient_steps,
        progress_bar=progress,
    )
    if params is not None:
        flags["environment.sleigh_params"] = params
    overrides = [*_overrides(flags), *(set_ or [])]
    _run(load_baseline_config(config, overrides, base), out)


@baseline_app.command("fine-tune", short_help="Continue a baseline on the swimmer.")
@reports_errors
def fine_tune(
    checkpoint: Annotated[
        Path, typer.Argument(help="Baseline checkpoint (RUN/checkpoints/final).")
    ],
    steps: Annotated[int, typer.Option(help="Swimmer environment steps.")],
    out: OutOption,
    seed: Annotated[
        int | None, typer.Option(help="Seed [default: the checkpoint's run's].")
    ] = None,
    n_envs: NEnvsOption = None,
    gradient_steps: GradientOption = None,
    warmup_steps: Annotated[
        int | None, typer.Option(help="Steps with the loaded policy before any update.")
    ] = None,
    set_: SetOption = None,
    progress: ProgressOption = None,
) -> None:
    """Continue a baseline's actor and critics on kutta/Swimmer-v0 with a fresh replay
    buffer (docs/baselines.md); the swimmer at the checkpoint's dt and tau_m."""
    from kutta.baselines.config import load_baseline_config
    from kutta.baselines.training import fine_tune_config

    checks.output_directory("--out", out)
    if not checkpoint.is_dir():
        raise ParameterError(f"CHECKPOINT {str(checkpoint)!r} is not a directory")
    changes = _given(seed=seed, n_envs=n_envs, gradient_steps=gradient_steps)
    changes.update(_given(warmup_steps=warmup_steps, progress_bar=progress))
    base = fine_tune_config(checkpoint, checks.positive_int("--steps", steps), **changes)
    _run(load_baseline_config(None, list(set_ or []), base), out)


def _given(**values: Any) -> dict[str, Any]:
    """The flags that were given (not None)."""
    return {key: value for key, value in values.items() if value is not None}


def _overrides(flags: dict[str, Any]) -> list[str]:
    """Flags as ``--set`` texts (flags win over the config file, ``--set`` over flags)."""
    return [f"{key}={json.dumps(value)}" for key, value in flags.items()]


def _run(config: BaselineConfig, out: Path) -> BaselineRun:
    from kutta.baselines.training import environment_spec, run_baseline

    environment_spec(config)  # a bad preset, file or setting: refused before any work
    result = run_baseline(config, out)
    print_json(
        {
            "run_dir": str(result.run_dir),
            "checkpoint": str(result.checkpoint),
            "algorithm": config.algorithm,
            "env_steps": result.env_steps,
            "gradient_steps": result.gradient_steps,
            "episodes": result.episodes,
            "wall_seconds": result.wall_seconds,
            "final_reward_per_step": result.final_reward_per_step,
        }
    )
    return result
