"""The tuned gait baseline: tau = clip(A sin(w t) + K theta_e, -tau_m, tau_m).

The three parameters depend on the target speed through a table (:class:`GaitTable`):
A, w and K are interpolated linearly in u_t between its rows and held at the end rows
outside them. :func:`search_gait` fills the table on a surrogate (the sleigh) at training
targets that are not the evaluation grid's (u_t = 0.6, 0.9, ..., 2.4 by default): for each
target, a coarse grid over (A, w, K), then a compass search from its best point, both
maximising the mean reward per step of eq. (13) (the paper's weights) over a few training
episodes (:class:`GaitSearchSettings`). The table is saved as JSON (:func:`save_gait`) and
loaded back as a :class:`~kutta.experiments.controller_grid.Controller`
(:func:`load_gait`), to run unchanged on the evaluation grid, on the surrogate or the
swimmer (``docs/evaluation.md``).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kutta import checks
from kutta.envs.spec import EnvironmentSpec
from kutta.envs.task import TARGET_SPEED_MAX, tracking_reward
from kutta.errors import ParameterError
from kutta.experiments.controller_grid import (
    PAPER_REWARD,
    BatchJob,
    BatchRecord,
    GridCase,
    GridEpisode,
    describe_environment,
    grid_environment,
    initial_state,
    run_batches,
)
from kutta.fileio import read_json_object, write_json
from kutta.parallel.executors import Executor

#: The control law, as the gait's JSON file states it.
LAW = "tau = clip(A sin(w t) + K theta_e, -tau_m, tau_m)"
#: ``kind`` and ``format`` of a gait's JSON file.
GAIT_KIND, GAIT_FORMAT = "kutta.sine-gait", 1
#: Names of the three parameters, in the order of a point of the search.
PARAMETERS = ("amplitude", "frequency", "gain")
#: How a table goes from one row to the next (:attr:`GaitTable.between`).
BETWEEN_ROWS = ("linear", "nearest")


@dataclass(frozen=True)
class GaitTable:
    """The gait's parameters against u_t: rows, and how to go from one row to the next.

    Between two rows, (A, w, K) are interpolated linearly (``"linear"``) or taken from the
    nearer row (``"nearest"``; the lower one at the midpoint); outside the rows they are
    held at the end rows.

    Attributes:
        u_target: (R,) target speeds of the rows [BL/s], strictly increasing.
        amplitude: (R,) A of each row [-] (>= 0).
        frequency: (R,) w of each row [rad/s] (> 0).
        gain: (R,) K of each row [1/rad] (finite).
        between: (R - 1,) ``"linear"`` or ``"nearest"`` for each interval between rows;
            empty: linear everywhere.
    """

    u_target: tuple[float, ...]
    amplitude: tuple[float, ...]
    frequency: tuple[float, ...]
    gain: tuple[float, ...]
    between: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        columns = {name: getattr(self, name) for name in ("u_target", *PARAMETERS)}
        try:
            lengths = {name: len(values) for name, values in columns.items()}
        except TypeError:
            raise ParameterError(
                f"a gait table's columns must be lists of numbers, got {columns!r}"
            ) from None
        if len(set(lengths.values())) != 1 or lengths["u_target"] < 1:
            raise ParameterError(
                f"a gait table needs the same number (>= 1) of u_target, amplitude, frequency "
                f"and gain values, got {lengths}"
            )
        for name, values in columns.items():
            object.__setattr__(self, name, tuple(checks.finite(f"gait {name}", v) for v in values))
        speeds = self.u_target
        if any(b <= a for a, b in itertools.pairwise(speeds)) or not (
            speeds[0] >= 0.0 and speeds[-1] <= TARGET_SPEED_MAX
        ):
            raise ParameterError(
                f"a gait table's u_target must increase strictly within [0, "
                f"{TARGET_SPEED_MAX}] BL/s, got {list(speeds)}"
            )
        if min(self.amplitude) < 0.0 or min(self.frequency) <= 0.0:
            raise ParameterError(
                f"a gait's amplitudes must be >= 0 and its frequencies > 0, got "
                f"{list(self.amplitude)} and {list(self.frequency)}"
            )
        between = tuple(self.between) or ("linear",) * (len(speeds) - 1)
        if len(between) != len(speeds) - 1 or any(m not in BETWEEN_ROWS for m in between):
            raise ParameterError(
                f"a gait table's between must give one of {', '.join(BETWEEN_ROWS)} for each "
                f"of its {len(speeds) - 1} interval(s), got {list(self.between)}"
            )
        object.__setattr__(self, "between", between)

    def parameters(self, u_target: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A, w, K), each (B,) float64, at (B,) target speeds [BL/s]."""
        speeds = np.asarray(u_target, dtype=np.float64)
        rows = np.array(self.u_target)
        columns = [np.array(getattr(self, name)) for name in PARAMETERS]
        linear = [np.interp(speeds, rows, column) for column in columns]
        if "nearest" not in self.between:
            return linear[0], linear[1], linear[2]
        interval = np.clip(np.searchsorted(rows, speeds, side="right") - 1, 0, rows.size - 2)
        lower = speeds - rows[interval] <= rows[interval + 1] - speeds
        nearest = np.where(lower, interval, interval + 1)
        use = np.array([mode == "nearest" for mode in self.between])[interval]
        chosen = [np.where(use, c[nearest], v) for c, v in zip(columns, linear, strict=True)]
        return chosen[0], chosen[1], chosen[2]

    def to_dict(self) -> dict[str, list[float] | list[str]]:
        """The columns and the intervals' modes as lists (JSON-ready)."""
        return {name: list(values) for name, values in dataclasses.asdict(self).items()}


