"""Station keeping in the closed loop: a body at rest on the station, and refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kutta.envs import SleighEnv
from kutta.errors import ParameterError
from kutta.experiments.station_checkpoint import parse_point, station_params
from kutta.experiments.station_run import keep_station
from kutta.tracking import StationParams


def _still(observation: np.ndarray) -> np.ndarray:
    """No torque: a sleigh at rest stays at rest."""
    return np.zeros(1)


def test_a_body_at_rest_on_the_point_has_zero_distance_and_the_heading_offset() -> None:
    params = StationParams(point=(0.0, 0.0), heading=0.5)
    result = keep_station(
        SleighEnv(episode_seconds=20.0), _still, params, max_seconds=20.0, transient=5.0
    )
    assert result.t.shape == (200,)
    np.testing.assert_array_equal(result.u_reference, 0.0)  # on the point: stop
    np.testing.assert_allclose(result.theta_target, 0.5)  # within the near radius: psi
    metrics = result.metrics()
    assert metrics["mean_distance"] == 0.0
    assert metrics["max_distance"] == 0.0
    assert metrics["mean_abs_heading_error"] == pytest.approx(0.5, abs=1e-12)
    assert metrics["fraction_near"] == 1.0
    assert metrics["mean_speed"] == 0.0
    # The ideal keeper turns to psi at once.
    assert metrics["ideal_mean_abs_heading_error"] == pytest.approx(0.0, abs=1e-12)


def test_a_body_left_behind_keeps_its_distance_and_is_asked_to_come() -> None:
    params = StationParams(point=(30.0, 40.0), gain=0.1, max_speed=2.0)
    result = keep_station(
        SleighEnv(episode_seconds=10.0), _still, params, max_seconds=10.0, transient=0.0
    )
    metrics = result.metrics()
    assert metrics["mean_distance"] == pytest.approx(50.0, abs=1e-12)
    assert metrics["mean_abs_heading_error"] == 0.0  # psi = 0 = the body's heading
    np.testing.assert_allclose(result.u_reference, 2.0)  # min(2, 0.1 * 50)
    np.testing.assert_allclose(result.theta_target, math.atan2(40.0, 30.0))
    # The ideal keeper is on its way: 10 s at 2 BL/s along the bearing.
    assert metrics["ideal_mean_distance"] < 50.0 - 9.0


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"max_seconds": 30.0}, "shorter than max_seconds"),
        ({"transient": 10.0}, r"transient \(10.0 s\) must be shorter than the run"),
        ({"transient": -1.0}, "transient must be >= 0"),
        ({"start": (0.0, 0.0)}, r"start \(x, y, heading\) must have shape \(3\)"),
    ],
)
def test_bad_runs_are_refused(arguments: dict[str, object], message: str) -> None:
    values: dict[str, object] = {"max_seconds": 10.0, "transient": 1.0}
    values.update(arguments)
    with pytest.raises(ParameterError, match=message):
        keep_station(SleighEnv(episode_seconds=10.0), _still, StationParams(), **values)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (("1", 0.0, 0.1, 1.0, 5.0), "--point '1' must be two numbers X,Y"),
        (("a,2", 0.0, 0.1, 1.0, 5.0), "--point x must be a real number"),
        (("1,2", math.nan, 0.1, 1.0, 5.0), "--heading must be finite"),
        (("1,2", 0.0, 0.0, 1.0, 5.0), "--gain must be > 0"),
        (("1,2", 0.0, 0.1, 11.0, 5.0), "--max-speed must be at most 10.0"),
        (("1,2", 0.0, 0.1, 1.0, -5.0), "--near-radius must be >= 0"),
    ],
)
def test_flags_are_checked_by_name(arguments: tuple[object, ...], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        station_params(*arguments)  # type: ignore[arg-type]


def test_the_heading_flag_is_in_degrees() -> None:
    assert parse_point(" 3.5, -2") == (3.5, -2.0)
    assert station_params("0,0", 90.0, 0.1, 1.0, 5.0).heading == pytest.approx(math.pi / 2)
