"""The free swimmer: API, determinism, robustness under jumping torques, clear failures."""

from __future__ import annotations

import copy
import math
from dataclasses import replace

import numpy as np
import pytest

from kutta.errors import ParameterError, SimulationError
from kutta.panel import geometry
from kutta.panel.flow import FlowState
from kutta.panel.forcing import simulate_forced
from kutta.panel.swimmer import Swimmer, SwimmerParams, default_geometry

#: Kelvin's theorem: bound + wake circulation stays 0, to round-off.
ROUND_OFF = 1e-12


def exploration_torques(seed: int, steps: int) -> np.ndarray:
    """RL exploration: epsilon-greedy draws of sd 3 through 4 tanh(a / 4), noise of 0.2."""
    rng = np.random.default_rng(seed)
    raw = np.where(
        rng.random(steps) < 0.2, rng.normal(0.0, 3.0, steps), 2.0 * np.sin(0.1 * np.arange(steps))
    )
    return np.asarray(np.clip(4.0 * np.tanh(raw / 4.0) + rng.normal(0.0, 0.2, steps), -4, 4))


def test_swimmer_api_shapes_and_reset() -> None:
    swimmer = Swimmer(geometry=geometry.naca_symmetric(0.18, 60))
    assert swimmer.time == 0.0
    assert swimmer.u == 0.0
    for k in range(5):
        swimmer.step(math.sin(0.1 * k))
    assert swimmer.time == pytest.approx(0.5)
    assert swimmer.wake_positions.shape == (5, 2)
    assert swimmer.wake_circulations.shape == (5,)
    assert swimmer.force_body.shape == (2,)
    assert swimmer.outline_world().shape == (61, 2)
    assert abs(swimmer.bound_circulation + swimmer.wake_circulations.sum()) < ROUND_OFF
    swimmer.reset(np.array([0.5, 0.1, 2.0, -1.0, 0.3]))
    assert swimmer.wake_positions.shape == (0, 2)
    assert (swimmer.u, swimmer.omega, swimmer.x, swimmer.y, swimmer.theta) == (
        0.5,
        0.1,
        2.0,
        -1.0,
        0.3,
    )


def test_positive_torque_turns_the_swimmer_counter_clockwise() -> None:
    swimmer = Swimmer(geometry=geometry.naca_symmetric(0.18, 60))
    for _ in range(5):
        swimmer.step(1.0)
    assert swimmer.omega > 0.0
    assert swimmer.theta > 0.0


def test_forced_run_is_deterministic_and_swims_forward() -> None:
    contour = geometry.naca_symmetric(0.18, 60)
    first = simulate_forced(None, 1.0, 8.0, geometry=contour, snapshot_every=40)
    second = simulate_forced(None, 1.0, 8.0, geometry=contour)
    np.testing.assert_array_equal(first.u, second.u)
    assert first.t.shape == (81,)
    assert first.tau.shape == (80,)
    assert first.force.shape == (80, 2)
    assert first.snapshot_sizes.tolist() == [40, 80]
    # a flapping foil picks up forward speed
    assert np.mean(first.u[40:]) > 0.05


@pytest.mark.parametrize("seed", [0, 1])
def test_jumping_exploration_torques_stay_finite(seed: int) -> None:
    swimmer = Swimmer(geometry=geometry.naca_symmetric(0.18, 60))
    for torque in exploration_torques(seed, 60):
        swimmer.step(float(torque))
    state = [swimmer.u, swimmer.v, swimmer.omega, swimmer.x, swimmer.y, swimmer.theta]
    assert np.all(np.isfinite(state))
    assert np.all(np.isfinite(swimmer.wake_positions))


def test_unconverged_added_mass_iteration_names_the_step_and_residual() -> None:
    params = SwimmerParams(max_iterations=1)
    swimmer = Swimmer(params, geometry.naca_symmetric(0.18, 60))
    with pytest.raises(SimulationError, match=r"step 1: .*residual"):
        swimmer.step(1.0)


def test_non_finite_torque_is_refused() -> None:
    swimmer = Swimmer(geometry=geometry.naca_symmetric(0.18, 60))
    with pytest.raises(ParameterError, match="torque"):
        swimmer.step(math.nan)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("mass", 0.0),
        ("inertia", -1.0),
        ("damping_u", -0.1),
        ("max_iterations", 0),
        ("kutta", "none"),
        ("potential", "cubic"),
    ],
)
def test_invalid_swimmer_params_are_refused(field: str, value: object) -> None:
    with pytest.raises(ParameterError, match=field):
        SwimmerParams(**{field: value})  # type: ignore[arg-type]


