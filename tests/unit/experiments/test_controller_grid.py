"""The evaluation grid: closed-form metrics of scripted controllers, determinism, the Policy
adapter, win tables, checkpoint selection and refused input."""

from __future__ import annotations

import json
import math
import pickle
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from kutta.agents.checkpoint import Checkpoint, save_checkpoint
from kutta.agents.networks import Actor
from kutta.agents.policy_record import PolicyRecord
from kutta.envs.spec import EnvironmentSpec
from kutta.errors import ParameterError
from kutta.experiments.controller_grid import (
    ALL_CASES,
    DEFAULT_GRID,
    PAPER_REWARD,
    ActionController,
    EvaluationGrid,
    PolicyController,
    SpeedLoopController,
    check_policy_fits,
    evaluate_grid,
    format_win_table,
    initial_state,
    select_best,
    settling_time,
    travels,
    win_table,
    write_grid_results,
)
from kutta.parallel.executors import InProcessExecutor
from kutta.policy import Policy

SHIPPED = Path(__file__).resolve().parents[3] / "policies" / "quick-low-speed"
#: An exported policy's torque goes through tau_m tanh(a / tau_m) clipped, a checkpoint's
#: through the same: rewards per step agree to rounding.
TORQUE_ROUNDING = 1e-9
#: Exact arithmetic on the recorded arrays: sums of 1000 equal terms round to this.
CLOSED_FORM = 1e-12
#: A grid from rest with one constant-heading case and one heading step, 30 s episodes.
AT_REST = EvaluationGrid(
    speeds=(1.0,),
    heading_speed=1.5,
    heading_steps=(math.pi / 4,),
    seeds=(0,),
    episode_seconds=30.0,
    transient=10.0,
    step_time=10.0,
    settling_seconds=5.0,
    smoothing_seconds=4.0,
    initial_spread=(0.0, 0.0, 0.0),
)
#: A short grid with the default's starts, for the slower comparisons.
SHORT = EvaluationGrid(
    speeds=(0.5, 1.5),
    heading_steps=(math.pi / 2,),
    seeds=(0, 1),
    episode_seconds=30.0,
    transient=10.0,
    step_time=10.0,
    settling_seconds=5.0,
    smoothing_seconds=4.0,
)


class Constant:
    """Torque ``value`` whatever it observes; reads u only."""

    observation_fields = ("u",)

    def __init__(self, value: float, name: str = "constant") -> None:
        self.value = value
        self.name = name
        self.resets: list[int] = []

    def reset(self, batch: int) -> None:
        self.resets.append(batch)

    def torque(self, observations: np.ndarray, time: float) -> np.ndarray:
        return np.full(len(observations), self.value)


class Square(Constant):
    """+-``value`` alternating every second (bounded yaw, whatever the value)."""

    def torque(self, observations: np.ndarray, time: float) -> np.ndarray:
        sign = 1.0 if math.floor(time + 1e-9) % 2 == 0 else -1.0
        return np.full(len(observations), sign * self.value)


@pytest.fixture(scope="module")
def sleigh() -> EnvironmentSpec:
    return EnvironmentSpec.sleigh("low-speed")


@pytest.fixture(scope="module")
def shipped() -> PolicyController:
    return PolicyController(Policy.load(SHIPPED), "shipped")