class TunedGait:
    """The gait of a :class:`GaitTable` as a controller: reads (theta_e, u_t).

    The torque is ``A sin(w t) + K theta_e`` with (A, w, K) at each body's u_t and t the
    time since the episode start; the evaluation clips it to +-tau_m.
    """

    observation_fields: tuple[str, ...] = ("theta_e", "u_t")

    def __init__(self, table: GaitTable, name: str = "tuned-gait") -> None:
        self.table = table
        self.name = name

    def reset(self, batch: int) -> None:
        checks.positive_int("batch", batch)

    def torque(self, observations: np.ndarray, time: float) -> np.ndarray:
        amplitude, frequency, gain = self.table.parameters(observations[:, 1])
        torque: np.ndarray = amplitude * np.sin(frequency * time) + gain * observations[:, 0]
        return torque


class SineGaits:
    """B fixed gaits, one per body (the search's candidates): reads theta_e.

    Args:
        amplitude, frequency, gain: (B,) float64 A [-], w [rad/s], K [1/rad] of each body.
    """

    observation_fields: tuple[str, ...] = ("theta_e",)

    def __init__(
        self,
        amplitude: np.ndarray,
        frequency: np.ndarray,
        gain: np.ndarray,
        name: str = "sine-gaits",
    ) -> None:
        self.amplitude = np.asarray(amplitude, dtype=np.float64)
        self.frequency = np.asarray(frequency, dtype=np.float64)
        self.gain = np.asarray(gain, dtype=np.float64)
        self.name = name

    def reset(self, batch: int) -> None:
        if batch != self.amplitude.size:
            raise ParameterError(
                f"{self.name} holds {self.amplitude.size} gaits, not {batch} (one per body)"
            )

    def torque(self, observations: np.ndarray, time: float) -> np.ndarray:
        torque: np.ndarray = self.amplitude * np.sin(self.frequency * time)
        torque += self.gain * observations[:, 0]
        return torque


# -- the JSON file --------------------------------------------------------------------------


def save_gait(
    path: str | os.PathLike[str], gait: TunedGait, search: dict[str, Any] | None = None
) -> None:
    """Write ``gait`` (its law, table and name, and how it was found) as JSON, atomically."""
    entry: dict[str, Any] = {
        "kind": GAIT_KIND,
        "format": GAIT_FORMAT,
        "name": gait.name,
        "law": LAW,
        "interpolation": "between rows: linear in u_t or the nearer row, as 'between' says "
        "for each interval; outside the rows: the end rows",
        "table": gait.table.to_dict(),
    }
    if search is not None:
        entry["search"] = search
    write_json(path, entry)