def test_the_potential_shape_reaches_the_solver_and_cannot_change_in_place() -> None:
    swimmer = Swimmer(SwimmerParams(potential="quadratic"), default_geometry(panels=40))
    assert swimmer.body.options.potential == "quadratic"
    with pytest.raises(ParameterError, match="potential"):
        swimmer.set_params(SwimmerParams(potential="constant"))


def test_geometry_without_a_trailing_edge_is_refused() -> None:
    with pytest.raises(ParameterError, match="trailing edge"):
        Swimmer(geometry=geometry.ellipse())


def _same_state(first: dict[str, object], second: dict[str, object]) -> None:
    """Assert two Swimmer.state() snapshots are equal bit for bit."""
    assert first.keys() == second.keys()
    for key in first:
        a, b = first[key], second[key]
        if key == "flow":
            assert isinstance(a, FlowState)
            assert isinstance(b, FlowState)
            for name in FlowState.__dataclass_fields__:
                x, y = getattr(a, name), getattr(b, name)
                assert (x is None) == (y is None), name
                if x is not None:
                    np.testing.assert_array_equal(x, y, err_msg=name)
        else:
            assert (a is None) == (b is None), key
            if a is not None:
                np.testing.assert_array_equal(np.asarray(a), np.asarray(b), err_msg=key)


def _forced(steps: int) -> Swimmer:
    swimmer = Swimmer(geometry=geometry.naca_symmetric(0.18, 60))
    for k in range(steps):
        swimmer.step(math.sin(0.1 * k))
    return swimmer


def test_a_failed_step_changes_nothing() -> None:
    """A real non-convergence (an iteration limit of 1) leaves every piece of state as it was."""
    swimmer = _forced(25)
    before = swimmer.state()
    swimmer.params = replace(swimmer.params, max_iterations=1)
    with pytest.raises(SimulationError, match="did not converge in 1 iterations"):
        swimmer._attempt(1.0, 0.1)
    _same_state(before, swimmer.state())


def _iterations(swimmer: Swimmer, torque: float, sizes: tuple[float, ...]) -> list[int]:
    """Newton iterations of each of the solver steps ``sizes`` taken on a copy."""
    probe = copy.deepcopy(swimmer)
    counts = []
    for h in sizes:
        start = probe.iterations
        probe.solver_step(torque, h, 0)
        counts.append(probe.iterations - start)
    return counts


def test_a_retried_step_equals_two_half_steps_taken_on_purpose() -> None:
    """Find a step whose full size needs more Newton iterations than either half; limit the
    iterations so that only the full step fails: the retried run is bit-identical to one
    that took the two half steps on purpose."""
    swimmer = _forced(5)
    for k in range(5, 60):
        torque = math.sin(0.1 * k)
        full = _iterations(swimmer, torque, (0.1,))[0]
        halves = _iterations(swimmer, torque, (0.05, 0.05))
        if max(halves) < full:
            break
        swimmer.step(torque)
    else:
        pytest.fail("no step needed more iterations at full size than at half size")
    on_purpose = copy.deepcopy(swimmer)
    limited = replace(swimmer.params, max_iterations=full - 1)
    swimmer.params = on_purpose.params = limited
    swimmer.step(torque)
    assert swimmer.retries == 1
    for _ in range(2):
        on_purpose.solver_step(torque, 0.05, 0)
    _same_state(swimmer.state(), on_purpose.state())
    assert swimmer.time == pytest.approx(0.1 * (k + 1))


def test_a_step_that_fails_at_every_size_raises() -> None:
    swimmer = _forced(10)
    swimmer.params = replace(swimmer.params, max_iterations=1)
    with pytest.raises(SimulationError, match="did not converge"):
        swimmer.step(1.0)


def test_a_start_from_rest_sheds_smoothly_and_then_keeps_equal_pressures() -> None:
    """Near rest equal TE pressures do not make the flow leave the TE (the circulation took the
    wrong sign and grew fourfold per step, and iterations failed at 60 panels): the
    equal-speed condition is blended in there, and the paper's condition holds afterwards."""
    swimmer = Swimmer(geometry=geometry.naca_symmetric(0.18, 60))
    circulations = []
    for k in range(40):
        swimmer.step(math.sin(0.1 * k))
        circulations.append(swimmer.bound_circulation)
    assert swimmer.retries == 0
    start = np.array(circulations[1:10])
    # the flow leaves the TE: circulation of one sign, growing smoothly
    assert np.all(start > 0.0)
    assert np.all(np.diff(start) > 0.0)
    assert 0 < swimmer.flow.kutta_fallbacks < 20
    solution = swimmer.last_solution
    assert not solution.kutta_fallback
    assert abs(solution.kutta_residual) < 1e-9 * float(np.max(np.abs(solution.pressure)))
