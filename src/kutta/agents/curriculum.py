"""The curriculum of target speeds and the actor freeze (section "Deterministic policy
gradient ...").

Iterations count from 0. The paper trains at ``u_t = 1`` first; "after 500 iterations"
``u_t`` is drawn per trajectory from U[0.8, 1.2], then U[0.6, 1.6], U[0.4, 2.0] and
U[0.2, 3.0] after 1000, 1500 and 2500 iterations. The actor step alpha is 0 for the first
10 iterations, while the randomly initialised critic catches up with the pre-trained actor.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

from kutta import checks
from kutta.envs.task import validate_target_range
from kutta.errors import ParameterError

#: The paper's schedule: (first iteration, low u_t, high u_t).
PAPER_SCHEDULE = ((0, 1.0, 1.0), (500, 0.8, 1.2), (1000, 0.6, 1.6), (1500, 0.4, 2.0),
                  (2500, 0.2, 3.0))  # fmt: skip


@dataclass(frozen=True)
class Curriculum:
    """Piecewise-constant range of u_t over iterations, and the actor's frozen start.

    Attributes:
        starts: first iteration of each stage; the first is 0, strictly increasing.
        lows, highs: the (low, high) u_t range of each stage [BL/s].
        actor_freeze_iterations: iterations at the start with alpha = 0.
    """

    starts: tuple[int, ...] = tuple(s for s, _, _ in PAPER_SCHEDULE)
    lows: tuple[float, ...] = tuple(low for _, low, _ in PAPER_SCHEDULE)
    highs: tuple[float, ...] = tuple(high for _, _, high in PAPER_SCHEDULE)
    actor_freeze_iterations: int = 10

    def __post_init__(self) -> None:
        starts, lows, highs = tuple(self.starts), tuple(self.lows), tuple(self.highs)
        if not (len(starts) == len(lows) == len(highs) >= 1):
            raise ParameterError(
                "curriculum.starts, curriculum.lows and curriculum.highs must be non-empty "
                f"lists of one length, got {len(starts)}, {len(lows)} and {len(highs)}"
            )
        if starts[0] != 0 or any(b <= a for a, b in itertools.pairwise(starts)):
            raise ParameterError(
                f"curriculum.starts must begin at 0 and increase strictly, got {list(starts)}"
            )
        for pair in zip(lows, highs, strict=True):
            validate_target_range(pair)
        object.__setattr__(self, "starts", tuple(int(s) for s in starts))
        object.__setattr__(self, "lows", tuple(float(v) for v in lows))
        object.__setattr__(self, "highs", tuple(float(v) for v in highs))
        freeze = self.actor_freeze_iterations
        if isinstance(freeze, bool) or not isinstance(freeze, int) or freeze < 0:
            raise ParameterError(
                f"curriculum.actor_freeze_iterations must be a whole number >= 0, got {freeze!r}"
            )

    def target_range(self, iteration: int) -> tuple[float, float]:
        """The (low, high) u_t range of ``iteration`` (>= 0)."""
        checks.non_negative("iteration", iteration)
        stage = max(i for i, start in enumerate(self.starts) if start <= iteration)
        return self.lows[stage], self.highs[stage]

    def alpha(self, iteration: int, alpha: float) -> float:
        """The actor step of ``iteration``: 0 while frozen, ``alpha`` after."""
        return 0.0 if iteration < self.actor_freeze_iterations else alpha