def test_zero_torque_from_rest_scores_eq_13_at_rest(sleigh: EnvironmentSpec) -> None:
    result = evaluate_grid(Constant(0.0, "zero"), sleigh, AT_REST)
    constant, step = result.episodes
    w = PAPER_REWARD
    # At rest u = 0, theta_e = 0: r = -(w_us u_t^2 + w_ua u_t) every step.
    at_rest = -(w.speed_squared * 1.0**2 + w.speed_absolute * 1.0)
    assert constant.reward_per_step == pytest.approx(at_rest, abs=CLOSED_FORM)
    assert constant.steady_speed == 0.0
    assert constant.relative_speed_error == -1.0
    assert constant.heading_error == 0.0
    assert constant.settling_time is None
    # The step: theta_e = pi/4 from step 100 (t = 10 s) on, for 200 of the 300 steps.
    s, u_t = math.pi / 4, 1.5
    speed = -(w.speed_squared * u_t**2 + w.speed_absolute * u_t)
    heading = -(w.heading_squared * s**2 + w.heading_absolute * s)
    assert step.reward_per_step == pytest.approx(speed + heading * 200 / 300, abs=CLOSED_FORM)
    # Samples from t = 10 s: the one at 10 s still measured against theta_t = 0.
    assert step.heading_error == pytest.approx(s * 200 / 201, abs=CLOSED_FORM)
    assert step.heading_error_after_settling == pytest.approx(s, abs=CLOSED_FORM)
    assert step.bias_before_step == 0.0
    # Never back within the band: censored at the last centre with a full window (18 s).
    assert step.settled is False
    assert step.settling_time == pytest.approx(18.0, abs=CLOSED_FORM)
    assert step.mean_abs_torque == 0.0
    assert step.clipped_share == 0.0


def test_a_held_initial_heading_is_the_heading_error(sleigh: EnvironmentSpec) -> None:
    """Zero torque from theta_0 at rest: theta stays, theta_e = -theta_0 throughout."""
    grid = EvaluationGrid(
        speeds=(1.0,),
        heading_steps=(),
        seeds=(3, 4),
        episode_seconds=5.0,
        transient=1.0,
        initial_spread=(0.0, 0.0, 0.3),
    )
    result = evaluate_grid(Constant(0.0), sleigh, grid)
    for metrics in result.episodes:
        theta = initial_state(metrics.seed, grid.initial_spread)[4]
        assert metrics.heading_error == pytest.approx(abs(theta), abs=CLOSED_FORM)
    thetas = [initial_state(seed, grid.initial_spread)[4] for seed in grid.seeds]
    assert thetas[0] != thetas[1]  # the seeds draw different starts
    assert all(abs(t) <= 0.3 for t in thetas)


def test_torques_beyond_tau_m_are_clipped_and_counted(sleigh: EnvironmentSpec) -> None:
    limit = sleigh.torque_limit
    over = evaluate_grid(Square(2.5 * limit), sleigh, AT_REST)
    within = evaluate_grid(Square(0.5 * limit), sleigh, AT_REST)
    for metrics in over.episodes:
        assert metrics.clipped_share == 1.0
        assert metrics.mean_abs_torque == pytest.approx(limit, abs=CLOSED_FORM)
    for metrics in within.episodes:
        assert metrics.clipped_share == 0.0
        assert metrics.mean_abs_torque == pytest.approx(0.5 * limit, abs=CLOSED_FORM)


def test_the_controller_is_reset_once_per_batch(sleigh: EnvironmentSpec) -> None:
    controller = Constant(0.0)
    evaluate_grid(controller, sleigh, SHORT)
    assert controller.resets == [len(SHORT.episodes())]
    evaluate_grid(controller, sleigh, SHORT, batch_size=2)
    assert controller.resets[1:] == [2, 2, 2]


def test_same_controller_and_seeds_give_identical_numbers(
    sleigh: EnvironmentSpec, shipped: PolicyController
) -> None:
    first = evaluate_grid(shipped, sleigh, SHORT)
    again = evaluate_grid(shipped, sleigh, SHORT)
    one_by_one = evaluate_grid(shipped, sleigh, SHORT, batch_size=1)
    assert first.to_rows() == again.to_rows()
    assert first.episode_rows() == one_by_one.episode_rows()
    other_seeds = evaluate_grid(
        shipped, sleigh, EvaluationGrid(**{**SHORT.describe(), "seeds": [5, 6]})
    )
    assert other_seeds.to_rows()[0]["reward_per_step"] != first.to_rows()[0]["reward_per_step"]