def load_gait(path: str | os.PathLike[str]) -> TunedGait:
    """The :class:`TunedGait` of a file :func:`save_gait` wrote.

    Raises:
        ParameterError: naming the file, if it is missing, not JSON, of another kind or
            format, or its table is damaged.
    """
    source = checks.input_file("gait", path)
    entry = read_json_object(source, "gait file")
    if entry.get("kind") != GAIT_KIND or entry.get("format") != GAIT_FORMAT:
        raise ParameterError(
            f"{source} is not a kutta gait file (kind {GAIT_KIND!r}, format {GAIT_FORMAT}), "
            f"got kind {entry.get('kind')!r}, format {entry.get('format')!r}"
        )
    table = entry.get("table")
    if not isinstance(table, dict):
        raise ParameterError(f"{source}: the gait file has no table")
    checks.known_keys("gait table column(s)", table, ("u_target", *PARAMETERS, "between"))
    missing = [name for name in ("u_target", *PARAMETERS) if name not in table]
    if missing:
        raise ParameterError(f"{source}: the gait table lacks {', '.join(missing)}")
    try:
        gait_table = GaitTable(**table)
    except ParameterError as error:
        raise ParameterError(f"{source}: {error}") from None
    name = entry.get("name", source.stem)
    return TunedGait(gait_table, str(name))


# -- the search -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Refinement:
    """The result of :func:`coarse_then_refine` for P problems.

    Attributes:
        coarse: (P, D) best point of the coarse grid of each problem.
        coarse_values: (P,) its objective.
        best: (P, D) best point after the compass search.
        values: (P,) its objective.
        points: points evaluated per problem (coarse and compass search).
    """

    coarse: np.ndarray
    coarse_values: np.ndarray
    best: np.ndarray
    values: np.ndarray
    points: int


def coarse_then_refine(
    objective: Callable[[np.ndarray], np.ndarray],
    problems: int,
    axes: Sequence[Sequence[float]],
    lower: Sequence[float],
    upper: Sequence[float],
    steps: Sequence[float],
    rounds: int,
) -> Refinement:
    """Maximise P independent objectives: a coarse grid, then a compass search.

    The coarse grid is the Cartesian product of ``axes``. From its best point each
    problem takes ``rounds`` rounds of a compass search: the 3^D - 1 neighbours at
    -+``step`` along each axis (clipped to [lower, upper]); a better neighbour becomes the
    point, else the steps halve. Deterministic; the first of equal points wins.

    Args:
        objective: (P, N, D) float64 points -> (P, N) values; problem p's row p.
        problems: P.
        axes: D sequences of coarse values.
        lower, upper: (D,) bounds of the compass search.
        steps: (D,) its first steps.
        rounds: its rounds (>= 0).
    """
    grid = np.array(list(itertools.product(*axes)), dtype=np.float64)
    low, high = np.asarray(lower, dtype=np.float64), np.asarray(upper, dtype=np.float64)
    values = objective(np.broadcast_to(grid, (problems, *grid.shape)).copy())
    choice = np.argmax(values, axis=1)
    point, value = grid[choice].copy(), values[np.arange(problems), choice].copy()
    coarse, coarse_values = point.copy(), value.copy()
    step = np.tile(np.asarray(steps, dtype=np.float64), (problems, 1))
    offsets = np.array(
        [o for o in itertools.product((-1.0, 0.0, 1.0), repeat=grid.shape[1]) if any(o)]
    )
    for _ in range(rounds):
        candidates = np.clip(point[:, None, :] + offsets[None] * step[:, None, :], low, high)
        found = objective(candidates)
        best = np.argmax(found, axis=1)
        better = found[np.arange(problems), best] > value
        point[better] = candidates[better, best[better]]
        value[better] = found[better, best[better]]
        step[~better] *= 0.5
    return Refinement(coarse, coarse_values, point, value, len(grid) + rounds * len(offsets))


