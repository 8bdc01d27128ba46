"""The SB3 callback of a baseline run: progress bar, CSV log, the warm-up before updates."""

from __future__ import annotations

import csv
import io
import os
import time
from typing import Any

import numpy as np
from tqdm import tqdm

from kutta.baselines.dependency import MISSING
from kutta.errors import ParameterError
from kutta.fileio import write_text

try:
    from stable_baselines3.common.callbacks import BaseCallback
except ImportError:  # pragma: no cover - the optional extra is missing
    raise ParameterError(MISSING) from None

#: Columns of a baseline run's ``progress.csv``, one row per step on which episodes ended.
COLUMNS = (
    "env_steps",
    "episodes",
    "episode_reward",
    "reward_per_step",
    "gradient_steps",
    "wall_seconds",
)


class RunLog(BaseCallback):
    """Counts the episodes, shows a tqdm bar and writes ``progress.csv``.

    A row is written when episodes end (all n bodies at once at the time limit): the
    environment steps so far, the episodes so far, the mean return of the episodes that
    ended (``episode_reward``, eq. (13) summed over the episode) and its mean per step,
    the gradient steps so far and the wall time [s]. The file is rewritten whole
    (atomically) at each row: a few hundred rows at most.

    ``warmup_steps``: the run makes no gradient step until this many environment steps
    (the model's ``gradient_steps`` is held at 0 until then, then restored): fine-tuning
    fills its fresh replay buffer with the loaded policy's own transitions first.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        total_steps: int,
        label: str,
        progress_bar: bool = True,
        warmup_steps: int = 0,
    ) -> None:
        super().__init__(verbose=0)
        self.path = path
        self.total_steps = total_steps
        self.label = label
        self.progress_bar = progress_bar
        self.warmup_steps = warmup_steps
        self.rows: list[dict[str, Any]] = []
        self.episodes = 0
        self._gradient_steps = 0
        self._returns = np.zeros(0)
        self._lengths = np.zeros(0, dtype=np.int64)
        self._bar: tqdm[None] | None = None
        self._started = 0.0

    @property
    def _learner(self) -> Any:
        """The off-policy model (BaseCallback types it as any SB3 algorithm)."""
        return self.model

    def _on_training_start(self) -> None:
        bodies = self.training_env.num_envs
        self._returns = np.zeros(bodies)
        self._lengths = np.zeros(bodies, dtype=np.int64)
        self._started = time.perf_counter()
        self._gradient_steps = self._learner.gradient_steps
        if self.warmup_steps > 0:
            self._learner.gradient_steps = 0
        self._bar = tqdm(
            total=self.total_steps,
            desc=self.label,
            disable=not self.progress_bar,
            unit="step",
            dynamic_ncols=True,
        )
        write_text(self.path, _csv(self.rows))

    def _on_step(self) -> bool:
        rewards = np.asarray(self.locals["rewards"], dtype=np.float64)
        dones = np.asarray(self.locals["dones"], dtype=bool)
        self._returns += rewards
        self._lengths += 1
        if self.warmup_steps > 0 and self.num_timesteps >= self.warmup_steps:
            self._learner.gradient_steps = self._gradient_steps
            self.warmup_steps = 0
        if dones.any():
            self._record(dones)
        if self._bar is not None:
            self._bar.update(len(rewards))
        return True

    def _on_training_end(self) -> None:
        if self._bar is not None:
            self._bar.close()
        self._learner.gradient_steps = self._gradient_steps

    def _record(self, dones: np.ndarray) -> None:
        ended = np.flatnonzero(dones)
        returns, lengths = self._returns[ended], self._lengths[ended]
        self.episodes += len(ended)
        row = {
            "env_steps": int(self.num_timesteps),
            "episodes": self.episodes,
            "episode_reward": float(np.mean(returns)),
            "reward_per_step": float(np.mean(returns / lengths)),
            "gradient_steps": int(self.model._n_updates),
            "wall_seconds": time.perf_counter() - self._started,
        }
        self.rows.append(row)
        self._returns[ended] = 0.0
        self._lengths[ended] = 0
        write_text(self.path, _csv(self.rows))
        if self._bar is not None:
            self._bar.set_postfix(reward_per_step=f"{row['reward_per_step']:.3f}")


def _csv(rows: list[dict[str, Any]]) -> str:
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(COLUMNS), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return text.getvalue()