def test_the_policy_adapter_is_policy_torque(shipped: PolicyController) -> None:
    policy = shipped.policy
    assert shipped.observation_fields == tuple(policy.observation_fields)
    rows = np.random.default_rng(0).uniform(-1.0, 1.0, (7, len(policy.observation_fields)))
    expected = policy.torque(rows)[:, 0]
    np.testing.assert_array_equal(shipped.torque(rows, 12.3), expected)
    rebuilt = pickle.loads(pickle.dumps(shipped))
    assert rebuilt.name == "shipped"
    np.testing.assert_array_equal(rebuilt.torque(rows, 0.0), expected)


def test_a_controller_that_does_not_pickle_runs_in_this_process(
    sleigh: EnvironmentSpec, shipped: PolicyController
) -> None:
    class Counting(InProcessExecutor):
        calls = 0

        def map_scheduled(self, function: Any, items: Any, *args: Any, **kwargs: Any) -> Any:
            Counting.calls += 1
            return super().map_scheduled(function, items, *args, **kwargs)

    exported = PolicyController(
        Policy(shipped.policy.torque, PolicyRecord(), "exported.onnx"), "exported"
    )
    assert travels(shipped)
    assert not travels(exported)
    with pytest.raises(ParameterError, match="runs in this process only"):
        pickle.dumps(exported)
    first = evaluate_grid(exported, sleigh, SHORT, Counting(), batch_size=3)
    assert Counting.calls == 0
    evaluate_grid(shipped, sleigh, SHORT, Counting(), batch_size=3)
    assert Counting.calls == 1
    expected = evaluate_grid(shipped, sleigh, SHORT).to_rows()
    assert [r["reward_per_step"] for r in first.to_rows()] == pytest.approx(
        [r["reward_per_step"] for r in expected], abs=TORQUE_ROUNDING
    )


def test_an_action_controller_scales_actions_to_torques() -> None:
    controller = ActionController("half", lambda obs: np.full((len(obs), 1), 0.5))
    np.testing.assert_array_equal(controller.torque(np.zeros((3, 4)), 0.0), [2.0, 2.0, 2.0])


def test_settling_time_of_a_moving_mean() -> None:
    # A step response decaying from 1 rad by 0.5 per sample, then held at 0.
    decay = np.array([1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125] + [0.0] * 10)
    time, settled = settling_time(decay, 0.1, 1, 0.1)
    assert settled
    assert time == pytest.approx(0.5)  # 0.0625 is the first sample <= 0.1
    # The same, settling to a bias of 0.2 rad.
    time, settled = settling_time(decay + 0.2, 0.1, 1, 0.1, level=0.2)
    assert settled
    assert time == pytest.approx(0.5)
    # A body turning circles: unwrapped, its heading error never settles.
    spin = np.angle(np.exp(1j * 0.3 * np.arange(200)))
    assert settling_time(spin, 0.1, 21, 0.1) == (pytest.approx(19.0), False)
    # An oscillation of amplitude 0.5 about 0 averages out over whole periods.
    swing = 0.5 * np.sin(2 * np.pi * np.arange(200) / 20)
    assert settling_time(swing, 0.1, 20, 0.1)[1]


def test_win_table_names_winners_and_ties(sleigh: EnvironmentSpec) -> None:
    grid = AT_REST
    zero = evaluate_grid(Constant(0.0, "zero"), sleigh, grid)
    same = evaluate_grid(Constant(0.0, "also-zero"), sleigh, grid)
    swim = evaluate_grid(Square(3.0, "swim"), sleigh, grid)
    wins = win_table([zero, same, swim])
    assert [w.case for w in wins] == [c.name for c in grid.cases] + [ALL_CASES]
    for win in wins:
        assert set(win.rewards) == {"zero", "also-zero", "swim"}
        best = max(win.rewards.values())
        assert all(win.rewards[name] == best for name in win.winners)
        assert ("zero" in win.winners) == ("also-zero" in win.winners)
        assert win.tie == ("zero" in win.winners)
        losers = [v for n, v in win.rewards.items() if n not in win.winners]
        assert win.margin == pytest.approx(best - max(losers))
    table = format_win_table(wins)
    assert table.splitlines()[0] == "| case | zero | also-zero | swim | winner |"
    lenient = win_table([zero, swim], tolerance=1e3)
    assert all(w.winners == ("zero", "swim") and w.margin is None for w in lenient)
    with pytest.raises(ParameterError, match="names must differ"):
        win_table([zero, zero])
    other = evaluate_grid(Constant(0.0, "elsewhere"), sleigh, SHORT)
    with pytest.raises(ParameterError, match="not comparable"):
        win_table([zero, other])