@dataclass(frozen=True)
class GaitSearchSettings:
    """What :func:`search_gait` searches, and on which training episodes.

    Attributes:
        targets: training target speeds [BL/s], one table row each (not the grid's).
        amplitudes, frequencies, gains: the coarse grid's values of A [-], w [rad/s] and
            K [1/rad].
        lower, upper: bounds of (A, w, K) in the compass search.
        steps: first compass steps of (A, w, K).
        rounds: compass-search rounds.
        episodes: the training episodes of every candidate, (seed, heading step [rad])
            pairs: the seed draws the start as the grid's do (:func:`initial_state` with
            ``initial_spread``), a non-zero heading step turns theta_t at ``step_time``.
            The seeds and steps are not the evaluation grid's.
        episode_seconds, step_time: episode length and heading-step time [s].
        initial_spread: half-widths of the drawn starts (u, omega, theta).
        batch_size: episodes per batch (one vector environment).
    """

    targets: tuple[float, ...] = (0.6, 0.9, 1.2, 1.5, 1.8, 2.1, 2.4)
    amplitudes: tuple[float, ...] = (0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0)
    frequencies: tuple[float, ...] = (1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0)
    gains: tuple[float, ...] = (0.0, 0.5, 1.0, 2.0, 4.0)
    lower: tuple[float, float, float] = (0.0, 0.2, 0.0)
    upper: tuple[float, float, float] = (10.0, 12.0, 10.0)
    steps: tuple[float, float, float] = (0.5, 0.5, 0.5)
    rounds: int = 8
    episodes: tuple[tuple[int, float], ...] = (
        (101, 0.0),
        (102, 0.0),
        (103, 0.0),
        (104, 0.0),
        (101, math.pi / 3),
        (102, -math.pi / 3),
    )
    episode_seconds: float = 100.0
    step_time: float = 50.0
    initial_spread: tuple[float, float, float] = (0.2, 0.2, 0.2)
    batch_size: int = 2048

    def __post_init__(self) -> None:
        targets = tuple(checks.finite("targets", v) for v in self.targets)
        if not targets or any(not 0.0 < v <= TARGET_SPEED_MAX for v in targets):
            raise ParameterError(
                f"gait search targets must be one or more speeds in (0, {TARGET_SPEED_MAX}] "
                f"BL/s, got {list(targets)}"
            )
        if any(b <= a for a, b in itertools.pairwise(sorted(targets))):
            raise ParameterError(f"gait search targets must not repeat, got {list(targets)}")
        object.__setattr__(self, "targets", tuple(sorted(targets)))
        for name in ("amplitudes", "frequencies", "gains"):
            values = tuple(checks.finite(name, v) for v in getattr(self, name))
            if not values:
                raise ParameterError(f"the gait search's {name} need at least one value")
            object.__setattr__(self, name, values)
        if min(self.amplitudes) < 0.0 or min(self.frequencies) <= 0.0:
            raise ParameterError("the gait search's amplitudes must be >= 0, frequencies > 0")
        for name in ("lower", "upper", "steps"):
            values = tuple(checks.finite(name, v) for v in getattr(self, name))
            if len(values) != 3:
                raise ParameterError(f"{name} must hold (A, w, K), got {list(values)}")
            object.__setattr__(self, name, values)
        if (
            self.lower[0] < 0.0
            or self.lower[1] <= 0.0
            or any(lo > hi for lo, hi in zip(self.lower, self.upper, strict=True))
        ):
            raise ParameterError(
                f"the search bounds need 0 <= A, 0 < w and lower <= upper, got lower "
                f"{list(self.lower)}, upper {list(self.upper)}"
            )
        if min(self.steps) <= 0.0:
            raise ParameterError(f"the compass steps must be > 0, got {list(self.steps)}")
        if isinstance(self.rounds, bool) or not isinstance(self.rounds, int) or self.rounds < 0:
            raise ParameterError(f"rounds must be a whole number >= 0, got {self.rounds!r}")
        if not self.episodes:
            raise ParameterError("the gait search needs at least one training episode")
        for episode in self.episodes:
            seed, step = episode
            if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
                raise ParameterError(f"a training episode's seed must be >= 0, got {seed!r}")
            if not abs(checks.finite("a training heading step", step)) < math.pi:
                raise ParameterError(f"a training heading step must lie in (-pi, pi), got {step}")
        checks.positive("episode_seconds", self.episode_seconds)
        if not 0.0 < self.step_time < self.episode_seconds:
            raise ParameterError(
                f"step_time must lie in (0, {self.episode_seconds}) s, got {self.step_time!r}"
            )
        checks.positive_int("batch_size", self.batch_size)

    def describe(self) -> dict[str, Any]:
        """JSON-ready settings."""
        entry = dataclasses.asdict(self)
        entry["episodes"] = [list(e) for e in self.episodes]
        return {key: list(v) if isinstance(v, tuple) else v for key, v in entry.items()}


