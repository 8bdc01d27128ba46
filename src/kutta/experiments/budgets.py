"""Budgets of ``kutta reproduce``: the paper's (``full``) and a reduced one (``quick``)."""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

from kutta import checks
from kutta.analysis import LIMIT_CYCLE_DURATION, LIMIT_CYCLE_WINDOW
from kutta.errors import ParameterError

if TYPE_CHECKING:
    from kutta.agents.config import SelectionSettings
    from kutta.experiments.controller_grid import EvaluationGrid

#: Names of the budgets.
BUDGETS = ("quick", "full")


@dataclass(frozen=True)
class Budget:
    """How much of each stage ``kutta reproduce`` runs.

    Attributes:
        name: ``"quick"``, ``"full"``, or another label for a custom budget.
        seeds: seeds of each compared training run (medians and spread over them).
        surrogate_iterations: DPG iterations on the surrogate (paper: 3000).
        curriculum_starts: iterations at which the five u_t ranges of the velocity
            curriculum begin (paper: 0, 500, 1000, 1500, 2500).
        evaluate_every: iterations between deterministic evaluations (Fig. 5a/5b curves).
        swimmer_trajectories: swimmer trajectories of a fine-tuning or direct run (m = 1 per
            iteration; paper: 150).
        swimmer_updates: DPG updates per swimmer trajectory (paper: 7500 / 150 = 50).
        tracking_seconds: longest simulated time of a path-tracking run [s].
        evaluation_seconds: length of each deterministic evaluation episode [s] (the
            paper's 100 s from rest; the first half is dropped as transient).
        baseline_budget: the SB3 baselines' budget (``kutta.baselines.config``: ``quick``,
            ``full``) of the ``baselines`` stage.
        baselines_by_default: whether ``kutta reproduce`` runs the ``baselines`` stage
            when no stages are named (``--baselines/--no-baselines`` overrides it).
        grid_seeds: seeds of the ``baselines`` stage's evaluation grid (the first of
            the default grid's 0, 1, 2).
        limit_cycle_seconds: length of the fig2 stage's swimmer runs from rest [s] (the
            limit cycle: the last third, at most ``LIMIT_CYCLE_WINDOW``, of
            ``LIMIT_CYCLE_DURATION`` by default).
        selections: times each surrogate and swimmer run measures its learner on the
            deterministic selection episodes and keeps the best as ``best``
            (``selection.kind = "evaluation"``, deviation 44); 0 keeps the paper's rule,
            the best epoch reward.
        improved_by_default: whether ``kutta reproduce`` runs the ``improved`` stage (kutta's
            improved controller, beyond the paper) when no stages are named
            (``--improved/--no-improved`` overrides it).
    """

    name: str
    seeds: int
    surrogate_iterations: int
    curriculum_starts: tuple[int, int, int, int, int]
    evaluate_every: int
    swimmer_trajectories: int
    swimmer_updates: int
    tracking_seconds: float
    evaluation_seconds: float = 100.0
    baseline_budget: str = "quick"
    baselines_by_default: bool = False
    grid_seeds: int = 1
    selections: int = 3
    limit_cycle_seconds: float = LIMIT_CYCLE_DURATION
    improved_by_default: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError(f"a budget needs a name, got {self.name!r}")
        for field in (
            "seeds",
            "surrogate_iterations",
            "evaluate_every",
            "swimmer_trajectories",
            "swimmer_updates",
        ):
            checks.positive_int(field, getattr(self, field))
        checks.positive("tracking_seconds", self.tracking_seconds)
        checks.positive("evaluation_seconds", self.evaluation_seconds)
        checks.positive("limit_cycle_seconds", self.limit_cycle_seconds)
        checks.positive_int("grid_seeds", self.grid_seeds)
        if isinstance(self.selections, bool) or not isinstance(self.selections, int):
            raise ParameterError(f"selections must be a whole number, got {self.selections!r}")
        checks.non_negative("selections", self.selections)
        if self.baseline_budget not in ("quick", "full"):
            raise ParameterError(
                f"baseline_budget must be quick or full, got {self.baseline_budget!r}"
            )
        starts = self.curriculum_starts
        if starts[0] != 0 or any(b <= a for a, b in itertools.pairwise(starts)):
            raise ParameterError(f"curriculum_starts must rise from 0, got {starts}")

    def grid(self) -> EvaluationGrid:
        """The evaluation grid of the ``baselines`` stage: the default one's targets, the
        first ``grid_seeds`` of its seeds."""
        from kutta.experiments.controller_grid import DEFAULT_GRID, EvaluationGrid

        seeds = tuple(range(self.grid_seeds))
        return EvaluationGrid(**{**DEFAULT_GRID.describe(), "seeds": seeds})

    def limit_cycle_window(self) -> float:
        """The analysis window [s] at the end of the fig2 runs: the last third of
        :attr:`limit_cycle_seconds`, at most ``LIMIT_CYCLE_WINDOW``."""
        return min(LIMIT_CYCLE_WINDOW, self.limit_cycle_seconds / 3.0)

    def selection(self, iterations: int) -> SelectionSettings:
        """How a run of ``iterations`` chooses its best checkpoint: measured about
        :attr:`selections` times on the selection episodes, or the paper's rule if 0."""
        from kutta.agents.config import SelectionSettings

        if self.selections == 0:
            return SelectionSettings()
        return SelectionSettings(kind="evaluation", every=max(1, -(-iterations // self.selections)))

    def as_dict(self) -> dict[str, object]:
        """A TOML/JSON-ready dictionary."""
        return asdict(self)


#: The paper's budgets (``full``; deviations 29 for the swimmer stages) and a reduced one
#: that runs the whole pipeline in minutes (``quick``, the README's main job), one a row with
#: the fields in order: name, seeds, surrogate_iterations, curriculum_starts, evaluate_every,
#: swimmer_trajectories, swimmer_updates, tracking_seconds.
FULL = Budget(
    "full",
    3,
    3000,
    (0, 500, 1000, 1500, 2500),
    10,
    150,
    50,
    300.0,
    baseline_budget="full",
    baselines_by_default=True,
    grid_seeds=3,
    selections=10,
    improved_by_default=True,
)
QUICK = Budget("quick", 1, 120, (0, 20, 40, 60, 100), 5, 8, 25, 150.0)


def budget(name: str) -> Budget:
    """The budget called ``name``."""
    if name == "quick":
        return QUICK
    if name == "full":
        return FULL
    raise ParameterError(f"budget must be one of {', '.join(BUDGETS)}, got {name!r}")
