"""An SB3 actor as a kutta Policy: its torques are SB3's deterministic actions times tau_m."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

pytest.importorskip("stable_baselines3")

from stable_baselines3 import SAC, TD3

from kutta.baselines.vec_env import KuttaVecEnv
from kutta.baselines.weights import (
    actor_layers,
    kutta_actor,
    load_policy,
    load_sb3_arrays,
    read_baseline,
    save_baseline,
    sb3_arrays,
)
from kutta.envs.spec import EnvironmentSpec
from kutta.errors import ParameterError
from kutta.policy import Policy

#: Agreement of kutta's float64 torque with SB3's float32 action times tau_m (the brief's).
TORQUE_TOLERANCE = 1e-6
#: The paper's actor.
PAPER = [40, 40, 40, 40, 40]
SPEC = EnvironmentSpec.sleigh("low-speed", episode_seconds=1.0)


def _model(algorithm: str, net_arch: list[int], seed: int = 0) -> Any:
    """An untrained model whose actor weights are scaled up so that tanh saturates too."""
    venv = KuttaVecEnv(SPEC, 1)
    cls = TD3 if algorithm == "td3" else SAC
    model = cls(
        "MlpPolicy",
        venv,
        seed=seed,
        buffer_size=100,
        policy_kwargs={"net_arch": net_arch},
        verbose=0,
        device="cpu",
    )
    generator = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for parameter in model.actor.parameters():
            parameter.copy_(torch.randn(parameter.shape, generator=generator) * 0.5)
    return model


def _observations(count: int) -> np.ndarray:
    rng = np.random.default_rng(1)
    low = np.array([-1.0, -3.0, -np.pi, 0.0])
    high = np.array([4.0, 3.0, np.pi, 3.0])
    return rng.uniform(low, high, size=(count, 4)).astype(np.float32)


def _sb3_torque(model: Any, observations: np.ndarray) -> np.ndarray:
    actions, _ = model.predict(observations, deterministic=True)
    return SPEC.torque_limit * np.asarray(actions, dtype=np.float64)


@pytest.mark.parametrize("algorithm", ["td3", "sac"])
def test_policy_torques_equal_sb3_actions_times_tau_m(algorithm: str) -> None:
    model = _model(algorithm, PAPER)
    policy = Policy.from_actor(kutta_actor(actor_layers(model), SPEC.torque_limit))
    observations = _observations(500)
    expected = _sb3_torque(model, observations)
    assert np.max(np.abs(np.abs(expected) - SPEC.torque_limit)) < 0.5  # tanh is exercised
    torques = policy.torque(observations.astype(np.float64))
    np.testing.assert_allclose(torques, expected, rtol=0.0, atol=TORQUE_TOLERANCE)
    np.testing.assert_allclose(policy(observations), expected / 4.0, rtol=0.0, atol=1e-6 / 4)


@pytest.mark.parametrize(("algorithm", "net_arch"), [("td3", PAPER), ("sac", [16, 8])])
def test_saved_checkpoint_loads_as_the_same_policy(
    tmp_path: Path, algorithm: str, net_arch: list[int]
) -> None:
    model = _model(algorithm, net_arch)
    checkpoint = save_baseline(tmp_path / "final", model, SPEC, {"algorithm": algorithm})
    policy = load_policy(checkpoint)
    observations = _observations(200)
    np.testing.assert_allclose(
        policy.torque(observations), _sb3_torque(model, observations), atol=TORQUE_TOLERANCE
    )
    assert policy.environment == SPEC
    if net_arch == PAPER:  # an ordinary kutta checkpoint: Policy.load, evaluate, export
        loaded = Policy.load(checkpoint)
        np.testing.assert_array_equal(loaded.torque(observations), policy.torque(observations))
    else:
        with pytest.raises(ParameterError, match="holds no actor"):
            Policy.load(checkpoint)
    for path in checkpoint.resolve().iterdir():  # nothing pickled
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=False) as arrays:
                assert all(arrays[key].dtype != object for key in arrays.files)
    state = json.loads((checkpoint / "state.json").read_text())
    assert state["baseline"]["algorithm"] == algorithm


@pytest.mark.parametrize("algorithm", ["td3", "sac"])
def test_sb3_arrays_round_trip(tmp_path: Path, algorithm: str) -> None:
    source = _model(algorithm, [8], seed=1)
    if algorithm == "sac":
        with torch.no_grad():
            source.log_ent_coef.fill_(-0.7)
    target = _model(algorithm, [8], seed=2)
    save_baseline(tmp_path / "final", source, SPEC, {"algorithm": algorithm})
    _, arrays = read_baseline(tmp_path / "final")
    load_sb3_arrays(target, arrays, "test")
    for key, value in source.policy.state_dict().items():
        torch.testing.assert_close(target.policy.state_dict()[key], value, rtol=0, atol=0)
    assert set(arrays) == set(sb3_arrays(source))
    if algorithm == "sac":
        assert float(target.log_ent_coef.detach()[0]) == pytest.approx(-0.7)
    wrong = _model(algorithm, [4], seed=3)
    with pytest.raises(ParameterError, match="has shape"):
        load_sb3_arrays(wrong, arrays, "test")


def test_read_baseline_refuses_other_directories(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match=r"no state\.json"):
        read_baseline(tmp_path)
    (tmp_path / "state.json").write_text('{"policy": null}')
    with pytest.raises(ParameterError, match="not an SB3 baseline checkpoint"):
        read_baseline(tmp_path)
    (tmp_path / "state.json").write_text('{"baseline": {"algorithm": "td3"}}')
    with pytest.raises(ParameterError, match=r"no sb3\.npz"):
        read_baseline(tmp_path)