@dataclass(frozen=True)
class GaitSearchResult:
    """The tuned gait and what finding it cost.

    Attributes:
        gait: the tuned gait (one table row per training target).
        refinement: the search's points and objective values (mean reward per step).
        midpoints: per interval between rows, its midpoint's u_t, the mean reward per step
            there (training episodes) of linear interpolation and of the lower and upper
            rows, and the mode this chose for the interval.
        episodes: training episodes run (each ``episode_seconds`` long).
        wall_seconds: wall time of the search.
        settings: what was searched.
        environment: the surrogate it was searched on (JSON-ready).
    """

    gait: TunedGait
    refinement: Refinement
    midpoints: tuple[dict[str, Any], ...]
    episodes: int
    wall_seconds: float
    settings: GaitSearchSettings
    environment: dict[str, Any]

    def describe(self) -> dict[str, Any]:
        """JSON-ready: settings, environment, cost and each target's coarse and final
        (A, w, K) and mean reward per step (what :func:`save_gait` stores as ``search``)."""
        rows = []
        for index, target in enumerate(self.settings.targets):
            coarse = self.refinement.coarse[index]
            best = self.refinement.best[index]
            rows.append(
                {
                    "u_target": target,
                    "coarse": dict(zip(PARAMETERS, coarse.tolist(), strict=True)),
                    "coarse_reward_per_step": float(self.refinement.coarse_values[index]),
                    "tuned": dict(zip(PARAMETERS, best.tolist(), strict=True)),
                    "reward_per_step": float(self.refinement.values[index]),
                }
            )
        return {
            "settings": self.settings.describe(),
            "environment": self.environment,
            "objective": "mean reward per step of eq. (13), paper weights, over the episodes",
            "episodes": self.episodes,
            "points_per_target": self.refinement.points,
            "wall_seconds": self.wall_seconds,
            "targets": rows,
            "midpoints": list(self.midpoints),
        }


def search_gait(
    spec: EnvironmentSpec,
    settings: GaitSearchSettings | None = None,
    executor: Executor | None = None,
    name: str = "tuned-gait",
) -> GaitSearchResult:
    """Tune (A, w, K) at each training target on ``spec`` (a surrogate): the tuned gait.

    ``spec`` gives the body, dt and tau_m; ``settings`` the targets, grids and training
    episodes. Batches of episodes go to ``executor`` (in-process when omitted); the result
    does not depend on it.
    """
    settings = GaitSearchSettings() if settings is None else settings
    prepared = grid_environment(spec, SineGaits.observation_fields, settings.episode_seconds)
    targets = np.array(settings.targets)
    counter = {"episodes": 0}

    def objective_at(speeds: np.ndarray, points: np.ndarray) -> np.ndarray:
        counter["episodes"] += points.shape[0] * points.shape[1] * len(settings.episodes)
        return _mean_rewards(prepared, settings, speeds, points, executor)

    def objective(points: np.ndarray) -> np.ndarray:
        return objective_at(targets, points)

    started = time.perf_counter()
    refinement = coarse_then_refine(
        objective,
        len(targets),
        (settings.amplitudes, settings.frequencies, settings.gains),
        settings.lower,
        settings.upper,
        settings.steps,
        settings.rounds,
    )
    best = refinement.best
    rows = GaitTable(
        tuple(settings.targets),
        tuple(best[:, 0].tolist()),
        tuple(best[:, 1].tolist()),
        tuple(best[:, 2].tolist()),
    )
    midpoints = _midpoint_checks(rows, objective_at)
    table = dataclasses.replace(rows, between=tuple(m["mode"] for m in midpoints))
    wall = time.perf_counter() - started
    return GaitSearchResult(
        TunedGait(table, name),
        refinement,
        tuple(midpoints),
        counter["episodes"],
        wall,
        settings,
        describe_environment(prepared),
    )


