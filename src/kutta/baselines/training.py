"""Training stock SB3 TD3 / SAC on the surrogate, and fine-tuning them on the swimmer.

:func:`run_baseline` runs one :class:`~kutta.baselines.config.BaselineConfig` into a run
directory; :func:`train_sb3` (the surrogate) and :func:`fine_tune_sb3` (the swimmer, from
a baseline checkpoint) build the configuration. A run directory holds::

    config.toml                 the resolved configuration (load_baseline_config reads it)
    progress.csv                one row per step on which episodes ended (callback.COLUMNS)
    checkpoints/final/          a kutta checkpoint of the actor, with sb3.npz (weights.py)

Each returns a :class:`BaselineRun`: the trained :class:`kutta.Policy`, the wall time and
the environment and gradient steps, what a stage of ``kutta reproduce`` needs.

Fine-tuning continues the actor, the critics, their target networks (and SAC's entropy
coefficient) of the checkpoint, with a fresh replay buffer and fresh Adam moments (SB3
keeps neither in kutta's pickle-free checkpoint). Its first ``warmup_steps`` (one episode by
default) act with the loaded policy and its exploration, not SB3's random warm-up
(``learning_starts`` is 0), to fill the buffer before the first gradient step.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kutta import checks
from kutta.agents.config import EnvironmentConfig, build
from kutta.baselines.config import (
    BaselineBudget,
    BaselineConfig,
    config_to_dict,
    config_to_toml,
)
from kutta.baselines.dependency import require
from kutta.envs.spec import EnvironmentSpec
from kutta.errors import ParameterError
from kutta.fileio import write_text
from kutta.policy import Policy

#: Environment steps of a fine-tuning's warm-up, by default: one 100 s episode.
FINE_TUNE_WARMUP = 1000


@dataclass(frozen=True)
class BaselineRun:
    """What a baseline run produced.

    Attributes:
        config: the resolved configuration.
        run_dir: the run directory.
        checkpoint: its ``checkpoints/final`` (loads with ``Policy.load`` for 5 x 40).
        policy: the trained deterministic policy.
        env_steps: environment steps taken (transitions over all bodies).
        gradient_steps: gradient steps taken.
        episodes: episodes finished.
        wall_seconds: wall time of the training [s] (without building and saving).
        final_reward_per_step: mean reward per step of the last episodes (exploratory).
    """

    config: BaselineConfig
    run_dir: Path
    checkpoint: Path
    policy: Policy
    env_steps: int
    gradient_steps: int
    episodes: int
    wall_seconds: float
    final_reward_per_step: float | None


def train_sb3(
    algorithm: str,
    environment: EnvironmentConfig | None = None,
    env_steps: int = 100_000,
    seed: int = 0,
    *,
    out: str | os.PathLike[str],
    **settings: Any,
) -> BaselineRun:
    """Train stock SB3 ``algorithm`` (``"td3"``, ``"sac"``) on the surrogate into ``out``.

    ``environment`` is the sleigh (the paper's low-speed preset by default; the fitted
    surrogate: ``EnvironmentConfig(sleigh_params="FIT.toml")``); ``settings`` are further
    :class:`BaselineConfig` fields (``n_envs``, ``train_freq``, ``gradient_steps``,
    ``net_arch``, ``sb3``, ...).
    """
    config = BaselineConfig(
        algorithm=algorithm,
        env_steps=env_steps,
        seed=seed,
        environment=environment or EnvironmentConfig(),
        **settings,
    )
    return run_baseline(config, out)


def fine_tune_config(
    checkpoint: str | os.PathLike[str],
    swimmer_steps: int,
    environment: EnvironmentConfig | None = None,
    **settings: Any,
) -> BaselineConfig:
    """The configuration of fine-tuning a baseline checkpoint on the swimmer.

    The checkpoint's algorithm, network sizes and SB3 settings, one swimmer (``n_envs``
    1), one gradient step per environment step, ``warmup_steps`` one episode and
    ``learning_starts`` 0, then ``settings``. ``environment`` is the swimmer at the
    checkpoint's ``dt``, episode length and ``tau_m`` by default.
    """
    from kutta.baselines.weights import read_baseline

    state, _ = read_baseline(checkpoint)
    source = _source_config(state, str(checkpoint))
    if environment is None:
        trained = source.environment
        environment = EnvironmentConfig(
            backend="swimmer",
            dt=trained.dt,
            episode_seconds=trained.episode_seconds,
            torque_limit=trained.torque_limit,
        )
    defaults: dict[str, Any] = {
        "env_steps": swimmer_steps,
        "n_envs": 1,
        "train_freq": 1,
        "gradient_steps": 1,
        "warmup_steps": FINE_TUNE_WARMUP,
        "sb3": {**source.sb3, "learning_starts": 0},
        "environment": environment,
        "init_checkpoint": str(checkpoint),
    }
    return dataclasses.replace(source, **{**defaults, **settings})


def fine_tune_sb3(
    checkpoint: str | os.PathLike[str],
    swimmer_steps: int,
    *,
    out: str | os.PathLike[str],
    environment: EnvironmentConfig | None = None,
    **settings: Any,
) -> BaselineRun:
    """Continue a baseline checkpoint on the swimmer for ``swimmer_steps`` steps into
    ``out`` (:func:`fine_tune_config`; the module's description says what carries over)."""
    config = fine_tune_config(checkpoint, swimmer_steps, environment, **settings)
    return run_baseline(config, out)


def train_and_fine_tune(
    algorithm: str,
    budget: BaselineBudget,
    seed: int = 0,
    *,
    out: str | os.PathLike[str],
    environment: EnvironmentConfig | None = None,
    swimmer: EnvironmentConfig | None = None,
    progress_bar: bool = False,
    resume: bool = False,
) -> tuple[BaselineRun, BaselineRun | None]:
    """A baseline stage's two runs: ``algorithm`` on the surrogate (``environment``) into
    ``out/surrogate``, then fine-tuned on the swimmer (``swimmer``: the checkpoint's dt and
    tau_m by default) into ``out/fine-tuned``, at ``budget`` (no fine-tuning when its
    ``swimmer_steps`` is 0). The surrogate run's policy is the transfer without
    fine-tuning. With ``resume``, a run that finished earlier in its folder is read back
    (:func:`finished_run`) and one killed before its final checkpoint starts again."""
    surrogate_dir, tuned_dir = Path(out) / "surrogate", Path(out) / "fine-tuned"
    surrogate = finished_run(surrogate_dir) if resume else None
    if surrogate is None:
        _clear_partial(surrogate_dir, resume)
        surrogate = train_sb3(
            algorithm,
            environment,
            seed=seed,
            out=surrogate_dir,
            progress_bar=progress_bar,
            **budget.surrogate_changes(),
        )
    changes = budget.swimmer_changes()
    steps = changes.pop("env_steps")
    if steps == 0:
        return surrogate, None
    tuned = finished_run(tuned_dir) if resume else None
    if tuned is None:
        _clear_partial(tuned_dir, resume)
        tuned = fine_tune_sb3(
            surrogate.checkpoint,
            steps,
            out=tuned_dir,
            environment=swimmer,
            progress_bar=progress_bar,
            **changes,
        )
    return surrogate, tuned


def finished_run(run_dir: str | os.PathLike[str]) -> BaselineRun | None:
    """The run in ``run_dir`` read back from its final checkpoint, or None if it has none
    (never started, or killed before the end). ``final_reward_per_step`` is None."""
    from kutta.baselines.weights import load_policy, read_baseline

    checkpoint = Path(run_dir) / "checkpoints" / "final"
    if not checkpoint.exists():
        return None
    state, _ = read_baseline(checkpoint)
    entry = state["baseline"]
    return BaselineRun(
        _source_config(state, str(checkpoint)),
        Path(run_dir),
        checkpoint,
        load_policy(checkpoint),
        int(entry["env_steps"]),
        int(entry["gradient_steps"]),
        int(entry["episodes"]),
        float(entry["wall_seconds"]),
        None,
    )


def _clear_partial(run_dir: Path, resume: bool) -> None:
    """With ``resume``, remove what a run killed before its final checkpoint left."""
    if resume and run_dir.exists():
        shutil.rmtree(run_dir)


def run_baseline(config: BaselineConfig, out: str | os.PathLike[str]) -> BaselineRun:
    """Run ``config`` into the new run directory ``out``; see the module's description.

    Raises:
        ParameterError: before anything is written, if stable-baselines3 is missing, ``out``
            holds a run or cannot be written, or the configuration does not fit (the
            environment, the checkpoint to continue).
    """
    import torch

    require()
    run_dir = _new_run_directory(out)
    spec = environment_spec(config)
    initial = _initial_arrays(config)
    threads = torch.get_num_threads()
    torch.set_num_threads(config.torch_threads)
    try:
        return _train(config, spec, run_dir, initial)
    finally:
        torch.set_num_threads(threads)


def environment_spec(config: BaselineConfig) -> EnvironmentSpec:
    """The run's environment, its task drawing u_t from ``config.u_target_range``."""
    spec = config.environment.spec()
    if spec.task.observations != EnvironmentSpec().task.observations:
        raise ParameterError("the SB3 baselines take the paper's observation (u, omega, ...)")
    task = dataclasses.replace(spec.task, u_target_range=config.u_target_range)
    return dataclasses.replace(spec, task=task)


def _train(
    config: BaselineConfig,
    spec: EnvironmentSpec,
    run_dir: Path,
    initial: dict[str, np.ndarray] | None,
) -> BaselineRun:
    from kutta.baselines.callback import RunLog
    from kutta.baselines.vec_env import KuttaVecEnv
    from kutta.baselines.weights import load_policy, load_sb3_arrays, save_baseline

    venv = KuttaVecEnv(spec, config.n_envs)
    model = build_model(config, venv)
    if initial is not None:
        load_sb3_arrays(model, initial, config.init_checkpoint)
    run_dir.mkdir(parents=True, exist_ok=True)
    write_text(run_dir / "config.toml", config_to_toml(config))
    label = f"{config.algorithm} on the {spec.backend}"
    log = RunLog(
        run_dir / "progress.csv", config.env_steps, label, config.progress_bar, config.warmup_steps
    )
    started = time.perf_counter()
    model.learn(total_timesteps=config.env_steps, callback=log, progress_bar=False)
    wall = time.perf_counter() - started
    final = log.rows[-1]["reward_per_step"] if log.rows else None
    entry = {
        "algorithm": config.algorithm,
        "stable_baselines3": require().__version__,
        "config": config_to_dict(config),
        "env_steps": int(model.num_timesteps),
        "gradient_steps": int(model._n_updates),
        "episodes": log.episodes,
        "wall_seconds": wall,
    }
    checkpoint = save_baseline(run_dir / "checkpoints" / "final", model, spec, entry)
    return BaselineRun(
        config,
        run_dir,
        checkpoint,
        load_policy(checkpoint),
        int(model.num_timesteps),
        int(model._n_updates),
        log.episodes,
        wall,
        final,
    )


def build_model(config: BaselineConfig, venv: Any) -> Any:
    """The SB3 TD3 or SAC model of ``config`` on the vector env ``venv`` (seeded)."""
    sb3 = require()
    common: dict[str, Any] = {
        "policy": "MlpPolicy",
        "env": venv,
        "seed": config.seed,
        "train_freq": (config.train_freq, "step"),
        "gradient_steps": config.gradient_steps,
        "policy_kwargs": {"net_arch": list(config.net_arch)},
        "device": "cpu",
        "verbose": 0,
        **config.sb3,
    }
    if config.algorithm == "sac":
        return sb3.SAC(**common)
    noise = None
    if config.action_noise > 0.0:
        from stable_baselines3.common.noise import NormalActionNoise

        noise = NormalActionNoise(np.zeros(1), np.full(1, config.action_noise))
    return sb3.TD3(action_noise=noise, **common)


def _new_run_directory(out: str | os.PathLike[str]) -> Path:
    run_dir = checks.output_directory("the run directory", out)
    if (run_dir / "config.toml").exists() or (run_dir / "checkpoints").exists():
        raise ParameterError(f"{run_dir} already holds a run: choose another --out")
    return run_dir


def _source_config(state: dict[str, Any], source: str) -> BaselineConfig:
    try:
        return build(BaselineConfig, state["baseline"]["config"])  # type: ignore[no-any-return]
    except (KeyError, TypeError) as error:
        raise ParameterError(
            f"{source}: the baseline's configuration is damaged: {error}"
        ) from None


def _initial_arrays(config: BaselineConfig) -> dict[str, np.ndarray] | None:
    """The SB3 arrays to start from (fine-tuning), checked against ``config``; else None."""
    if not config.init_checkpoint:
        return None
    from kutta.baselines.weights import read_baseline

    state, arrays = read_baseline(config.init_checkpoint)
    source = _source_config(state, config.init_checkpoint)
    if (source.algorithm, source.net_arch) != (config.algorithm, config.net_arch):
        raise ParameterError(
            f"{config.init_checkpoint} is a {source.algorithm} baseline with net_arch "
            f"{list(source.net_arch)}; this run is {config.algorithm} with "
            f"{list(config.net_arch)}: they must agree"
        )
    recorded = state.get("policy")
    entry: dict[str, Any] = recorded if isinstance(recorded, dict) else {}
    dt, torque_limit = entry.get("dt"), entry.get("torque_limit")
    now = environment_spec(config)
    if (dt, torque_limit) != (now.dt, now.torque_limit):
        raise ParameterError(
            f"{config.init_checkpoint} was trained at dt = {dt}, tau_m = {torque_limit}; "
            f"this run's environment has dt = {now.dt}, tau_m = {now.torque_limit}: the "
            "actions would mean other torques"
        )
    return arrays
