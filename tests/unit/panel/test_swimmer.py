"""The free swimmer: API, determinism, robustness under jumping torques, clear failures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kutta.errors import ParameterError, SimulationError
from kutta.panel import geometry
from kutta.panel.swimmer import Swimmer, SwimmerParams, simulate_forced

#: Kelvin's theorem: bound + wake circulation stays 0, to round-off.
ROUND_OFF = 1e-12


def exploration_torques(seed: int, steps: int) -> np.ndarray:
    """RL exploration: epsilon-greedy draws of sd 3 through 4 tanh(a / 4), noise of 0.2."""
    rng = np.random.default_rng(seed)
    raw = np.where(rng.random(steps) < 0.2, rng.normal(0.0, 3.0, steps),
                   2.0 * np.sin(0.1 * np.arange(steps)))  # fmt: skip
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
        0.5, 0.1, 2.0, -1.0, 0.3)  # fmt: skip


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
    ("field", "value"), [("mass", 0.0), ("inertia", -1.0), ("damping_u", -0.1),
                         ("max_iterations", 0), ("kutta", "none")],
)  # fmt: skip
def test_invalid_swimmer_params_are_refused(field: str, value: object) -> None:
    with pytest.raises(ParameterError, match=field):
        SwimmerParams(**{field: value})  # type: ignore[arg-type]


def test_geometry_without_a_trailing_edge_is_refused() -> None:
    with pytest.raises(ParameterError, match="trailing edge"):
        Swimmer(geometry=geometry.ellipse())


def test_a_failed_solver_step_is_retried_as_two_half_steps(monkeypatch: pytest.MonkeyPatch) -> None:
    """A step of 0.1 s that does not converge becomes two of 0.05 s; time still advances."""
    from kutta.errors import SimulationError
    from kutta.panel.swimmer import Swimmer

    swimmer = Swimmer()
    real = swimmer._substep
    steps: list[float] = []

    def fails_at_full_size(tau: float, h: float) -> None:
        steps.append(h)
        if h > 0.075:
            raise SimulationError("step 1: added-mass iteration did not converge")
        real(tau, h)

    monkeypatch.setattr(swimmer, "_substep", fails_at_full_size)
    swimmer.step(1.0)
    assert steps == [0.1, 0.05, 0.05]
    assert swimmer.time == pytest.approx(0.1)

    def always_fails(tau: float, h: float) -> None:
        raise SimulationError("step 1: added-mass iteration did not converge")

    monkeypatch.setattr(swimmer, "_substep", always_fails)
    with pytest.raises(SimulationError, match="did not converge"):
        swimmer.step(1.0)