def _midpoint_checks(
    table: GaitTable, objective: Callable[[np.ndarray, np.ndarray], np.ndarray]
) -> list[dict[str, Any]]:
    """Choose each interval's mode at its midpoint: linear if it scores at least the mean
    of the lower and upper rows there (what "nearest" runs on either half)."""
    rows = np.array(table.u_target)
    if rows.size < 2:
        return []
    middle = 0.5 * (rows[1:] + rows[:-1])
    columns = np.array([getattr(table, name) for name in PARAMETERS]).T  # (R, 3)
    linear = np.stack(table.parameters(middle), axis=1)
    points = np.stack([linear, columns[:-1], columns[1:]], axis=1)  # (R - 1, 3, 3)
    values = objective(middle, points)
    found = []
    for index, u in enumerate(middle):
        at_linear, at_lower, at_upper = (float(v) for v in values[index])
        mode = "linear" if at_linear >= 0.5 * (at_lower + at_upper) else "nearest"
        found.append(
            {
                "u_target": float(u),
                "linear": at_linear,
                "lower_row": at_lower,
                "upper_row": at_upper,
                "mode": mode,
            }
        )
    return found


def _mean_rewards(
    spec: EnvironmentSpec,
    settings: GaitSearchSettings,
    targets: np.ndarray,
    points: np.ndarray,
    executor: Executor | None,
) -> np.ndarray:
    """(P, N) mean reward per step of the (P, N, 3) gaits over the training episodes."""
    problems, count, _ = points.shape
    training = settings.episodes
    starts = [initial_state(seed, settings.initial_spread) for seed, _ in training]
    episodes = [
        GridEpisode(GridCase(float(targets[p]), step), seed, start)
        for p in range(problems)
        for _ in range(count)
        for (seed, step), start in zip(training, starts, strict=True)
    ]
    gaits = np.repeat(points.reshape(-1, 3), len(training), axis=0)
    size = settings.batch_size
    jobs = [
        BatchJob(
            SineGaits(*gaits[i : i + size].T),
            spec,
            tuple(episodes[i : i + size]),
            settings.step_time,
        )
        for i in range(0, len(episodes), size)
    ]
    records = run_batches(jobs, executor)
    rewards = np.concatenate(
        [_reward_per_step(r, j.episodes) for r, j in zip(records, jobs, strict=True)]
    )
    means: np.ndarray = rewards.reshape(problems, count, len(training)).mean(axis=2)
    return means


def _reward_per_step(record: BatchRecord, episodes: Sequence[GridEpisode]) -> np.ndarray:
    u_target = np.array([e.case.u_target for e in episodes])[:, None]
    reward = tracking_reward(record.u[:, 1:], u_target, record.theta_error[:, 1:], PAPER_REWARD)
    means: np.ndarray = reward.mean(axis=1)
    return means


def write_search(result: GaitSearchResult, out: str | os.PathLike[str]) -> Path:
    """Write ``gait.json`` (the gait with its search) into ``out``; return its path."""
    directory = Path(out)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "gait.json"
    save_gait(path, result.gait, result.describe())
    return path
