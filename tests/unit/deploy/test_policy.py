"""kutta.Policy: what a checkpoint records, loading, batching, the evaluation environment."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import kutta
from kutta.agents import trainer
from kutta.agents.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from kutta.agents.config import load_config
from kutta.agents.networks import Actor, numpy_forward, raw_to_env_action
from kutta.agents.policy_record import policy_record
from kutta.envs.spec import EnvironmentSpec
from kutta.errors import ParameterError
from kutta.experiments.policy_environment import choose_environment
from kutta.panel.swimmer import SwimmerParams
from kutta.sleigh import SleighParams

ROOT = Path(__file__).resolve().parents[3]
SURROGATE = ROOT / "configs" / "surrogates" / "kutta-low-speed.toml"
#: A two-iteration run of 10 s episodes on the fitted surrogate.
TINY = [
    "iterations=2",
    "trajectories_per_iteration=2",
    "updates_per_iteration=1",
    "dpg.sample_size=50",
    "environment.episode_seconds=10.0",
    f"environment.sleigh_params={json.dumps(str(SURROGATE))}",
    "environment.torque_limit=3.5",
    "checkpoint_every=2",
    "evaluate_every=0",
    "init.actor=random",
    "tensorboard=false",
    "progress_bar=false",
]


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("policy") / "run"
    trainer.train(load_config("surrogate-dpg", None, TINY), directory)
    return directory


def _random_actor(seed: int = 3) -> dict[str, np.ndarray]:
    actor = Actor()
    actor.initialise(np.random.default_rng(seed))
    return actor.numpy_state()


def test_every_checkpoint_records_the_environment_as_numbers(run: Path) -> None:
    expected = SleighParams.from_toml(SURROGATE).as_dict()
    for name in ("iteration-000002", "best", "final"):
        state = load_checkpoint(run / "checkpoints" / name).state
        entry = state["policy"]
        assert entry["observation"] == ["u", "omega", "theta_e", "u_t"]
        assert entry["torque_limit"] == 3.5
        assert entry["dt"] == 0.1
        assert entry["environment"]["backend"] == "sleigh"
        assert entry["environment"]["params"] == expected
    policy = kutta.Policy.load(run / "checkpoints" / "best")
    spec = load_config("surrogate-dpg", None, TINY).environment.spec()
    assert policy.environment == spec
    assert (policy.torque_limit, policy.dt) == (3.5, 0.1)
    assert policy.observation_fields == ("u", "omega", "theta_e", "u_t")
    assert policy.observation_units == ("BL/s", "rad/s", "rad", "BL/s")


def test_evaluation_and_tracking_default_to_the_training_environment(run: Path) -> None:
    policy = kutta.Policy.load(run / "checkpoints" / "best")
    chosen = choose_environment(policy, 20.0)
    assert chosen.spec.params == SleighParams.from_toml(SURROGATE)
    assert chosen.spec.torque_limit == 3.5
    assert chosen.spec.task.episode_seconds == 20.0
    assert "training environment" in chosen.origin
    preset = choose_environment(policy, 20.0, sleigh_params="low-speed")
    assert preset.spec.params == SleighParams.low_speed()
    assert preset.spec.torque_limit == 3.5  # the policy's tau_m, whatever the body
    swimmer = choose_environment(policy, 20.0, backend="swimmer")
    assert swimmer.spec.backend == "swimmer"
    assert "trained on the sleigh" in swimmer.origin


def test_the_policy_is_the_rollouts_actor_batched_or_not() -> None:
    actor = _random_actor()
    policy = kutta.Policy.from_actor(actor)
    rows = np.random.default_rng(0).uniform(-2.0, 2.0, size=(7, 4))
    raw = numpy_forward(actor, rows)
    np.testing.assert_array_equal(policy(rows), raw_to_env_action(raw, 4.0))
    np.testing.assert_array_equal(policy.raw(rows), raw)
    assert policy(rows[0]).shape == (1,)
    assert policy(rows).shape == (7, 1)
    np.testing.assert_array_equal(policy(rows[2]), policy(rows)[2])
    np.testing.assert_allclose(policy.torque(rows), 4.0 * policy(rows), rtol=1e-15)
    assert np.all(np.abs(policy(rows * 100.0)) <= 1.0)


def test_an_old_checkpoint_loads_with_the_paper_defaults(tmp_path: Path) -> None:
    save_checkpoint(tmp_path / "old", Checkpoint({"actor": _random_actor()}, {"iteration": 3}))
    policy = kutta.Policy.load(tmp_path / "old")
    assert policy.environment is None
    assert (policy.torque_limit, policy.dt) == (4.0, 0.1)
    chosen = choose_environment(policy, 10.0)
    assert chosen.spec.params == SleighParams.low_speed()
    assert "records no training environment" in chosen.origin
    assert choose_environment(policy, 10.0, default_backend="swimmer").spec.backend == "swimmer"


def test_a_swimmer_environment_round_trips(tmp_path: Path) -> None:
    spec = EnvironmentSpec.swimmer(SwimmerParams(mass=0.5, center_of_mass=0.4), panels=60)
    state = {"policy": policy_record(spec)}
    save_checkpoint(tmp_path / "swim", Checkpoint({"actor": _random_actor()}, state))
    assert kutta.Policy.load(tmp_path / "swim").environment == spec


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"observation": ["u", "omega", "u_t", "theta_e"]}, "observation must be"),
        ({"layer_sizes": [4, 64, 1]}, "layer sizes must be"),
        ({"torque_limit": -1.0}, "torque_limit must be > 0"),
        ({"dt": 0.2}, "differ from its environment"),
    ],
)
def test_a_record_that_does_not_fit_is_refused(
    tmp_path: Path, change: dict[str, object], message: str
) -> None:
    entry = {**policy_record(EnvironmentSpec.sleigh()), **change}
    save_checkpoint(tmp_path / "bad", Checkpoint({"actor": _random_actor()}, {"policy": entry}))
    with pytest.raises(ParameterError, match=message):
        kutta.Policy.load(tmp_path / "bad")


def test_bad_paths_and_observations_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="does not exist"):
        kutta.Policy.load(tmp_path / "nothing.onnx")
    (tmp_path / "weights.bin").write_bytes(b"\0")
    with pytest.raises(ParameterError, match="neither a checkpoint"):
        kutta.Policy.load(tmp_path / "weights.bin")
    with pytest.raises(ParameterError, match=r"no weights\.npz"):
        kutta.Policy.load(tmp_path)
    policy = kutta.Policy.from_actor(_random_actor())
    with pytest.raises(ParameterError, match=r"shape \(4,\) or \(B, 4\)"):
        policy([1.0, 0.0, 0.0])
    with pytest.raises(ParameterError, match="finite"):
        policy.torque([1.0, math.nan, 0.0, 1.0])
    with pytest.raises(ParameterError, match="must be numbers"):
        policy("fast")
