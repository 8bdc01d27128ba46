"""The settings of an SB3 baseline run, typed: :class:`BaselineConfig` and its budgets.

A run is one frozen :class:`BaselineConfig`: defaults, then a TOML file, then
``--set key=value`` (the same reader as ``kutta train``'s, :func:`kutta.agents.config.build`).
Everything not named here is stable-baselines3's default for the algorithm; the ``sb3``
table passes further keyword arguments of the SB3 constructor (a fixed list, below).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w

from kutta import checks
from kutta.agents.config import EnvironmentConfig, build, parse_override
from kutta.agents.curriculum import PAPER_SCHEDULE
from kutta.envs.task import validate_target_range
from kutta.errors import ParameterError
from kutta.fileio import read_toml

#: The algorithms, by their ``--algorithm`` names.
ALGORITHMS = ("td3", "sac")
#: The paper's actor: 5 hidden layers of 40 ReLU units (also the critics').
PAPER_NET_ARCH = (40, 40, 40, 40, 40)
#: The u_t range the paper's curriculum ends on (its last stage), [BL/s].
FINAL_TARGET_RANGE = (PAPER_SCHEDULE[-1][1], PAPER_SCHEDULE[-1][2])
#: Keyword arguments of the SB3 constructors that the ``sb3`` table may set.
SB3_KEYWORDS = {
    "td3": (
        "learning_rate",
        "buffer_size",
        "learning_starts",
        "batch_size",
        "tau",
        "gamma",
        "policy_delay",
        "target_policy_noise",
        "target_noise_clip",
    ),
    "sac": (
        "learning_rate",
        "buffer_size",
        "learning_starts",
        "batch_size",
        "tau",
        "gamma",
        "ent_coef",
        "target_update_interval",
        "target_entropy",
    ),
}


@dataclass(frozen=True)
class BaselineConfig:
    """One SB3 TD3 or SAC run on kutta's batched environment.

    Attributes:
        algorithm: ``"td3"`` or ``"sac"``.
        env_steps: environment steps of the run (transitions, summed over the bodies).
        seed: seeds SB3 (torch, numpy, the action space) and the bodies (seed + i).
        n_envs: bodies stepped together (:class:`~kutta.baselines.vec_env.KuttaVecEnv`).
        train_freq: vector-env steps (each of ``n_envs`` transitions) between updates.
        gradient_steps: gradient steps per update (-1: one per transition collected).
        net_arch: hidden widths of actor and critics (ReLU); the paper's 5 x 40 by default.
        action_noise: TD3 only: standard deviation of Gaussian exploration noise on the
            action in [-1, 1] (0: none, SB3's default).
        u_target_range: (low, high) of the uniform draw of u_t per episode [BL/s]; the
            range the paper's curriculum ends on by default.
        environment: the environment (``backend = "sleigh"`` to train, ``"swimmer"`` to
            fine-tune), as in ``kutta train``'s ``[environment]``.
        sb3: further SB3 constructor keywords (:data:`SB3_KEYWORDS`).
        init_checkpoint: a baseline checkpoint to continue from (fine-tuning), or "".
        warmup_steps: environment steps before the first gradient step (0: SB3's
            ``learning_starts`` alone decides; fine-tuning acts with the loaded policy).
        progress_bar: show a tqdm bar.
        torch_threads: torch's intra-op threads (1: the networks are tiny).
    """

    algorithm: str = "td3"
    env_steps: int = 100_000
    seed: int = 0
    n_envs: int = 8
    train_freq: int = 1
    gradient_steps: int = 1
    net_arch: tuple[int, ...] = PAPER_NET_ARCH
    action_noise: float = 0.0
    u_target_range: tuple[float, float] = FINAL_TARGET_RANGE
    environment: EnvironmentConfig = field(default_factory=EnvironmentConfig)
    sb3: Mapping[str, Any] = field(default_factory=dict)
    init_checkpoint: str = ""
    warmup_steps: int = 0
    progress_bar: bool = True
    torch_threads: int = 1

    def __post_init__(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise ParameterError(
                f"algorithm must be one of {', '.join(ALGORITHMS)}, got {self.algorithm!r}"
            )
        for name in ("env_steps", "n_envs", "train_freq", "torch_threads"):
            checks.positive_int(name, getattr(self, name))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError(f"seed must be a whole number >= 0, got {self.seed!r}")
        steps = self.gradient_steps
        if isinstance(steps, bool) or not isinstance(steps, int) or (steps < 1 and steps != -1):
            raise ParameterError(
                f"gradient_steps must be a whole number >= 1, or -1 (one per transition), "
                f"got {steps!r}"
            )
        if isinstance(self.warmup_steps, bool) or not isinstance(self.warmup_steps, int):
            raise ParameterError(f"warmup_steps must be a whole number, got {self.warmup_steps!r}")
        checks.non_negative("warmup_steps", self.warmup_steps)
        if not self.net_arch:
            raise ParameterError("net_arch must list at least one hidden width, got []")
        object.__setattr__(
            self, "net_arch", tuple(checks.positive_int("net_arch", w) for w in self.net_arch)
        )
        noise = checks.non_negative("action_noise", self.action_noise)
        if noise > 0.0 and self.algorithm != "td3":
            raise ParameterError(
                f"action_noise is TD3's exploration noise; SAC explores by its own entropy, "
                f"got action_noise = {noise} with algorithm {self.algorithm!r}"
            )
        object.__setattr__(self, "action_noise", noise)
        object.__setattr__(self, "u_target_range", validate_target_range(self.u_target_range))
        checks.known_keys(
            f"sb3 setting(s) of {self.algorithm}", self.sb3, SB3_KEYWORDS[self.algorithm]
        )
        object.__setattr__(self, "sb3", dict(self.sb3))


@dataclass(frozen=True)
class BaselineBudget:
    """How much a baseline runs: surrogate steps, bodies, update ratio, swimmer steps.

    Attributes:
        name: ``"quick"`` or ``"full"``.
        env_steps: environment steps on the surrogate.
        n_envs: sleighs stepped together.
        train_freq, gradient_steps: as :class:`BaselineConfig`'s (the update ratio is
            ``gradient_steps / (train_freq * n_envs)`` per transition).
        swimmer_steps: environment steps of the fine-tuning on the swimmer (0: none).
        swimmer_n_envs, swimmer_gradient_steps: the fine-tuning's bodies and gradient
            steps per vector-env step (``train_freq`` 1).
    """

    name: str
    env_steps: int
    n_envs: int
    train_freq: int
    gradient_steps: int
    swimmer_steps: int
    swimmer_n_envs: int
    swimmer_gradient_steps: int

    def __post_init__(self) -> None:
        for name in ("env_steps", "n_envs", "train_freq", "swimmer_n_envs"):
            checks.positive_int(f"budget.{name}", getattr(self, name))
        if self.swimmer_steps != 0:
            checks.positive_int("budget.swimmer_steps", self.swimmer_steps)

    def surrogate_changes(self) -> dict[str, Any]:
        """The :class:`BaselineConfig` fields of the surrogate run."""
        return {
            "env_steps": self.env_steps,
            "n_envs": self.n_envs,
            "train_freq": self.train_freq,
            "gradient_steps": self.gradient_steps,
        }

    def swimmer_changes(self) -> dict[str, Any]:
        """The :class:`BaselineConfig` fields of the fine-tuning on the swimmer."""
        return {
            "env_steps": self.swimmer_steps,
            "n_envs": self.swimmer_n_envs,
            "train_freq": 1,
            "gradient_steps": self.swimmer_gradient_steps,
        }


#: Budgets of the baselines (measured on 2 cores: docs/baselines.md).
QUICK = BaselineBudget("quick", 20_000, 8, 1, 4, 2_000, 1, 1)
FULL = BaselineBudget("full", 100_000, 8, 1, 8, 10_000, 1, 1)
BUDGETS = {"quick": QUICK, "full": FULL}


def baseline_budget(name: str) -> BaselineBudget:
    """The budget called ``name`` (``quick`` or ``full``)."""
    if name not in BUDGETS:
        raise ParameterError(f"budget must be one of {', '.join(BUDGETS)}, got {name!r}")
    return BUDGETS[name]


def load_baseline_config(
    path: str | os.PathLike[str] | None = None,
    overrides: Sequence[str] = (),
    base: BaselineConfig | None = None,
) -> BaselineConfig:
    """``base`` (the defaults), then the TOML file ``path``, then ``key=value`` overrides."""
    document = config_to_dict(base or BaselineConfig())
    if path is not None:
        document = _merge(document, read_toml(Path(path), "baseline config file"))
    for text in overrides:
        key, value = parse_override(text)
        _set_dotted(document, key, value)
    return build(BaselineConfig, document)  # type: ignore[no-any-return]


def config_to_dict(config: BaselineConfig) -> dict[str, Any]:
    """The configuration as plain TOML/JSON values (lists for tuples)."""
    return _plain(dataclasses.asdict(config))  # type: ignore[no-any-return]


def config_to_toml(config: BaselineConfig) -> str:
    """The resolved configuration as TOML (:func:`load_baseline_config` reads it back)."""
    return tomli_w.dumps(config_to_dict(config))


def _plain(value: Any) -> Any:
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    return value


def _merge(base: dict[str, Any], extra: Mapping[str, Any]) -> dict[str, Any]:
    merged = dict(base)
    for key, value in extra.items():
        inner = merged.get(key)
        if isinstance(value, Mapping) and isinstance(inner, dict) and key not in ("swimmer",):
            merged[key] = _merge(inner, value)
        else:
            merged[key] = value
    return merged


def _set_dotted(document: dict[str, Any], key: str, value: Any) -> None:
    *tables, last = key.split(".")
    table = document
    for part in tables:
        inner = table.setdefault(part, {})
        if not isinstance(inner, dict):
            raise ParameterError(f"{key}: {part!r} is a value, not a table")
        table = inner
    table[last] = value
