"""Configuration of a training run: frozen dataclasses, TOML files, ``--set`` overrides.

A run's configuration is resolved in three layers: the stage's defaults (the paper's
settings, :data:`STAGE_DEFAULTS`), then the TOML file, then ``--set key=value`` overrides
with dotted keys (``--set dpg.alpha=0.02``, ``--set curriculum.lows=[1.0]``). Values of
``--set`` are read as TOML values; a bare word is a string. Every field is checked by its
dataclass, and an unknown key is refused with the list of known ones. The resolved
configuration is written into the run directory as ``config.toml``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w

from kutta import checks
from kutta.agents.checkpoint import recorded_observation
from kutta.agents.curriculum import Curriculum, HeadingCurriculum
from kutta.agents.dpg import DPGSettings
from kutta.agents.exploration import ExplorationSettings
from kutta.agents.pretrain import PretrainSettings
from kutta.envs.disturbances import WrapperSettings
from kutta.envs.spec import BACKENDS, EnvironmentSpec
from kutta.envs.task import (
    OBSERVATION_FIELDS,
    TARGET_SPEED_MAX,
    TaskConfig,
    validate_observations,
)
from kutta.errors import ParameterError
from kutta.fileio import read_json_object, read_toml
from kutta.sleigh import DEFAULT_SUBSTEPS

#: Names of the stages ``kutta train`` runs.
STAGES = ("pretrain", "surrogate-dpg", "surrogate-dpg-random-init", "transfer", "direct-swimmer")
#: How a DPG run initialises its actor.
ACTOR_INITS = ("pretrain", "random", "checkpoint")
#: Target speeds of the paper's deterministic evaluations (Fig. 5c/5d, 6, 7, 8) [BL/s].
EVALUATION_TARGETS = (0.8, 1.5, 2.5)
#: Target speeds of the learning curves of deterministic rewards (Fig. 5a/5b) [BL/s].
CURVE_TARGETS = (0.8, 2.5)
#: Seed of the deterministic evaluation episodes (no noise: it seeds only the reset).
EVALUATION_SEED = 12345
#: The task's defaults (the paper's dt, episode length and tau_m).
_TASK = TaskConfig()
#: How a run chooses its ``best`` checkpoint (:class:`SelectionSettings`).
SELECTION_KINDS = ("exploration", "evaluation")
#: Seed of the selection episodes: neither the evaluation episodes' nor the evaluation
#: grid's (kutta.experiments.controller_grid), so a checkpoint chosen on them is then
#: measured on starts it was not chosen on.
SELECTION_SEED = 1000


@dataclass(frozen=True)
class SelectionSettings:
    """How a run picks the actor and critic it keeps as ``best``.

    Attributes:
        kind: ``"exploration"`` (the paper's runs: the iteration whose exploratory
            trajectories had the highest epoch reward) or ``"evaluation"``: the learner
            after the iteration's updates whose deterministic selection episodes score the
            highest mean reward per step (eq. 13), measured every ``every`` iterations
            and at the last.
        every: iterations between two selection measurements (``"evaluation"`` only).
        targets: u_t of the constant-heading selection episodes [BL/s].
        heading_step: one more episode at the middle target whose theta_t steps by this
            at half the episode [rad] (0: none).
    """

    kind: str = "exploration"
    every: int = 10
    targets: tuple[float, ...] = (0.5, 1.5, 2.5)
    heading_step: float = math.pi / 4

    def __post_init__(self) -> None:
        if self.kind not in SELECTION_KINDS:
            raise ParameterError(
                f"selection.kind must be one of {', '.join(SELECTION_KINDS)}, got {self.kind!r}"
            )
        checks.positive_int("selection.every", self.every)
        if not self.targets:
            raise ParameterError("selection.targets must list at least one target speed")
        targets = tuple(checks.non_negative("selection.targets", v) for v in self.targets)
        object.__setattr__(self, "targets", targets)
        step = checks.finite("selection.heading_step", self.heading_step)
        if abs(step) > math.pi:
            raise ParameterError(f"selection.heading_step must be within [-pi, pi], got {step!r}")
        object.__setattr__(self, "heading_step", step)


@dataclass(frozen=True)
class EnvironmentConfig:
    """The environment (backend and task settings), the same task for both backends.

    Attributes:
        backend: ``"sleigh"`` (the surrogate) or ``"swimmer"`` (``kutta/Swimmer-v0``).
        sleigh_params: sleigh preset (``"low-speed"``, ``"high-speed"``) or a .toml file.
        dt: control interval [s].
        episode_seconds: episode length [s] (a time limit, not a terminal state).
        torque_limit: ``tau_m``.
        substeps: sleigh RK4 steps per control interval.
        reward: weights of eq. (13) by name (``speed_squared``, ``speed_absolute``,
            ``heading_squared``, ``heading_absolute``); empty: the paper's.
        current: an ambient water current (``velocity = [U_x, U_y]`` [BL/s],
            ``speed_amplitude``, ``direction_amplitude``, ``period``); empty: still water.
        observations: the observation's components in order (docs/environments.md): the
            paper's ``u, omega, theta_e, u_t`` by default, any of them and the backend's
            extras (``v`` on both; ``force_x``, ``force_y``, ``moment`` on the swimmer).
            The actor and critic read this many inputs.
        wrappers: the disturbances of every training episode by wrapper name
            (``noise``, ``latency``, ``randomize``, with the keywords of
            :func:`kutta.envs.wrappers.apply_wrappers`); empty: none (the paper's). Held
            with every setting filled in (the resolved configuration shows the defaults).
        swimmer: extra keyword arguments of ``kutta/Swimmer-v0`` (``params``, ``foil``,
            ``panels``, ``substeps``, ``current``, ``reward``, ``u_target_range``,
            ``observations``, ``wrappers``, ...; docs/environments.md).
    """

    backend: str = "sleigh"
    sleigh_params: str = "low-speed"
    dt: float = _TASK.dt
    episode_seconds: float = _TASK.episode_seconds
    torque_limit: float = _TASK.torque_limit
    substeps: int = DEFAULT_SUBSTEPS
    reward: Mapping[str, Any] = field(default_factory=dict)
    current: Mapping[str, Any] = field(default_factory=dict)
    observations: tuple[str, ...] = OBSERVATION_FIELDS
    wrappers: Mapping[str, Any] = field(default_factory=dict)
    swimmer: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.backend not in BACKENDS:
            raise ParameterError(
                f"environment.backend must be one of {', '.join(BACKENDS)}, got {self.backend!r}"
            )
        for name in ("dt", "episode_seconds", "torque_limit"):
            object.__setattr__(
                self, name, checks.positive(f"environment.{name}", getattr(self, name))
            )
        checks.positive_int("environment.substeps", self.substeps)
        try:
            observations = validate_observations(self.observations)
        except ParameterError as error:
            raise ParameterError(f"environment.observations: {error}") from None
        try:
            wrappers = WrapperSettings.resolve(dict(self.wrappers))
        except ParameterError as error:  # the message names wrappers.<name>.<key> or not
            named = str(error).startswith("wrappers")
            where = "environment." if named else "environment.wrappers: "
            raise ParameterError(f"{where}{error}") from None
        object.__setattr__(self, "observations", observations)
        object.__setattr__(self, "wrappers", {} if wrappers is None else wrappers.as_dict())

    def spec(self) -> EnvironmentSpec:
        """The typed :class:`~kutta.envs.spec.EnvironmentSpec` of this environment.

        The sleigh preset or parameter file is read here, once; the ``swimmer`` table's
        keyword arguments (``params``, ``foil``, ``panels``, ``substeps``, task settings)
        take precedence over the shared task settings, but may not contradict
        ``observations`` or ``wrappers`` given beside them.
        """
        task: dict[str, Any] = {
            "dt": self.dt,
            "episode_seconds": self.episode_seconds,
            "torque_limit": self.torque_limit,
            "observations": self.observations,
        }
        if self.reward:
            task["reward"] = dict(self.reward)
        if self.current:
            task["current"] = dict(self.current)
        if self.wrappers:
            task["wrappers"] = dict(self.wrappers)
        for key, default in (("observations", OBSERVATION_FIELDS), ("wrappers", {})):
            own, theirs = getattr(self, key), self.swimmer.get(key)
            if self.backend == "swimmer" and theirs is not None and own != default:
                raise ParameterError(
                    f"{key} is given twice, in [environment] and in [environment.swimmer]: "
                    "give it in one of them"
                )
        if self.backend == "sleigh":
            return EnvironmentSpec.sleigh(self.sleigh_params, self.substeps, **task)
        return EnvironmentSpec.swimmer(**{**task, **self.swimmer})


@dataclass(frozen=True)
class InitConfig:
    """Where a DPG run's networks start.

    Attributes:
        actor: ``"pretrain"`` (run stage 1 first, in this run), ``"random"`` or
            ``"checkpoint"``.
        checkpoint: checkpoint directory to load (``actor = "checkpoint"``).
        load_critic: also take the critic from the checkpoint (the transfer stage).
    """

    actor: str = "pretrain"
    checkpoint: str = ""
    load_critic: bool = False

    def __post_init__(self) -> None:
        if self.actor not in ACTOR_INITS:
            raise ParameterError(
                f"init.actor must be one of {', '.join(ACTOR_INITS)}, got {self.actor!r}"
            )
        if self.actor == "checkpoint" and not self.checkpoint:
            raise ParameterError(
                'init.checkpoint must name a checkpoint when init.actor = "checkpoint"'
            )


@dataclass(frozen=True)
class TrainConfig:
    """Everything a run needs. Paper settings as defaults (the surrogate DPG stage).

    Attributes:
        stage: one of :data:`STAGES`.
        seed: seed of every random draw of the run.
        iterations: DPG iterations (3000 on the surrogate).
        trajectories_per_iteration: m, exploratory trajectories per iteration.
        updates_per_iteration: n, DPG updates per iteration.
        buffer_capacity: experience buffer size (3e5).
        checkpoint_every: a full checkpoint every this many iterations (and at the end).
        keep_checkpoints: periodic checkpoints kept on disk (the newest ones).
        evaluate_every: every this many iterations, run the deterministic policy at
            ``evaluation_targets`` (0: never); the Fig. 5a/5b curves.
        evaluation_targets: u_t of the deterministic evaluation episodes [BL/s].
        tensorboard: write TensorBoard event files.
        progress_bar: show a progress bar on stderr.
        heading_curriculum: theta_target changing within episodes (beyond the paper;
            off by default, ``kind = "none"``).
        selection: how the ``best`` checkpoint is chosen (the paper's epoch reward by
            default; deterministic selection episodes with ``kind = "evaluation"``).
    """

    stage: str = "surrogate-dpg"
    seed: int = 0
    iterations: int = 3000
    trajectories_per_iteration: int = 10
    updates_per_iteration: int = 10
    buffer_capacity: int = 300_000
    checkpoint_every: int = 50
    keep_checkpoints: int = 2
    evaluate_every: int = 10
    evaluation_targets: tuple[float, ...] = CURVE_TARGETS
    tensorboard: bool = True
    progress_bar: bool = True
    environment: EnvironmentConfig = field(default_factory=EnvironmentConfig)
    exploration: ExplorationSettings = field(default_factory=ExplorationSettings)
    dpg: DPGSettings = field(default_factory=DPGSettings)
    curriculum: Curriculum = field(default_factory=Curriculum)
    heading_curriculum: HeadingCurriculum = field(default_factory=HeadingCurriculum)
    selection: SelectionSettings = field(default_factory=SelectionSettings)
    init: InitConfig = field(default_factory=InitConfig)
    pretrain: PretrainSettings = field(default_factory=PretrainSettings)

    def __post_init__(self) -> None:
        if self.stage not in STAGES:
            raise ParameterError(f"stage must be one of {', '.join(STAGES)}, got {self.stage!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError(f"seed must be a whole number >= 0, got {self.seed!r}")
        for name in (
            "iterations",
            "trajectories_per_iteration",
            "updates_per_iteration",
            "buffer_capacity",
            "checkpoint_every",
            "keep_checkpoints",
        ):
            checks.positive_int(name, getattr(self, name))
        if isinstance(self.evaluate_every, bool) or self.evaluate_every < 0:
            raise ParameterError(
                f"evaluate_every must be a whole number >= 0, got {self.evaluate_every!r}"
            )
        targets = tuple(
            checks.non_negative("evaluation_targets", v) for v in self.evaluation_targets
        )
        object.__setattr__(self, "evaluation_targets", targets)


def check_resolved(config: TrainConfig) -> None:
    """Check what a run will use before it writes anything, naming the config key.

    Beyond each field's own check: the environment can be built (the sleigh's parameter
    file, the swimmer table's keys and values, observations the backend offers, wrappers
    that fit the observation), every target speed lies in the task's range, and a
    checkpoint to start from exists and reads the run's observation layout.

    Raises:
        ParameterError: naming the key, the value and what is allowed.
    """
    table = "environment.swimmer" if config.environment.backend == "swimmer" else "environment"
    try:
        spec = config.environment.spec()
    except ParameterError as error:
        raise ParameterError(f"[{table}] {error}") from None
    for key, values in (
        ("evaluation_targets", config.evaluation_targets),
        ("selection.targets", config.selection.targets),
        ("pretrain.u_target", (config.pretrain.u_target,)),
    ):
        for value in values:
            if not 0.0 <= value <= TARGET_SPEED_MAX:
                raise ParameterError(
                    f"{key} must lie within [0, {TARGET_SPEED_MAX}] BL/s, got {value!r}"
                )
    if config.init.actor == "checkpoint":
        where = Path(config.init.checkpoint)
        if not all((where / name).is_file() for name in ("weights.npz", "state.json")):
            raise ParameterError(
                f"init.checkpoint: {where} is not a checkpoint (a directory with weights.npz "
                "and state.json, e.g. RUN/checkpoints/best)"
            )
        state = read_json_object(where / "state.json", "checkpoint state")
        layout = recorded_observation(state, where / "state.json")
        if layout != spec.task.observations:
            raise ParameterError(
                f"init.checkpoint: {where} holds networks of the observation {list(layout)}, "
                f"this run's environment observes {list(spec.task.observations)} "
                "(environment.observations): they must be the same"
            )


#: What the two swimmer stages share: one trajectory per iteration, Gaussian exploration,
#: one curriculum phase over the whole speed range, checkpoints every 10 iterations, and
#: the raw actions of the DPG targets bounded at 3 tau_m (deviations 46).
_SWIMMER_STAGE: dict[str, Any] = {
    "environment.backend": "swimmer",
    "iterations": 150,
    "trajectories_per_iteration": 1,
    "updates_per_iteration": 50,
    "exploration.kind": "gaussian",
    "exploration.deviation": 0.2,
    "curriculum.starts": [0],
    "curriculum.lows": [0.2],
    "curriculum.highs": [3.0],
    "curriculum.actor_freeze_iterations": 0,
    "evaluate_every": 0,
    "checkpoint_every": 10,
    "dpg.action_bound": 12.0,  # 3 tau_m: deviations 46
}

#: Each stage's departures from the TrainConfig defaults (dotted keys), the paper's values.
STAGE_DEFAULTS: dict[str, dict[str, Any]] = {
    "pretrain": {"stage": "pretrain"},
    "surrogate-dpg": {"stage": "surrogate-dpg"},
    "surrogate-dpg-random-init": {"stage": "surrogate-dpg-random-init", "init.actor": "random"},
    "transfer": {
        "stage": "transfer",
        **_SWIMMER_STAGE,
        "init.actor": "checkpoint",
        "init.checkpoint": "runs/surrogate-dpg/checkpoints/best",
        "init.load_critic": True,
    },
    "direct-swimmer": {"stage": "direct-swimmer", **_SWIMMER_STAGE, "init.actor": "random"},
}


def parse_override(text: str) -> tuple[str, Any]:
    """``"dpg.alpha=0.02"`` -> ``("dpg.alpha", 0.02)``; the value is read as TOML."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ParameterError(f"--set expects key=value (e.g. dpg.alpha=0.02), got {text!r}")
    try:
        value = tomllib.loads(f"value = {raw.strip()}")["value"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key, value


def _set_dotted(document: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    table = document
    for part in parts[:-1]:
        inner = table.setdefault(part, {})
        if not isinstance(inner, dict):
            raise ParameterError(f"{key}: {part!r} is a value, not a table")
        table = inner
    table[parts[-1]] = value


def _merge(base: dict[str, Any], extra: Mapping[str, Any]) -> dict[str, Any]:
    merged = dict(base)
    for key, value in extra.items():
        if isinstance(value, Mapping) and isinstance(merged.get(key), dict) and key != "swimmer":
            merged[key] = _merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def _coerce(name: str, hint: Any, value: Any) -> Any:
    """Check ``value`` against a field's type and convert lists to tuples."""
    origin = typing.get_origin(hint)
    if dataclasses.is_dataclass(hint):
        if not isinstance(value, Mapping):
            raise ParameterError(f"{name} must be a table, got {value!r}")
        return build(hint, value, name)  # type: ignore[arg-type]
    if origin is tuple:
        if not isinstance(value, Sequence) or isinstance(value, str):
            raise ParameterError(f"{name} must be a list, got {value!r}")
        (item,) = {a for a in typing.get_args(hint) if a is not Ellipsis}
        return tuple(_coerce(f"{name}[{i}]", item, v) for i, v in enumerate(value))
    if origin in (Mapping, dict) or hint is Mapping:
        if not isinstance(value, Mapping):
            raise ParameterError(f"{name} must be a table, got {value!r}")
        return dict(value)
    expected = {bool: "true or false", int: "a whole number", float: "a number", str: "a string"}
    if hint is float and isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    if hint in expected and type(value) is hint:
        return value
    if hint in expected:
        raise ParameterError(f"{name} must be {expected[hint]}, got {value!r}")
    return value


def build(cls: type[Any], values: Mapping[str, Any], prefix: str = "") -> Any:
    """Build the dataclass ``cls`` from a (nested) mapping, refusing unknown keys."""
    hints = typing.get_type_hints(cls)
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - known)
    if unknown:
        where = f"[{prefix}]" if prefix else "the top level"
        allowed = ", ".join(sorted(known))
        raise ParameterError(
            f"unknown setting(s) {', '.join(unknown)} in {where}; allowed: {allowed}"
        )
    dotted = f"{prefix}." if prefix else ""
    kwargs = {key: _coerce(f"{dotted}{key}", hints[key], value) for key, value in values.items()}
    return cls(**kwargs)


def load_config(
    stage: str, path: str | os.PathLike[str] | None = None, overrides: Sequence[str] = ()
) -> TrainConfig:
    """Resolve a stage's configuration: stage defaults, then the file, then ``--set``s."""
    if stage not in STAGES:
        raise ParameterError(f"stage must be one of {', '.join(STAGES)}, got {stage!r}")
    document: dict[str, Any] = {}
    for key, value in STAGE_DEFAULTS[stage].items():
        _set_dotted(document, key, value)
    if path is not None:
        file = Path(path)
        from_file = read_toml(file, "config file")
        if from_file.get("stage", stage) != stage:
            raise ParameterError(f"{file} is a {from_file['stage']!r} config, not {stage!r}")
        document = _merge(document, from_file)
    for text in overrides:
        _set_dotted(document, *parse_override(text))
    if document.get("stage", stage) != stage:
        raise ParameterError(f"stage cannot be overridden (the command's stage is {stage!r})")
    return build(TrainConfig, document)  # type: ignore[no-any-return]


def _plain(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


def config_to_toml(config: TrainConfig) -> str:
    """The resolved configuration as a TOML document (``load_config`` reads it back)."""
    return tomli_w.dumps(_plain(dataclasses.asdict(config)))
