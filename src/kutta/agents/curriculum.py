"""The curriculum of target speeds and the actor freeze (section "Deterministic policy
gradient ...").

Iterations count from 0. The paper trains at ``u_t = 1`` first; "after 500 iterations"
``u_t`` is drawn per trajectory from U[0.8, 1.2], then U[0.6, 1.6], U[0.4, 2.0] and
U[0.2, 3.0] after 1000, 1500 and 2500 iterations. The actor step alpha is 0 for the first
10 iterations, while the randomly initialised critic catches up with the pre-trained actor.

:class:`HeadingCurriculum` (beyond the paper) varies theta_target within episodes.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from kutta import checks
from kutta.agents.rollout import HeadingSchedule
from kutta.envs.task import validate_target_range
from kutta.errors import ParameterError

#: The paper's schedule: (first iteration, low u_t, high u_t).
PAPER_SCHEDULE = (
    (0, 1.0, 1.0),
    (500, 0.8, 1.2),
    (1000, 0.6, 1.6),
    (1500, 0.4, 2.0),
    (2500, 0.2, 3.0),
)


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


# --------------------------------------------------------------------- heading curriculum

#: Kinds of heading curriculum: none (the paper), steps, ramps, or a mixture of both.
HEADING_KINDS = ("none", "steps", "ramps", "mixed")
#: Entropy word that separates an episode's heading draws from its exploration noise.
HEADING_STREAM = 0x48454144  # "HEAD"


@dataclass(frozen=True)
class HeadingCurriculum:
    """theta_target changing within training episodes, harder as training goes on.

    Beyond the paper (its conclusion proposes it; ``docs/tracking.md``): the paper trains at
    a constant theta_target, so its policy meets the pure pursuit's moving target only at
    tracking time. A drawn episode holds theta_target = 0 for ``hold_seconds`` (the start
    from rest), then changes it every ``segment_seconds``: a *step* adds U[-s, s] and holds,
    a *ramp* turns at a rate U[-r, r] from where the target is (a circle of radius R at
    speed u needs r = u / R). The limits (s, r) grow stage by stage, from small steps to
    the turn rates the tracking paths need.

    Attributes:
        kind: one of :data:`HEADING_KINDS`; ``"none"`` draws nothing (the paper's training).
        starts: first iteration of each stage; the first is 0, strictly increasing.
        max_steps: largest heading step s of each stage [rad], in [0, pi].
        max_rates: largest turn rate r of each stage [rad/s], >= 0.
        segment_seconds: time between changes of the target [s], > 0.
        hold_seconds: time at theta_target = 0 after the reset [s], >= 0.
        fraction: share of the episodes that get a schedule (the others keep the paper's
            constant heading), in [0, 1].
    """

    kind: str = "none"
    starts: tuple[int, ...] = (0,)
    max_steps: tuple[float, ...] = (0.0,)
    max_rates: tuple[float, ...] = (0.0,)
    segment_seconds: float = 20.0
    hold_seconds: float = 20.0
    fraction: float = 0.5

    def __post_init__(self) -> None:
        if self.kind not in HEADING_KINDS:
            raise ParameterError(
                f"heading_curriculum.kind must be one of {', '.join(HEADING_KINDS)}, "
                f"got {self.kind!r}"
            )
        starts, steps, rates = tuple(self.starts), tuple(self.max_steps), tuple(self.max_rates)
        if not (len(starts) == len(steps) == len(rates) >= 1):
            raise ParameterError(
                "heading_curriculum.starts, .max_steps and .max_rates must be non-empty lists "
                f"of one length, got {len(starts)}, {len(steps)} and {len(rates)}"
            )
        if starts[0] != 0 or any(b <= a for a, b in itertools.pairwise(starts)):
            raise ParameterError(
                "heading_curriculum.starts must begin at 0 and increase strictly, "
                f"got {list(starts)}"
            )
        for step in steps:
            if not 0.0 <= checks.finite("heading_curriculum.max_steps", step) <= math.pi:
                raise ParameterError(
                    f"heading_curriculum.max_steps must lie in [0, pi] rad, got {step!r}"
                )
        object.__setattr__(self, "starts", tuple(int(s) for s in starts))
        object.__setattr__(self, "max_steps", tuple(float(v) for v in steps))
        object.__setattr__(
            self,
            "max_rates",
            tuple(checks.non_negative("heading_curriculum.max_rates", v) for v in rates),
        )
        object.__setattr__(
            self,
            "segment_seconds",
            checks.positive("heading_curriculum.segment_seconds", self.segment_seconds),
        )
        object.__setattr__(
            self,
            "hold_seconds",
            checks.non_negative("heading_curriculum.hold_seconds", self.hold_seconds),
        )
        fraction = checks.non_negative("heading_curriculum.fraction", self.fraction)
        if fraction > 1.0:
            raise ParameterError(f"heading_curriculum.fraction must lie in [0, 1], got {fraction}")
        object.__setattr__(self, "fraction", fraction)

    @property
    def enabled(self) -> bool:
        """True unless ``kind`` is ``"none"``."""
        return self.kind != "none"

    def limits(self, iteration: int) -> tuple[float, float]:
        """(largest step [rad], largest turn rate [rad/s]) of ``iteration`` (>= 0)."""
        checks.non_negative("iteration", iteration)
        stage = max(i for i, start in enumerate(self.starts) if start <= iteration)
        return self.max_steps[stage], self.max_rates[stage]

    def draw(self, iteration: int, seed: int, seconds: float) -> HeadingSchedule | None:
        """The heading schedule of one episode of ``seconds`` [s], or None (constant).

        Drawn from a generator seeded by the episode's ``seed`` (its own stream, apart from
        the exploration noise), so the schedule is a function of (iteration, seed) alone.
        Without a curriculum (``kind = "none"``) nothing is drawn.
        """
        if not self.enabled:
            return None
        rng = np.random.default_rng([int(seed), HEADING_STREAM])
        largest_step, largest_rate = self.limits(iteration)
        if rng.random() >= self.fraction or (largest_step == 0.0 and largest_rate == 0.0):
            return None
        times, headings, rates = [0.0], [0.0], [0.0]
        start = self.hold_seconds if self.hold_seconds > 0.0 else 0.0
        while start < seconds:
            end_of_last = headings[-1] + rates[-1] * (start - times[-1])
            ramp = self.kind == "ramps" or (self.kind == "mixed" and rng.random() < 0.5)
            if ramp:
                heading, rate = end_of_last, float(rng.uniform(-largest_rate, largest_rate))
            else:
                heading, rate = end_of_last + float(rng.uniform(-largest_step, largest_step)), 0.0
            if start == 0.0:
                headings[0], rates[0] = heading, rate
            else:
                times.append(start)
                headings.append(heading)
                rates.append(rate)
            start += self.segment_seconds
        return HeadingSchedule(tuple(times), tuple(headings), tuple(rates))
