"""Replay buffer: FIFO overwrite and the npz round trip."""

from __future__ import annotations

import numpy as np
import pytest

from kutta.agents.buffer import ReplayBuffer
from kutta.errors import ParameterError
from kutta.fileio import load_npz, save_npz


def _transitions(start: int, count: int) -> tuple[np.ndarray, ...]:
    index = np.arange(start, start + count, dtype=np.float64)
    states = np.repeat(index[:, None], 4, axis=1).astype(np.float32)
    return states, index[:, None], index, states + 1, np.zeros(count, dtype=bool)


def test_fifo_overwrites_the_oldest_first() -> None:
    buffer = ReplayBuffer(capacity=5)
    buffer.add(*_transitions(0, 3))
    buffer.add(*_transitions(3, 4))  # 7 transitions into 5 slots: 0 and 1 are gone
    assert len(buffer) == 5
    assert sorted(buffer.rewards.tolist()) == [2.0, 3.0, 4.0, 5.0, 6.0]
    assert buffer.position == 2
    buffer.add(*_transitions(10, 12))  # more than the capacity at once: the newest 5 stay
    assert sorted(buffer.rewards.tolist()) == [17.0, 18.0, 19.0, 20.0, 21.0]


def test_sampling_is_distinct_and_seeded() -> None:
    buffer = ReplayBuffer(capacity=100)
    buffer.add(*_transitions(0, 50))
    first = buffer.sample_indices(np.random.default_rng(0), 20)
    again = buffer.sample_indices(np.random.default_rng(0), 20)
    np.testing.assert_array_equal(first, again)
    assert len(set(first.tolist())) == 20
    assert first.max() < 50
    assert len(buffer.sample_indices(np.random.default_rng(0), 500)) == 50
    with pytest.raises(ParameterError, match="empty"):
        ReplayBuffer(3).sample_indices(np.random.default_rng(0), 1)


def test_round_trip_through_npz(tmp_path) -> None:  # type: ignore[no-untyped-def]
    buffer = ReplayBuffer(capacity=6)
    buffer.add(*_transitions(0, 8))
    save_npz(tmp_path / "buffer.npz", **buffer.state_arrays())
    loaded = ReplayBuffer.from_state_arrays(load_npz(tmp_path / "buffer.npz"))
    assert (loaded.capacity, loaded.size, loaded.position) == (6, 6, 0)
    for name in ("states", "actions", "rewards", "next_states", "terminated"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(buffer, name))


def test_add_checks_shapes() -> None:
    states, actions, rewards, next_states, terminated = _transitions(0, 3)
    with pytest.raises(ParameterError, match="actions must have shape"):
        ReplayBuffer(5).add(states, actions[:, 0], rewards, next_states, terminated)
