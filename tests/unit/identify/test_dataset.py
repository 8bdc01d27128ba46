"""Transition data sets: what they record, the file round trip and the refusals on load."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

import kutta
from kutta.errors import ParameterError
from kutta.fileio import save_npz, write_text
from kutta.identify import (
    DatasetMetadata,
    TransitionDataset,
    build_dataset,
    load_dataset,
    make_sleigh_dataset,
    make_swimmer_dataset,
    save_dataset,
)
from kutta.sleigh import SleighParams, simulate

#: The recorded torque is A sin(k dt) computed from the same times: equal to rounding.
TORQUE_TOLERANCE = 1e-12
#: Sample deviation of 2 x 101 Gaussian draws of deviation 0.01: within 30 % (about 4
#: standard errors of the sample deviation) unless the noise is not what it claims.
NOISE_RTOL = 0.3


@pytest.fixture(scope="module")
def high_speed() -> TransitionDataset:
    return make_sleigh_dataset("high-speed", 1.2, 10.0, command="pytest")


def test_transitions_are_the_sleighs_held_torque_run(high_speed: TransitionDataset) -> None:
    params = SleighParams.high_speed()
    t, states, torques = simulate(params, lambda s: 1.2 * np.sin(s), 10.0, hold=True)
    assert len(high_speed) == 100
    np.testing.assert_array_equal(high_speed.state, states[:-1, :2])
    np.testing.assert_array_equal(high_speed.next_state, states[1:, :2])
    np.testing.assert_array_equal(high_speed.time, t[:-1])
    np.testing.assert_allclose(high_speed.torque, torques, rtol=0, atol=TORQUE_TOLERANCE)
    np.testing.assert_array_equal(high_speed.state[0], [0.0, 0.0])  # from rest


def test_trajectory_rebuilds_the_run(high_speed: TransitionDataset) -> None:
    t, u, omega = high_speed.trajectory()
    assert high_speed.is_trajectory
    assert t.shape == u.shape == omega.shape == (101,)
    assert t[-1] == pytest.approx(10.0)
    np.testing.assert_array_equal(u[1:], high_speed.next_state[:, 0])


def test_shuffled_transitions_have_no_trajectory(high_speed: TransitionDataset) -> None:
    order = np.random.default_rng(0).permutation(len(high_speed))
    shuffled = TransitionDataset(
        high_speed.state[order],
        high_speed.torque[order],
        high_speed.next_state[order],
        high_speed.time[order],
        high_speed.metadata,
    )
    assert not shuffled.is_trajectory
    with pytest.raises(ParameterError, match="not consecutive"):
        shuffled.trajectory()


def test_metadata_describes_the_run(high_speed: TransitionDataset) -> None:
    meta = high_speed.metadata
    assert (meta.backend, meta.amplitude, meta.dt, meta.duration) == ("sleigh", 1.2, 0.1, 10.0)
    assert meta.parameters == SleighParams.high_speed().as_dict()
    assert meta.kutta_version == kutta.__version__
    assert meta.seed is None
    assert meta.command == "pytest"


def test_round_trip_keeps_arrays_and_metadata(
    high_speed: TransitionDataset, tmp_path: Path
) -> None:
    path = tmp_path / "data.npz"
    save_dataset(path, high_speed)
    loaded = load_dataset(path)
    for name in ("state", "torque", "next_state", "time"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(high_speed, name))
    assert loaded.metadata == high_speed.metadata
    with np.load(path, allow_pickle=False) as raw:  # self-describing, no pickle needed
        assert sorted(raw.files) == ["metadata", "next_state", "state", "time", "torque"]
        assert json.loads(str(raw["metadata"][0]))["backend"] == "sleigh"


def test_arrays_are_read_only(high_speed: TransitionDataset) -> None:
    with pytest.raises(ValueError, match="read-only"):
        high_speed.state[0, 0] = 1.0


def test_noise_is_seeded_and_of_the_stated_deviation() -> None:
    clean = make_sleigh_dataset("low-speed", 1.0, 10.0)
    noisy = make_sleigh_dataset("low-speed", 1.0, 10.0, seed=3, noise=0.01)
    again = make_sleigh_dataset("low-speed", 1.0, 10.0, seed=3, noise=0.01)
    np.testing.assert_array_equal(noisy.state, again.state)
    deviation = float(np.std(noisy.trajectory()[1] - clean.trajectory()[1]))
    assert deviation == pytest.approx(0.01, rel=NOISE_RTOL)
    assert noisy.is_trajectory  # noise is added to the samples, so steps stay consecutive
    assert (noisy.metadata.seed, noisy.metadata.noise) == (3, 0.01)


def test_noise_without_a_seed_is_refused() -> None:
    with pytest.raises(ParameterError, match="needs a seed"):
        make_sleigh_dataset("low-speed", 1.0, 10.0, noise=0.01)


def test_unknown_backend_is_refused() -> None:
    with pytest.raises(ParameterError, match="backend must be one of"):
        build_dataset("robot", 1.0, 10.0)


def test_build_dataset_defaults_the_sleigh_to_low_speed() -> None:
    data = build_dataset("sleigh", 1.0, 1.0)
    assert data.metadata.parameters == SleighParams.low_speed().as_dict()


def test_swimmer_dataset_reads_its_parameters_from_a_toml_file(tmp_path: Path) -> None:
    params = tmp_path / "swimmer.toml"
    params.write_text("[swimmer]\nmass = 0.5\n")
    data = make_swimmer_dataset(params, amplitude=1.0, duration=0.3)
    assert data.metadata.parameters["mass"] == 0.5
    assert len(data) == 3


@pytest.mark.slow
def test_swimmer_dataset_records_a_forced_run() -> None:
    pytest.importorskip("kutta.panel.swimmer")
    data = make_swimmer_dataset(amplitude=1.0, duration=5.0)
    assert len(data) == 50
    assert data.is_trajectory
    assert data.metadata.backend == "swimmer"
    np.testing.assert_allclose(data.torque, np.sin(data.time), atol=TORQUE_TOLERANCE)
    assert float(np.max(np.abs(data.next_state[:, 1]))) > 0.0


def _arrays(data: TransitionDataset) -> dict[str, np.ndarray]:
    return {
        "state": data.state,
        "torque": data.torque,
        "next_state": data.next_state,
        "time": data.time,
        "metadata": np.array([data.metadata.to_json()]),
    }


def _metadata_without(data: TransitionDataset, key: str) -> np.ndarray:
    values = dataclasses.asdict(data.metadata)
    del values[key]
    return np.array([json.dumps(values)])


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda a, d: a.pop("torque"), "lacks the array"),
        (lambda a, d: a.update(torque=a["torque"][:-1]), "torque must have shape"),
        (lambda a, d: a.update(state=np.where(a["state"] > 0.1, np.nan, a["state"])), "finite"),
        (lambda a, d: a.update(metadata=np.array(["{not json"])), "not valid JSON"),
        (lambda a, d: a.update(metadata=_metadata_without(d, "dt")), "metadata lacks dt"),
        (lambda a, d: a.update(metadata=_metadata_without(d, "kutta_version")), "lacks kutta"),
        (lambda a, d: a.update(metadata=np.array([1.0])), "string array"),
    ],
)
def test_load_refuses_a_broken_file(high_speed, tmp_path, change, message) -> None:  # type: ignore[no-untyped-def]
    arrays = _arrays(high_speed)
    change(arrays, high_speed)
    path = tmp_path / "broken.npz"
    save_npz(path, **arrays)
    with pytest.raises(ParameterError, match=message) as caught:
        load_dataset(path)
    assert str(path) in str(caught.value)


def test_load_refuses_a_missing_or_foreign_file(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="does not exist"):
        load_dataset(tmp_path / "absent.npz")
    write_text(tmp_path / "text.npz", "hello")
    with pytest.raises(ParameterError, match="not a kutta data set"):
        load_dataset(tmp_path / "text.npz")


def test_metadata_refuses_bad_values() -> None:
    with pytest.raises(ParameterError, match="dt must be > 0"):
        DatasetMetadata("sleigh", {}, 1.0, 0.0, 10.0)
    with pytest.raises(ParameterError, match="backend must be one of"):
        DatasetMetadata("boat", {}, 1.0, 0.1, 10.0)


def test_data_sets_built_on_a_process_pool_equal_in_process_ones() -> None:
    from kutta.identify.dataset import DatasetRequest, build_datasets
    from kutta.parallel import ProcessPoolExecutor

    requests = [DatasetRequest("sleigh", amplitude, 20.0, seed=3) for amplitude in (1.0, 1.2)]
    serial = build_datasets(requests)
    with ProcessPoolExecutor(workers=2) as pool:
        parallel = build_datasets(requests, pool)
    for a, b in zip(serial, parallel, strict=True):
        np.testing.assert_array_equal(a.state, b.state)
        np.testing.assert_array_equal(a.next_state, b.next_state)
        assert a.metadata == b.metadata
    assert serial[0].metadata.amplitude == 1.0
    assert serial[1].metadata.amplitude == 1.2