def test_results_are_written_as_csv_and_strict_json(
    sleigh: EnvironmentSpec, tmp_path: Path
) -> None:
    zero = evaluate_grid(Constant(0.0, "zero"), sleigh, AT_REST)
    half = evaluate_grid(Square(2.0, "half"), sleigh, AT_REST)
    write_grid_results([zero, half], tmp_path / "out")
    rows = (tmp_path / "out" / "grid.csv").read_text().splitlines()
    assert rows[0].startswith("controller,case,u_target")
    assert len(rows) == 1 + 2 * (len(AT_REST.cases) + 1)
    summary = json.loads((tmp_path / "out" / "grid.json").read_text())
    assert [c["controller"] for c in summary["controllers"]] == ["zero", "half"]
    assert summary["controllers"][0]["rows"] == json.loads(json.dumps(zero.to_rows()))
    assert (tmp_path / "out" / "wins.md").read_text().startswith("| case | zero | half |")
    assert len((tmp_path / "out" / "episodes.csv").read_text().splitlines()) == 1 + 2 * 2


def test_the_grid_summary_keeps_each_case_and_the_report_tabulates_the_targets(
    sleigh: EnvironmentSpec, tmp_path: Path
) -> None:
    from kutta.experiments.grid_runs import run_grid_eval
    from kutta.experiments.report import _target_rows

    controllers = [Constant(0.0, "zero"), Square(2.0, "half")]
    summary = run_grid_eval(controllers, sleigh, AT_REST, tmp_path / "out")
    half = evaluate_grid(Square(2.0, "half"), sleigh, AT_REST)
    for row in half.to_rows()[:-1]:
        kept = summary["cases"]["half"][row["case"]]
        assert kept == {k: row[k] for k in kept}
    assert set(summary["cases"]["zero"]) == {case.name for case in AT_REST.cases}
    json.dumps(summary, allow_nan=False)  # JSON-ready
    table = _target_rows(summary)
    # one column, the constant-heading target; the heading step is not a target column
    assert table[3] == "| controller | u_t = 1 |"
    row = summary["cases"]["zero"]["u1"]
    error = 100 * row["relative_speed_error"]
    assert table[5] == f"| zero | {error:+.1f} % / {row['heading_error']:.3g} |"
    assert len(table) == 7
    assert _target_rows({"controllers": {}}) == []  # an older summary, without cases


def test_select_best_picks_the_highest_mean_reward(sleigh: EnvironmentSpec, tmp_path: Path) -> None:
    zero_actor = {k: np.zeros_like(v) for k, v in Actor().numpy_state().items()}
    save_checkpoint(tmp_path / "zero", Checkpoint({"actor": zero_actor}, {}))
    shutil.copytree(SHIPPED, tmp_path / "trained")
    shutil.copytree(SHIPPED, tmp_path / "trained-copy")
    candidates = [tmp_path / "zero", tmp_path / "trained", tmp_path / "trained-copy"]
    selection = select_best(candidates, sleigh)
    assert selection.best == tmp_path / "trained"  # ties go to the first
    scores = dict(selection.scores)
    assert scores[tmp_path / "trained"] == scores[tmp_path / "trained-copy"]
    assert scores[tmp_path / "trained"] > scores[tmp_path / "zero"]
    assert [r.controller for r in selection.results] == [str(c) for c in candidates]
    with pytest.raises(ParameterError, match="at least one"):
        select_best([], sleigh)
    with pytest.raises(ParameterError, match="not a checkpoint folder"):
        select_best([tmp_path / "missing"], sleigh)
    with pytest.raises(ParameterError, match=r"dt = 0\.05"):
        select_best([tmp_path / "trained"], EnvironmentSpec.sleigh("low-speed", dt=0.05))


