"""Checkpoints load without pickle; rollouts do not depend on batching."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from kutta.agents.buffer import ReplayBuffer
from kutta.agents.checkpoint import Checkpoint, load_checkpoint, save_checkpoint, torch_rng_state
from kutta.agents.exploration import ExplorationSettings
from kutta.agents.fitting import AdamState
from kutta.agents.networks import Actor
from kutta.agents.rollout import EpisodeSpec, rollout
from kutta.envs.spec import EnvironmentSpec
from kutta.errors import ParameterError

#: The vector and single sleigh envs compute the reward with different array shapes.
REWARD_ROUND_OFF = 1e-12
SHORT = {"params": "low-speed", "episode_seconds": 5.0}


def test_checkpoint_round_trip_without_pickle(tmp_path) -> None:  # type: ignore[no-untyped-def]
    actor = Actor()
    actor.initialise(np.random.default_rng(0))
    buffer = ReplayBuffer(4)
    states = np.ones((2, 4), np.float32)
    buffer.add(states, np.ones((2, 1)), np.ones(2), states, np.zeros(2, bool))
    adam = AdamState(np.arange(3.0), np.arange(3.0) ** 2, 7)
    rng = np.random.default_rng(9)
    state = {"iteration": 3, "rng": rng.bit_generator.state}
    saved = Checkpoint(
        {"actor": actor.numpy_state()}, state, {"actor": adam}, buffer, torch_rng_state()
    )
    save_checkpoint(tmp_path / "ckpt", saved)
    for name in ("weights.npz", "optimizer.npz", "buffer.npz", "rng.npz"):
        with np.load(tmp_path / "ckpt" / name, allow_pickle=False) as data:
            assert all(data[key].dtype != object for key in data.files)
    json.loads((tmp_path / "ckpt" / "state.json").read_text())
    loaded = load_checkpoint(tmp_path / "ckpt")
    restored = Actor()
    restored.load_numpy_state(loaded.networks["actor"])
    np.testing.assert_array_equal(restored.flat_parameters(), actor.flat_parameters())
    assert loaded.optimizers["actor"].step == 7
    np.testing.assert_array_equal(loaded.optimizers["actor"].second_moment, adam.second_moment)
    assert loaded.buffer is not None
    assert loaded.buffer.size == 2
    for name, array in buffer.state_arrays().items():
        np.testing.assert_array_equal(loaded.buffer.state_arrays()[name], array)
    # The buffer (up to 300k transitions, written every checkpoint) is stored, not deflated:
    # compressing it took 0.9 s per checkpoint of a surrogate run, a tenth of the run.
    with zipfile.ZipFile(tmp_path / "ckpt" / "buffer.npz") as archive:
        assert {item.compress_type for item in archive.infolist()} == {zipfile.ZIP_STORED}
    again = np.random.default_rng()
    again.bit_generator.state = loaded.state["rng"]
    assert again.random() == rng.random()
    # The name is a link to the one content directory; nothing else is left behind.
    assert (tmp_path / "ckpt").is_symlink()
    assert list(tmp_path.glob(".ckpt*")) == [(tmp_path / "ckpt").resolve()]
    with pytest.raises(ParameterError, match="not a kutta checkpoint"):
        load_checkpoint(tmp_path)


def test_rollout_independent_of_batching_and_path() -> None:
    actor = Actor()
    actor.initialise(np.random.default_rng(0))
    weights = actor.numpy_state()
    explore = ExplorationSettings("epsilon-greedy", 0.2, 3.0)
    specs = [EpisodeSpec(seed=s, u_target=u, exploration=explore) for s, u in [(1, 0.8), (2, 1.5)]]
    together = rollout(weights, EnvironmentSpec.sleigh(**SHORT), specs)
    alone = rollout(weights, EnvironmentSpec.sleigh(**SHORT), specs[1:])
    single = [rollout(weights, EnvironmentSpec.sleigh(**SHORT), [s])[0] for s in specs]
    np.testing.assert_array_equal(together[1].observations, alone[0].observations)
    np.testing.assert_array_equal(together[1].actions, alone[0].actions)
    for batched, sequential in zip(together, single, strict=True):
        np.testing.assert_array_equal(batched.observations, sequential.observations)
        np.testing.assert_allclose(batched.rewards, sequential.rewards, atol=REWARD_ROUND_OFF)
    trajectory = together[0]
    assert trajectory.observations.shape == (51, 4)
    assert trajectory.actions.shape == (50, 1)
    assert trajectory.truncated[-1]
    assert not trajectory.truncated[:-1].any()
    assert not trajectory.terminated.any()
    assert np.count_nonzero(trajectory.actions[:, 0] != together[1].actions[:, 0]) > 0
