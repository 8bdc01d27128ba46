"""The experience buffer R of the paper's DPG: a FIFO of transitions, up to 3e5 of them.

Each transition is ``(s, a, r, s_next, terminated)`` (the paper stores ``(s, r, a, s+1)``):

=================  ===========  =============================================
array              shape        content
=================  ===========  =============================================
``states``         (C, n) f32   ``s``: the observation as the actor saw it
                                (``(u, omega, theta_e, u_t)`` by default)
``actions``        (C, 1) f64   raw actor-output action ``a`` the actor chose
``rewards``        (C,) f64     eq. (13) reward of the step
``next_states``    (C, n) f32   ``s+1``
``terminated``     (C,) bool    a true terminal state (never, for kutta's envs)
=================  ===========  =============================================

n is the size of the task's observation (:attr:`ReplayBuffer.state_size`). With sensor
noise the states are the noisy readings (what a robot knows), and with an actuation
latency the action is the one chosen at the step, not the one applied (the body receives
it ``steps`` steps later). Time-limit truncation is not stored: the critic bootstraps
through it (eq. 15). When full, the oldest transitions are overwritten first.
"""

from __future__ import annotations

import numpy as np

from kutta import checks
from kutta.agents.networks import ACTION_SIZE, STATE_SIZE
from kutta.errors import ParameterError

#: The paper's buffer capacity.
PAPER_CAPACITY = 300_000

_FIELDS = ("states", "actions", "rewards", "next_states", "terminated")


class ReplayBuffer:
    """FIFO ring buffer of transitions in preallocated numpy arrays.

    ``state_size``: n, the size of a state (the paper's 4 by default).
    """

    def __init__(self, capacity: int = PAPER_CAPACITY, state_size: int = STATE_SIZE) -> None:
        self.capacity = checks.positive_int("buffer capacity", capacity)
        self.state_size = checks.positive_int("buffer state size", state_size)
        self.states = np.zeros((self.capacity, self.state_size), dtype=np.float32)
        self.actions = np.zeros((self.capacity, ACTION_SIZE), dtype=np.float64)
        self.rewards = np.zeros(self.capacity, dtype=np.float64)
        self.next_states = np.zeros((self.capacity, self.state_size), dtype=np.float32)
        self.terminated = np.zeros(self.capacity, dtype=bool)
        #: Index the next transition is written to.
        self.position = 0
        #: Number of transitions held.
        self.size = 0

    def __len__(self) -> int:
        return self.size

    def add(
        self,
        states: np.ndarray,
        actions: np.ndarray,
        rewards: np.ndarray,
        next_states: np.ndarray,
        terminated: np.ndarray,
    ) -> None:
        """Append N transitions: (N, n), (N, 1), (N,), (N, n), (N,) arrays, oldest first."""
        count = len(rewards)
        shapes = {
            "states": (np.shape(states), (count, self.state_size)),
            "actions": (np.shape(actions), (count, ACTION_SIZE)),
            "next_states": (np.shape(next_states), (count, self.state_size)),
            "terminated": (np.shape(terminated), (count,)),
        }
        for name, (got, want) in shapes.items():
            if got != want:
                raise ParameterError(f"{name} must have shape {want}, got {got}")
        if count > self.capacity:  # only the newest `capacity` survive
            keep = slice(count - self.capacity, count)
            states, actions, rewards = states[keep], actions[keep], rewards[keep]
            next_states, terminated = next_states[keep], terminated[keep]
            count = self.capacity
        slots = (self.position + np.arange(count)) % self.capacity
        self.states[slots] = states
        self.actions[slots] = actions
        self.rewards[slots] = rewards
        self.next_states[slots] = next_states
        self.terminated[slots] = terminated
        self.position = int((self.position + count) % self.capacity)
        self.size = min(self.size + count, self.capacity)

    def sample_indices(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """``count`` distinct slot indices drawn uniformly (all of them if fewer are held)."""
        if self.size == 0:
            raise ParameterError("cannot sample from an empty replay buffer")
        return np.sort(rng.choice(self.size, size=min(count, self.size), replace=False))

    def batch(self, indices: np.ndarray) -> dict[str, np.ndarray]:
        """The transitions at ``indices`` as float64 arrays (``terminated`` stays bool)."""
        return {
            "states": self.states[indices].astype(np.float64),
            "actions": self.actions[indices],
            "rewards": self.rewards[indices],
            "next_states": self.next_states[indices].astype(np.float64),
            "terminated": self.terminated[indices],
        }

    def state_arrays(self) -> dict[str, np.ndarray]:
        """The held slots and the write position, as arrays for :func:`kutta.fileio.save_npz`."""
        arrays = {name: getattr(self, name)[: self.size] for name in _FIELDS}
        arrays["position"] = np.array(self.position, dtype=np.int64)
        arrays["capacity"] = np.array(self.capacity, dtype=np.int64)
        return arrays

    @classmethod
    def from_state_arrays(cls, arrays: dict[str, np.ndarray]) -> ReplayBuffer:
        """Rebuild a buffer saved by :meth:`state_arrays` (slot for slot); the state size is
        that of the saved states."""
        missing = sorted((set(_FIELDS) | {"position", "capacity"}) - set(arrays))
        if missing:
            raise ParameterError(f"replay buffer file lacks the array(s) {missing}")
        states = np.asarray(arrays["states"])
        if states.ndim != 2 or states.shape[1] < 1:
            raise ParameterError(f"replay buffer states must be (N, n), got {states.shape}")
        buffer = cls(int(arrays["capacity"]), int(states.shape[1]))
        size = len(arrays["rewards"])
        if size > buffer.capacity:
            raise ParameterError(f"replay buffer holds {size} > capacity {buffer.capacity}")
        for name in _FIELDS:
            getattr(buffer, name)[:size] = arrays[name]
        buffer.size = size
        buffer.position = int(arrays["position"])
        return buffer