def test_bad_grids_and_controllers_are_refused(sleigh: EnvironmentSpec) -> None:
    for bad, message in (
        ({"speeds": (-1.0,)}, "speeds must lie in"),
        ({"speeds": (1.0, 1.0)}, "must not repeat"),
        ({"heading_steps": (math.pi,)}, "heading_steps must be non-zero"),
        ({"heading_steps": (0.0,)}, "heading_steps must be non-zero"),
        ({"seeds": ()}, "seeds must be distinct"),
        ({"seeds": (1, -1)}, "seeds must be whole numbers"),
        ({"transient": 100.0}, "transient must be <"),
        ({"step_time": 90.0}, "step_time \\+ max"),
        ({"settling_seconds": 60.0, "step_time": 30.0}, "settling_seconds"),
        ({"initial_spread": (0.1, -0.1, 0.0)}, "initial_spread must be >= 0"),
        ({"settling_band": 0.0}, "settling_band must be > 0"),
    ):
        with pytest.raises(ParameterError, match=message):
            EvaluationGrid(**bad)  # type: ignore[arg-type]

    class Wrong(Constant):
        def torque(self, observations: np.ndarray, time: float) -> np.ndarray:
            return np.array([math.nan] * len(observations) if time > 0.5 else [1.0])

    with pytest.raises(ParameterError, match="returned 1 torque"):
        evaluate_grid(Wrong(0.0, "wrong"), sleigh, SHORT)
    with pytest.raises(ParameterError, match=r"non-finite torque at t = 0\.6 s"):
        evaluate_grid(Wrong(0.0, "wrong"), sleigh, SHORT, batch_size=1)
    policy = Policy.load(SHIPPED)
    with pytest.raises(ParameterError, match="tau_m"):
        check_policy_fits(policy, EnvironmentSpec.sleigh("low-speed", torque_limit=2.0))
    assert DEFAULT_GRID.cases[0].name == "u0.5"
    assert DEFAULT_GRID.cases[-1].name == "u1.5 step-90deg"
    assert len(DEFAULT_GRID.episodes()) == 27


#: Constant heading from rest for long enough that the speed loop settles: 150 s, the last 75.
STEADY = EvaluationGrid(
    speeds=(0.5, 1.0),
    heading_steps=(),
    seeds=(0,),
    episode_seconds=150.0,
    transient=75.0,
    step_time=75.0,
    settling_seconds=5.0,
    smoothing_seconds=4.0,
    initial_spread=(0.0, 0.0, 0.0),
)


def test_the_speed_loop_brings_a_slow_policy_to_its_target_speed(
    sleigh: EnvironmentSpec, shipped: PolicyController
) -> None:
    # The shipped quick policy swims about 40 % slow (measured -0.398 at 0.5, -0.417 at 1.0).
    alone = evaluate_grid(shipped, sleigh, STEADY)
    assert all(e.relative_speed_error < -0.3 for e in alone.episodes)
    # Inside the loop (k = 0.1 / s) it is asked for more and swims on target (measured
    # -0.3 % and -0.2 %), at the cost of more heading swing.
    looped = SpeedLoopController(shipped, 0.1, sleigh.dt)
    closed = evaluate_grid(looped, sleigh, STEADY)
    assert all(abs(e.relative_speed_error) < 0.02 for e in closed.episodes)
    assert looped.name == "shipped + speed loop 0.1/s"
    assert np.all(looped.boost > 0.0)
    assert np.all(looped.boost <= np.array(STEADY.speeds) + 1e-6)
    assert pickle.loads(pickle.dumps(looped)).gain == 0.1  # it travels to pool workers


def test_a_speed_loop_needs_u_and_u_t_and_a_positive_gain(shipped: PolicyController) -> None:
    with pytest.raises(ParameterError, match="reads u and u_t; it reads u"):
        SpeedLoopController(Constant(1.0), 0.1, 0.1)
    with pytest.raises(ParameterError, match="speed_gain must be > 0"):
        SpeedLoopController(shipped, 0.0, 0.1)
