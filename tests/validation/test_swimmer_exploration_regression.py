"""A swimmer episode from a real transfer run whose body-fluid iteration used to fail.

During fine-tuning on the swimmer (transfer from kutta's low-speed surrogate, seed 1,
iteration 126 of a 150-trajectory run), step 323 of an exploratory episode stopped with
"added-mass iteration did not converge in 30 iterations, velocity residual 2.9e-3"; a
fresh finite-difference Jacobian did not rescue it (residual 1.6e-2). A failed solver step
is now retried as two half steps (up to three halvings). ``tests/data/
swimmer_newton_failure.npz`` holds that run's actor and episode (seed, u_t, deviation).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kutta.agents.exploration import ExplorationSettings
from kutta.agents.rollout import EpisodeSpec, rollout
from kutta.envs.spec import EnvironmentSpec
from kutta.fileio import load_npz

DATA = Path(__file__).resolve().parents[1] / "data" / "swimmer_newton_failure.npz"


@pytest.mark.slow
def test_the_recorded_exploratory_episode_completes() -> None:
    data = load_npz(DATA)
    actor = {
        key.removeprefix("actor."): value for key, value in data.items() if key.startswith("actor.")
    }
    spec = EpisodeSpec(
        seed=int(data["seed"]),
        u_target=float(data["u_target"]),
        exploration=ExplorationSettings("gaussian", deviation=float(data["deviation"])),
    )
    (trajectory,) = rollout(actor, EnvironmentSpec.swimmer(), [spec])
    assert trajectory.rewards.shape == (1000,)
    assert np.all(np.isfinite(trajectory.observations))
