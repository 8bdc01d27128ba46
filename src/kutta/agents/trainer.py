"""The training loop of every stage: pre-training, the paper's DPG, transfer, baselines.

A DPG iteration (section "Deterministic policy gradient ..."):

1. draw the m target speeds from the curriculum's range and m episode seeds (and, with
   the heading curriculum, each episode's heading schedule from its seed);
2. run the m trajectories with the exploratory policy -- one batched rollout on the
   sleigh -- and append their transitions to the buffer;
3. perform n DPG updates (:func:`kutta.agents.dpg.update`), alpha = 0 while frozen;
4. record the metrics, keep the best actor (the paper's: highest epoch reward, the mean over
   the m trajectories of their summed reward; with ``selection.kind = "evaluation"`` the
   highest mean reward per step of deterministic selection episodes), log, checkpoint every
   K iterations.

The swimmer stages are the same loop with ``environment.backend = "swimmer"``. Every
random draw comes from one numpy generator seeded by ``config.seed`` (its state is in
every checkpoint), so a resumed run reproduces the uninterrupted one.

The networks read the task's observation layout (``environment.observations``: n inputs
for the actor, n + 1 for the critic), and the environment's wrappers (sensor noise,
actuation latency, randomised bodies) disturb every episode of the rollouts
(:mod:`kutta.agents.rollout`): the buffer stores what the actor saw and chose, the
rewards are the true state's.

A run directory holds ``config.toml``, ``metrics.csv``, ``tensorboard/``,
``checkpoints/`` (``iteration-NNNNNN``, ``latest.json``, ``best``, ``final``) and, when
it pre-trains, ``pretrain.json``.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from kutta import checks
from kutta.agents.buffer import ReplayBuffer
from kutta.agents.checkpoint import (
    Checkpoint,
    load_checkpoint,
    remove_checkpoint,
    restore_torch_rng,
    save_checkpoint,
    torch_rng_state,
)
from kutta.agents.config import (
    EVALUATION_SEED,
    SELECTION_SEED,
    SelectionSettings,
    TrainConfig,
    check_resolved,
    config_to_toml,
    load_config,
)
from kutta.agents.dpg import Learner, update
from kutta.agents.networks import STATE_SIZE, Actor, Critic, state_size
from kutta.agents.policy_record import policy_record
from kutta.agents.pretrain import PretrainResult, pretrain
from kutta.agents.rollout import EpisodeSpec, HeadingSchedule, Trajectory, rollout_episodes
from kutta.envs.spec import EnvironmentSpec
from kutta.envs.task import RewardWeights
from kutta.errors import ParameterError
from kutta.fileio import append_text, read_json_object, write_json, write_text
from kutta.parallel.executors import Executor

#: Columns of ``metrics.csv`` before the evaluation columns; the last two are wall times.
METRIC_COLUMNS = (
    "iteration",
    "u_target_low",
    "u_target_high",
    "alpha",
    "episode_reward",
    "critic_loss",
    "actor_loss",
    "mean_speed_error",
    "mean_heading_error",
    "buffer_size",
)
TIME_COLUMNS = ("iteration_seconds", "elapsed_seconds")
#: Columns of the heading curriculum's limits (only when it is on): [rad] and [rad/s].
HEADING_COLUMNS = ("heading_step_max", "heading_rate_max")
#: The column of the selection score (``selection.kind = "evaluation"``): mean reward per step.
SELECTION_COLUMN = "selection_reward"


@dataclass(frozen=True)
class TrainResult:
    """Where a run ended: its directory, iterations done, the best score (epoch reward, or
    the selection score of ``selection.kind = "evaluation"``) and its iteration."""

    run_dir: Path
    iterations: int
    best_reward: float
    best_iteration: int
    pretrain: dict[str, Any] | None


def evaluation_column(u_target: float) -> str:
    """Name of the metrics column of the deterministic reward at ``u_target``."""
    return f"eval_reward_u{u_target:g}"


def initial_networks(
    config: TrainConfig, rng: np.random.Generator, inputs: int = STATE_SIZE
) -> tuple[Actor, Critic]:
    """Glorot-initialised actor and critic of ``inputs`` state inputs, drawn from ``rng``
    (actor first)."""
    torch.manual_seed(config.seed)
    actor, critic = Actor(inputs), Critic(inputs)
    actor.initialise(rng)
    critic.initialise(rng)
    return actor, critic


def _pretrain_stage(
    config: TrainConfig, learner: Learner, rng: np.random.Generator
) -> PretrainResult:
    environment = config.environment
    if environment.backend != "sleigh":
        raise ParameterError(
            'pre-training runs on the surrogate: environment.backend must be "sleigh"'
        )
    return pretrain(learner.actor, environment.spec(), config.pretrain, rng)


def _load_init(config: TrainConfig, learner: Learner) -> None:
    source = load_checkpoint(config.init.checkpoint)
    learner.actor.network.load_numpy_state(source.networks["actor"])
    if config.init.load_critic:
        if "critic" not in source.networks:
            raise ParameterError(f"{config.init.checkpoint} holds no critic (init.load_critic)")
        learner.critic.network.load_numpy_state(source.networks["critic"])


def episode_metrics(trajectories: list[Trajectory]) -> dict[str, float]:
    """Epoch reward (mean total reward), mean |u - u_t| and mean |theta_e| over the steps.

    True values (not the noisy observations); u_t as the paper's observation holds it
    (float32), whatever the layout.
    """
    speed = [
        np.abs(t.infos["u"][1:] - t.infos["u_target"][1:].astype(np.float32)) for t in trajectories
    ]
    heading = [np.abs(t.infos["theta_error"][1:]) for t in trajectories]
    return {
        "episode_reward": float(np.mean([t.total_reward for t in trajectories])),
        "mean_speed_error": float(np.mean(np.concatenate(speed))),
        "mean_heading_error": float(np.mean(np.concatenate(heading))),
    }


def add_to_buffer(buffer: ReplayBuffer, trajectories: list[Trajectory]) -> None:
    """Append every transition of ``trajectories`` (truncation is not termination)."""
    for t in trajectories:
        buffer.add(t.observations[:-1], t.actions, t.rewards, t.observations[1:], t.terminated)


def metrics_csv(rows: list[dict[str, Any]], columns: list[str], header: bool = True) -> str:
    """The metrics rows as CSV text (missing entries blank; floats as repr)."""
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=columns, lineterminator="\n")
    if header:
        writer.writeheader()
    for row in rows:
        writer.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})
    return text.getvalue()


class _Run:
    """The mutable state of one DPG run (what a checkpoint holds)."""

    def __init__(self, config: TrainConfig, run_dir: Path, executor: Executor | None) -> None:
        self.config, self.run_dir = config, run_dir
        self.executor = executor  # not part of a checkpoint: results do not depend on it
        self.environment = config.environment.spec()  # built once, passed to every rollout
        seeds = np.random.SeedSequence(config.seed).spawn(3)
        init_rng, pretrain_rng = (np.random.default_rng(s) for s in seeds[:2])
        self.rng = np.random.default_rng(seeds[2])
        inputs = state_size(self.environment.task.observations)
        actor, critic = initial_networks(config, init_rng, inputs)
        self.learner = Learner.create(actor, critic, config.dpg.adam)
        self.buffer = ReplayBuffer(config.buffer_capacity, inputs)
        self.iteration = 0
        self.rows: list[dict[str, Any]] = []
        self.best_reward, self.best_iteration = -float("inf"), -1
        self.best: dict[str, dict[str, np.ndarray]] = {}
        self.elapsed = 0.0
        self.pretrain_report: dict[str, Any] | None = None
        if config.init.actor == "pretrain":
            result = _pretrain_stage(config, self.learner, pretrain_rng)
            self.pretrain_report = result.as_dict()
            self.learner.actor.adam = type(self.learner.actor.adam).zeros(
                self.learner.actor.adam.first_moment.size
            )  # the DPG stage starts a fresh optimiser, as a new Keras compile would
        elif config.init.actor == "checkpoint":
            _load_init(config, self.learner)
        if config.dpg.uses_targets:  # eq. (15)'s target networks start as the DPG stage does
            self.learner.copy_targets()

    @property
    def checkpoint_dir(self) -> Path:
        return self.run_dir / "checkpoints"

    def to_checkpoint(self, full: bool = True) -> Checkpoint:
        networks = self.learner.states()
        networks.update({f"best_{role}": net for role, net in self.best.items()} if full else {})
        targets = (self.learner.target_actor, self.learner.target_critic)
        if full and targets[0] is not None and targets[1] is not None:
            networks["target_actor"] = targets[0].numpy_state()
            networks["target_critic"] = targets[1].numpy_state()
        state = {
            "stage": self.config.stage,
            "iteration": self.iteration,
            "best_reward": self.best_reward,
            "best_iteration": self.best_iteration,
            "elapsed_seconds": self.elapsed,
            "pretrain": self.pretrain_report,
            "policy": policy_record(self.environment),
        }
        if not full:
            return Checkpoint(networks, state)
        state.update(rng=self.rng.bit_generator.state, metrics=self.rows)
        optimizers = {"actor": self.learner.actor.adam, "critic": self.learner.critic.adam}
        return Checkpoint(networks, state, optimizers, self.buffer, torch_rng_state())

    def restore(self, checkpoint: Checkpoint) -> None:
        state = checkpoint.state
        self.learner.actor.network.load_numpy_state(checkpoint.networks["actor"])
        self.learner.critic.network.load_numpy_state(checkpoint.networks["critic"])
        self.learner.actor.adam = checkpoint.optimizers["actor"]
        self.learner.critic.adam = checkpoint.optimizers["critic"]
        if self.learner.target_actor is not None and self.learner.target_critic is not None:
            if "target_actor" not in checkpoint.networks:
                raise ParameterError("the checkpoint to resume from has no target networks")
            self.learner.target_actor.load_numpy_state(checkpoint.networks["target_actor"])
            self.learner.target_critic.load_numpy_state(checkpoint.networks["target_critic"])
        if checkpoint.buffer is None:
            raise ParameterError("the checkpoint to resume from has no replay buffer")
        if checkpoint.buffer.state_size != self.buffer.state_size:
            raise ParameterError(
                f"the checkpoint's replay buffer holds states of {checkpoint.buffer.state_size} "
                f"numbers, this run's observation has {self.buffer.state_size}"
            )
        self.buffer = checkpoint.buffer
        self.best = {
            role[5:]: net for role, net in checkpoint.networks.items() if role.startswith("best_")
        }
        self.rng.bit_generator.state = state["rng"]
        if checkpoint.torch_rng is not None:
            restore_torch_rng(checkpoint.torch_rng)
        self.iteration, self.rows = int(state["iteration"]), list(state["metrics"])
        self.best_reward, self.best_iteration = (
            float(state["best_reward"]),
            int(state["best_iteration"]),
        )
        self.elapsed, self.pretrain_report = float(state["elapsed_seconds"]), state["pretrain"]

    def save(self) -> None:
        name = f"iteration-{self.iteration:06d}"
        save_checkpoint(self.checkpoint_dir / name, self.to_checkpoint())
        write_json(
            self.checkpoint_dir / "latest.json", {"checkpoint": name, "iteration": self.iteration}
        )
        kept = sorted(p for p in self.checkpoint_dir.glob("iteration-*") if p.is_dir())
        for old in kept[: -self.config.keep_checkpoints]:
            remove_checkpoint(old)
        if self.best:
            best = Checkpoint(
                {role: net for role, net in self.best.items()},
                {
                    "iteration": self.best_iteration,
                    "best_reward": self.best_reward,
                    "stage": self.config.stage,
                    "policy": policy_record(self.environment),
                },
            )
            save_checkpoint(self.checkpoint_dir / "best", best)

    def columns(self) -> list[str]:
        evaluations = [evaluation_column(u) for u in self.config.evaluation_targets]
        return [
            *METRIC_COLUMNS,
            *(HEADING_COLUMNS if self.config.heading_curriculum.enabled else ()),
            *(evaluations if self.config.evaluate_every else []),
            *((SELECTION_COLUMN,) if self.config.selection.kind == "evaluation" else ()),
            *TIME_COLUMNS,
        ]


def _iteration(run: _Run) -> dict[str, Any]:
    """One DPG iteration; returns its metrics row (without wall times)."""
    config, it = run.config, run.iteration
    low, high = config.curriculum.target_range(it)
    alpha = config.curriculum.alpha(it, config.dpg.alpha)
    m = config.trajectories_per_iteration
    u_targets = run.rng.uniform(low, high, size=m)
    seeds = run.rng.integers(0, 2**63 - 1, size=m)
    headings = config.heading_curriculum  # draws from each episode's seed, not from run.rng
    seconds = config.environment.episode_seconds
    specs = [
        EpisodeSpec(
            seed=int(s),
            u_target=float(u),
            exploration=config.exploration,
            heading=headings.draw(it, int(s), seconds),
        )
        for s, u in zip(seeds, u_targets, strict=True)
    ]
    acting = run.learner.states()  # the policy of this epoch
    trajectories = rollout_episodes(acting["actor"], run.environment, specs, run.executor)
    add_to_buffer(run.buffer, trajectories)
    results = [
        update(run.learner, run.buffer, run.rng, config.dpg, alpha)
        for _ in range(config.updates_per_iteration)
    ]
    row: dict[str, Any] = {
        "iteration": it,
        "u_target_low": low,
        "u_target_high": high,
        "alpha": alpha,
        **episode_metrics(trajectories),
        "critic_loss": float(np.mean([r.critic_loss for r in results])),
        "actor_loss": float(np.mean([r.actor_loss for r in results])),
        "buffer_size": len(run.buffer),
    }
    if headings.enabled:
        row["heading_step_max"], row["heading_rate_max"] = headings.limits(it)
    if config.evaluate_every and (it % config.evaluate_every == 0 or it == config.iterations - 1):
        evaluation = [
            EpisodeSpec(seed=EVALUATION_SEED, u_target=u) for u in config.evaluation_targets
        ]
        done = rollout_episodes(
            run.learner.actor.network.numpy_state(),
            run.environment,
            evaluation,
            run.executor,
        )
        for u, trajectory in zip(config.evaluation_targets, done, strict=True):
            row[evaluation_column(u)] = trajectory.total_reward
    if config.selection.kind == "exploration":
        if row["episode_reward"] > run.best_reward:
            run.best_reward, run.best_iteration = row["episode_reward"], it
            run.best = acting
    elif it % config.selection.every == 0 or it == config.iterations - 1:
        learned = run.learner.states()
        episodes = selection_episodes(config.selection, seconds)
        done = rollout_episodes(
            learned["actor"], paper_reward(run.environment), episodes, run.executor
        )
        score = float(np.mean([t.rewards.mean() for t in done]))
        row[SELECTION_COLUMN] = score
        if score > run.best_reward:
            run.best_reward, run.best_iteration = score, it
            run.best = learned
    return row


def paper_reward(environment: EnvironmentSpec) -> EnvironmentSpec:
    """``environment`` with eq. (13)'s own weights, whatever reward the run trains on: the
    selection episodes score every configuration alike."""
    task = dataclasses.replace(environment.task, reward=RewardWeights())
    return dataclasses.replace(environment, task=task)


def selection_episodes(settings: SelectionSettings, seconds: float) -> list[EpisodeSpec]:
    """The deterministic episodes a ``selection.kind = "evaluation"`` run is chosen on:
    one per target at constant heading, and one at the middle target whose theta_t steps by
    ``heading_step`` at half the ``seconds`` [s] episode, all from :data:`SELECTION_SEED`."""
    episodes = [EpisodeSpec(seed=SELECTION_SEED, u_target=u) for u in settings.targets]
    if settings.heading_step:
        middle = sorted(settings.targets)[len(settings.targets) // 2]
        step = HeadingSchedule((0.0, 0.5 * seconds), (0.0, settings.heading_step), (0.0, 0.0))
        episodes.append(EpisodeSpec(seed=SELECTION_SEED, u_target=middle, heading=step))
    return episodes


def _check_resumable(config: TrainConfig, run_dir: Path) -> None:
    saved = run_dir / "config.toml"
    previous = load_config(config.stage, saved)
    ignored = {"progress_bar", "tensorboard", "iterations"}
    differing = [
        key
        for key in config.__dataclass_fields__
        if key not in ignored and getattr(previous, key) != getattr(config, key)
    ]
    if differing:
        raise ParameterError(
            f"cannot resume {run_dir}: the configuration differs from its config.toml in "
            f"{', '.join(differing)}"
        )


def _latest_checkpoint(run_dir: Path) -> Path | None:
    """The checkpoint to resume from: the one ``latest.json`` names, else the newest.

    A missing or damaged ``latest.json`` (a run killed while writing it on a file system
    without atomic renames, or edited by hand) falls back to the newest
    ``iteration-*`` checkpoint, so nothing finished is lost.
    """
    directory = run_dir / "checkpoints"
    pointer = directory / "latest.json"
    if pointer.is_file():
        try:
            name = read_json_object(pointer, "checkpoint pointer").get("checkpoint")
        except ParameterError:
            name = None
        if isinstance(name, str) and name.startswith("iteration-") and (directory / name).is_dir():
            return directory / name
    kept = sorted(p for p in directory.glob("iteration-*") if p.is_dir())
    return kept[-1] if kept else None


def train(
    config: TrainConfig,
    run_dir: str | Path,
    resume: bool = False,
    executor: Executor | None = None,
) -> TrainResult:
    """Run the stage ``config.stage`` into ``run_dir``; with ``resume``, continue it.

    ``executor`` runs the iterations' rollouts (in-process when omitted); the results do
    not depend on it (the rollout layer's chunks are fixed).

    A ``resume`` of a directory that holds no run yet (a run killed before it wrote its
    ``config.toml``, or a new directory) starts the run: there is nothing to lose.

    Raises:
        ParameterError: if the configuration is not usable (:func:`check_resolved`, before
            anything is written), ``run_dir`` already holds a run and ``resume`` is False,
            or the configuration of a resumed run differs from the one it started with.
    """
    check_resolved(config)
    checks.output_directory("the run directory", run_dir)
    torch.set_num_threads(1)  # tiny networks: threads cost more than they give
    run_dir = Path(run_dir)
    latest = _latest_checkpoint(run_dir)
    if resume and (run_dir / "config.toml").is_file():
        _check_resumable(config, run_dir)
    elif latest is not None or (run_dir / "metrics.csv").exists():
        raise ParameterError(f"{run_dir} already holds a run: pass --resume or another --out")
    write_text(run_dir / "config.toml", config_to_toml(config))
    if config.stage == "pretrain":
        return _train_pretrain(config, run_dir)
    run = _Run(config, run_dir, executor)
    if resume and latest is not None:
        run.restore(load_checkpoint(latest))
    if run.pretrain_report is not None:
        write_json(run_dir / "pretrain.json", run.pretrain_report)
    _loop(run, resume)
    return TrainResult(
        run_dir, run.iteration, run.best_reward, run.best_iteration, run.pretrain_report
    )


def _train_pretrain(config: TrainConfig, run_dir: Path) -> TrainResult:
    seeds = np.random.SeedSequence(config.seed).spawn(3)
    init_rng, pretrain_rng = (np.random.default_rng(s) for s in seeds[:2])
    environment = config.environment.spec()
    actor, critic = initial_networks(config, init_rng, state_size(environment.task.observations))
    learner = Learner.create(actor, critic, config.pretrain.adam)
    result = _pretrain_stage(config, learner, pretrain_rng)
    report = result.as_dict()
    write_json(run_dir / "pretrain.json", report)
    networks = {"actor": actor.numpy_state(), "critic": critic.numpy_state()}
    state = {
        "stage": config.stage,
        "iteration": 0,
        "pretrain": report,
        "policy": policy_record(environment),
    }
    for name in ("final", "best"):
        save_checkpoint(run_dir / "checkpoints" / name, Checkpoint(networks, state))
    return TrainResult(run_dir, 0, float("nan"), 0, report)


def _loop(run: _Run, resume: bool) -> None:
    """Iterate to ``config.iterations``, logging and checkpointing as configured."""
    config = run.config
    writer = None
    if config.tensorboard:
        from torch.utils.tensorboard import SummaryWriter  # slow import: only when used

        writer = SummaryWriter(
            str(run.run_dir / "tensorboard"), purge_step=run.iteration if resume else None
        )
    bar = tqdm(
        total=config.iterations,
        initial=run.iteration,
        desc=config.stage,
        disable=not config.progress_bar,
        unit="it",
        dynamic_ncols=True,
    )
    metrics = run.run_dir / "metrics.csv"
    columns = run.columns()
    # Rewritten whole (atomically) here and at every checkpoint, appended row by row in
    # between: a kill leaves at most rows past the last checkpoint, rewritten on resume.
    write_text(metrics, metrics_csv(run.rows, columns))
    saved = -1  # the iteration of the last full checkpoint written by this loop
    try:
        while run.iteration < config.iterations:
            started = time.perf_counter()
            row = _iteration(run)
            seconds = time.perf_counter() - started
            run.elapsed += seconds
            row.update(iteration_seconds=seconds, elapsed_seconds=run.elapsed)
            run.rows.append(row)
            run.iteration += 1
            append_text(metrics, metrics_csv([row], columns, header=False))
            if writer is not None:
                for key, value in row.items():
                    if key != "iteration":
                        writer.add_scalar(key, value, row["iteration"])
            bar.set_postfix(reward=f"{row['episode_reward']:.1f}", best=f"{run.best_reward:.1f}")
            bar.update(1)
            if run.iteration % config.checkpoint_every == 0 or run.iteration == config.iterations:
                run.save()
                write_text(metrics, metrics_csv(run.rows, columns))
                saved = run.iteration
        if saved != run.iteration:
            run.save()
        save_checkpoint(run.checkpoint_dir / "final", run.to_checkpoint(full=False))
    finally:
        bar.close()
        if writer is not None:
            writer.close()
