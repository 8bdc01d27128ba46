"""Fixtures shared by the training tests."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from kutta.agents import trainer
from kutta.agents.config import TrainConfig

#: ``killed_and_resumed(config, directory, between=None)``.
KillAndResume = Callable[[TrainConfig, Path, Callable[[], None] | None], None]


@pytest.fixture
def killed_and_resumed(monkeypatch: pytest.MonkeyPatch) -> KillAndResume:
    """Train ``config`` into ``directory``, killed (KeyboardInterrupt) as iteration 3 starts
    (after the checkpoint at 2 and one more logged iteration), run ``between`` if given, then
    resume it to the end."""

    def run(config: TrainConfig, directory: Path, between: Callable[[], None] | None) -> None:
        real_iteration = trainer._iteration

        def killed_at_iteration_three(run: trainer._Run) -> dict[str, object]:
            if run.iteration == 3:
                raise KeyboardInterrupt
            return real_iteration(run)

        monkeypatch.setattr(trainer, "_iteration", killed_at_iteration_three)
        with pytest.raises(KeyboardInterrupt):
            trainer.train(config, directory)
        if between is not None:
            between()
        monkeypatch.setattr(trainer, "_iteration", real_iteration)
        trainer.train(config, directory, resume=True)

    return run
