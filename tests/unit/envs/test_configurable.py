"""The configurable task: reward weights, foils, observation extras, clipping, wrappers,
the ambient current and the vector environments' attribute API."""

from __future__ import annotations

from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import kutta  # noqa: F401  (registers the environments)
from kutta.agents.config import check_resolved, load_config
from kutta.envs import RewardWeights, SleighEnv, TaskConfig, tracking_reward
from kutta.envs.current import Current
from kutta.envs.disturbances import LatencySettings, WrapperSettings
from kutta.envs.spec import EnvironmentSpec
from kutta.envs.swimmer_env import SwimmerEnv, SwimmerVectorEnv
from kutta.envs.wrappers import ActionLatency, BodyRandomization, SensorNoise, apply_wrappers
from kutta.errors import ParameterError
from kutta.panel import geometry
from kutta.panel.swimmer import SwimmerParams
from kutta.sleigh import SleighParams

SMALL = {"panels": 24, "episode_seconds": 1.0}
EXTRAS = ("u", "omega", "theta_e", "u_t", "v")


def test_the_bar_make_and_check_env() -> None:
    weights = {"speed_squared": 2.0, "heading_absolute": 0.0}
    env = gymnasium.make(
        "kutta/Swimmer-v0",
        foil="naca0012",
        panels=80,
        reward=weights,
        observations=EXTRAS,
        episode_seconds=2.0,
    )
    check_env(env.unwrapped)
    assert env.observation_space.shape == (5,)
    observation, info = env.reset(seed=0, options={"u_target": 1.0})
    observation, reward, *_, info = env.step(np.array([0.7], dtype=np.float32))
    assert observation[4] == pytest.approx(info["v"], rel=1e-6)
    expected = tracking_reward(info["u"], 1.0, info["theta_error"], RewardWeights(**weights))
    assert reward == pytest.approx(float(expected), rel=1e-12)
    assert env.unwrapped.backend.swimmers[0].chord_contour.name == "naca0012"


def test_reward_weights_accepted_and_checked() -> None:
    assert TaskConfig(reward={"speed_squared": 3.0}).reward == RewardWeights(speed_squared=3.0)
    with pytest.raises(ParameterError, match=r"unknown reward weight.*speed_cubed"):
        SleighEnv(reward={"speed_cubed": 1.0})
    with pytest.raises(ParameterError, match=r"reward\.speed_absolute"):
        SleighEnv(reward={"speed_absolute": -1.0})
    with pytest.raises(ParameterError, match="reward must be"):
        SleighEnv(reward=[1.0])


def test_default_behaviour_unchanged() -> None:
    env = SleighEnv()
    assert env.config.observations == ("u", "omega", "theta_e", "u_t")
    assert env.observation_space.shape == (4,)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([0.5], dtype=np.float32))
    assert info["action_clipped"] is False
    assert "current_x" not in info


def test_naca_four_digit_sections() -> None:
    symmetric = geometry.naca4("0012", 60)
    np.testing.assert_array_equal(symmetric.nodes, geometry.naca_symmetric(0.12, 60).nodes)
    cambered = geometry.naca4("2412", 200)
    nodes = cambered.nodes
    np.testing.assert_array_equal(nodes[0], [1.0, 0.0])  # closed trailing edge
    upper, lower = nodes[:101], nodes[100:][::-1]
    mean = 0.5 * (upper[:, 1] + lower[:, 1])
    assert mean.max() == pytest.approx(0.02, abs=5e-4)  # 2 % camber
    assert upper[np.argmax(mean), 0] == pytest.approx(0.4, abs=0.03)  # at 40 % chord
    assert (upper[:, 1] - lower[:, 1]).max() == pytest.approx(0.12, abs=2e-3)
    for bad, match in (("24x2", "four digits"), ("0412", "P = 0"), ("2012", "P in 1..9")):
        with pytest.raises(ParameterError, match=match):
            geometry.naca4(bad)
    with pytest.raises(ParameterError, match=r"foil must be one of.*naca00x2"):
        SwimmerEnv(foil="naca00x2")


def _write_selig(path: Path, contour: geometry.Contour) -> None:
    rows = "\n".join(f"{x:.8f} {y:.8f}" for x, y in contour.nodes)
    path.write_text(f"TEST FOIL\n{rows}\n")


def test_coordinate_files_selig_and_lednicer(tmp_path: Path) -> None:
    reference = geometry.naca4("0012", 160, spacing="cosine")
    selig = tmp_path / "foil.dat"
    _write_selig(selig, reference)
    read = geometry.read_airfoil(selig, 160, spacing="cosine")
    np.testing.assert_allclose(read.nodes, reference.nodes, atol=1e-6)
    assert read.name == "foil"
    upper, lower = reference.nodes[:81][::-1], reference.nodes[80:]  # LE -> TE each
    lednicer = tmp_path / "lednicer.dat"
    body = "\n".join(f"{x:.8f} {y:.8f}" for x, y in np.vstack([upper, lower]))
    lednicer.write_text(f"TEST FOIL\n81. 81.\n\n{body}\n")
    np.testing.assert_allclose(
        geometry.read_airfoil(lednicer, 160, "cosine").nodes, reference.nodes, atol=1e-6
    )
    # An open trailing edge is closed; the swimmer then swims with it.
    opened = tmp_path / "open.dat"  # NACA 0012 with the open-TE coefficient -0.1015
    x = 0.5 * (1.0 + np.cos(np.linspace(0.0, np.pi, 41)))
    half = 0.6 * (0.2969 * np.sqrt(x) - 0.126 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1015 * x**4)
    nodes = np.vstack([np.column_stack([x, half]), np.column_stack([x, -half])[::-1][1:]])
    opened.write_text("OPEN\n" + "\n".join(f"{x} {y}" for x, y in nodes) + "\n")
    closed = geometry.read_airfoil(opened, 40)
    np.testing.assert_allclose(closed.nodes[0], closed.nodes[-1])
    env = SwimmerEnv(foil=opened, **SMALL)
    env.reset(seed=0)
    env.step(np.array([0.5], dtype=np.float32))
    bad = tmp_path / "bad.dat"
    bad.write_text("BAD\n1.0 0.0\n0.5 abc\n")
    with pytest.raises(ParameterError, match="line 3"):
        SwimmerEnv(foil=bad)
    with pytest.raises(ParameterError, match="cannot be read"):
        SwimmerEnv(foil=tmp_path / "missing.dat")


def test_a_contour_as_foil_and_panel_checks() -> None:
    contour = geometry.naca_symmetric(0.15, 30)
    env = SwimmerEnv(foil=contour, episode_seconds=1.0)
    assert env.backend.swimmers[0].chord_contour is contour
    with pytest.raises(ParameterError, match="panels must be an even number"):
        SwimmerEnv(foil="naca0012", panels=81)


def test_observation_extras() -> None:
    sleigh = SleighEnv(observations=("u", "v", "omega"))
    assert sleigh.observation_space.shape == (3,)
    sleigh.reset(seed=0)
    observation, *_, info = sleigh.step(np.array([1.0], dtype=np.float32))
    b = SleighParams.preset("low-speed").constraint_distance
    assert observation[1] == pytest.approx(b * info["omega"], rel=1e-6)
    with pytest.raises(ParameterError, match=r"\['force_x'\] need the swimmer backend"):
        SleighEnv(observations=("u", "force_x"))
    with pytest.raises(ParameterError, match=r"unknown observation.*'w'"):
        SleighEnv(observations=("u", "w"))
    with pytest.raises(ParameterError, match="repeat"):
        SleighEnv(observations=("u", "u"))
    names = ("u", "omega", "theta_e", "u_t", "v", "force_x", "force_y", "moment")
    swimmer = SwimmerEnv(observations=names, **SMALL)
    swimmer.reset(seed=0)
    observation, *_, info = swimmer.step(np.array([1.0], dtype=np.float32))
    expected = [info["v"], info["force_x_body"], info["force_y_body"], info["moment"]]
    np.testing.assert_allclose(observation[4:], expected, rtol=1e-6)
    assert swimmer.observation_space.contains(observation)


def test_kutta_train_takes_observations_wrappers_reward_and_current() -> None:
    config = load_config(
        "direct-swimmer", None, ['environment.swimmer.observations=["u", "omega", "v"]']
    )
    check_resolved(config)
    assert config.environment.spec().task.observations == ("u", "omega", "v")
    config = load_config(
        "surrogate-dpg",
        None,
        [
            "environment.reward.speed_squared=2.0",
            "environment.current.velocity=[0.1, 0.0]",
            'environment.observations=["u", "omega", "theta_e", "u_t", "v"]',
            "environment.wrappers.latency=2",
        ],
    )
    check_resolved(config)
    spec = config.environment.spec()
    assert spec.task.reward.speed_squared == 2.0
    assert spec.current == Current((0.1, 0.0))
    assert spec.task.observations == EXTRAS
    assert spec.wrappers == WrapperSettings(latency=LatencySettings(2))
    swimmer = EnvironmentSpec.swimmer(wrappers={"latency": 1})
    assert swimmer.wrappers == WrapperSettings(latency=LatencySettings(1))


def test_action_clipping_reported() -> None:
    env = SleighEnv()
    env.reset(seed=0)
    *_, info = env.step(np.array([1.5], dtype=np.float32))
    assert info["action_clipped"] is True
    assert info["torque"] == 4.0
    *_, info = env.step(np.array([-1.0], dtype=np.float32))
    assert info["action_clipped"] is False


@pytest.mark.parametrize("backend", ["sleigh", "swimmer"])
def test_wrappers_pass_check_env(backend: str) -> None:
    settings = {} if backend == "sleigh" else SMALL
    for wrappers in ({"noise": 0.05}, {"latency": 2}, {"randomize": {"mass": (0.5, 1.5)}}):
        name = "kutta/Sleigh-v0" if backend == "sleigh" else "kutta/Swimmer-v0"
        env = gymnasium.make(name, wrappers=wrappers, **settings)
        with pytest.warns(UserWarning, match="different from the unwrapped"):
            check_env(env)


def test_sensor_noise_is_seeded_and_leaves_the_target_exact() -> None:
    env = SensorNoise(SleighEnv(), std=0.1)
    first, info = env.reset(seed=4, options={"u_target": 1.2})
    second, _ = env.reset(seed=4, options={"u_target": 1.2})
    np.testing.assert_array_equal(first, second)
    assert first[3] == np.float32(1.2)
    assert not np.array_equal(first[:3], info["exact_observation"][:3])
    per_name = SensorNoise(SleighEnv(), std={"omega": 0.2})
    np.testing.assert_array_equal(per_name.std, [0.0, 0.2, 0.0, 0.0])
    with pytest.raises(ParameterError, match="unknown observation"):
        SensorNoise(SleighEnv(), std={"v": 0.1})
    with pytest.raises(ParameterError, match="4 deviations"):
        SensorNoise(SleighEnv(), std=[0.1, 0.2])


def test_action_latency_delays_by_k_steps() -> None:
    env = ActionLatency(SleighEnv(), steps=2)
    env.reset(seed=0)
    applied = []
    for action in (0.1, 0.2, 0.3, 0.4):
        *_, info = env.step(np.array([action], dtype=np.float32))
        applied.append(info["applied_action"][0])
    np.testing.assert_allclose(applied, [0.0, 0.0, 0.1, 0.2], rtol=1e-6)
    env.reset(seed=0)  # the FIFO is cleared
    *_, info = env.step(np.array([0.9], dtype=np.float32))
    assert info["applied_action"] == [0.0]
    with pytest.raises(ParameterError, match=r"latency\.steps"):
        ActionLatency(SleighEnv(), steps=-1)
    with pytest.raises(ParameterError, match="finite"):
        env.step(np.array([np.nan], dtype=np.float32))


def test_body_randomization_resamples_at_reset() -> None:
    env = BodyRandomization(SwimmerEnv(**SMALL), mass=(0.5, 1.5), damping=(1.0, 1.0))
    nominal = SwimmerParams()
    _, info = env.reset(seed=1)
    _, again = env.reset(seed=1)
    assert info["body_mass"] == again["body_mass"]
    masses = {env.reset()[1]["body_mass"] for _ in range(5)}
    assert len(masses) == 5
    assert all(0.5 * nominal.mass <= m <= 1.5 * nominal.mass for m in masses)
    assert info["body_damping_v"] == nominal.damping_v
    swimmer = env.unwrapped.backend.swimmers[0]
    assert swimmer.params.mass == env.params.mass
    assert swimmer._mass_diagonal[0] == env.params.mass
    with pytest.raises(ParameterError, match=r"randomize\.inertia"):
        BodyRandomization(SleighEnv(), inertia=(0.0, 1.0))
    with pytest.raises(ParameterError, match="unknown wrapper"):
        apply_wrappers(SleighEnv(), {"blur": {}})


def _still_swimmer(**settings: object) -> SwimmerEnv:
    return SwimmerEnv(episode_seconds=2.0, panels=24, **settings)  # type: ignore[arg-type]


def test_current_a_body_at_the_waters_velocity_drifts_with_it() -> None:
    env = _still_swimmer(current=(0.3, 0.1))
    _, info = env.reset(seed=0)
    for _ in range(10):
        observation, *_, info = env.step(np.array([0.0], dtype=np.float32))
    assert observation[0] == 0.0
    assert info["v"] == 0.0
    assert info["x"] == pytest.approx(0.3 * 1.0, rel=1e-12)
    assert info["y"] == pytest.approx(0.1 * 1.0, rel=1e-12)
    assert (info["current_x"], info["current_y"]) == (0.3, 0.1)


@pytest.mark.parametrize("backend", ["sleigh", "swimmer"])
def test_current_pushes_a_body_at_rest_over_ground(backend: str) -> None:
    current = 0.4
    make = SleighEnv if backend == "sleigh" else _still_swimmer
    env = make(current=(current, 0.0))
    # At rest over ground, heading along the current: u through the water is -U.
    observation, info = env.reset(seed=0, options={"initial_state": [-current, 0, 0, 0, 0]})
    assert observation[0] == pytest.approx(-current)
    for _ in range(20):
        observation, *_, info = env.step(np.array([0.0], dtype=np.float32))
    # Dissipation acts on the speed through the water: it decays, so the body, which
    # moves at U + u over ground, is pushed along the current.
    assert -current < observation[0] < 0.0
    assert info["x"] > 0.0
    still = make()
    still.reset(seed=0, options={"initial_state": [-current, 0, 0, 0, 0]})
    for _ in range(20):
        reference, *_, still_info = still.step(np.array([0.0], dtype=np.float32))
    np.testing.assert_allclose(observation[:2], reference[:2], rtol=1e-12)  # Galilean
    assert info["x"] == pytest.approx(still_info["x"] + current * 2.0, rel=1e-9)


def test_current_validation_and_slow_variation() -> None:
    varying = Current((0.2, 0.0), speed_amplitude=0.5, direction_amplitude=0.3, period=20.0)
    np.testing.assert_allclose(varying.at(5.0), 0.3 * np.array([np.cos(0.3), np.sin(0.3)]))
    # Simpson's rule over a step against a fine sum.
    fine = np.linspace(0.0, 0.1, 1001)
    velocities = np.array([varying.at(t) for t in fine])
    np.testing.assert_allclose(
        varying.displacement(0.0, 0.1), np.trapezoid(velocities, fine, axis=0), rtol=1e-6
    )
    env = SleighEnv(current={"velocity": [0.2, 0.0], "speed_amplitude": 0.5, "period": 20.0})
    env.reset(seed=0)
    env.step(np.array([0.0], dtype=np.float32))
    for bad, match in (
        ({"velocity": [0.1]}, "current.velocity"),
        ({"speed_amplitude": 1.0}, "speed_amplitude"),
        ({"period": 0.0}, "current.period"),
        ({"gust": 1.0}, "unknown current setting"),
        ("fast", "current must be"),
    ):
        with pytest.raises(ParameterError, match=match):
            SleighEnv(current=bad)


def test_swimmer_make_vec_and_attribute_api() -> None:
    envs = gymnasium.make_vec(
        "kutta/Swimmer-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        observations=EXTRAS,
        **SMALL,
    )
    assert isinstance(envs.unwrapped, SwimmerVectorEnv)
    assert envs.single_observation_space.shape == (5,)
    observations, infos = envs.reset(seed=3)
    assert envs.observation_space.contains(observations)
    actions = np.array([[0.5], [2.0]], dtype=np.float32)
    observations, rewards, terminated, truncated, infos = envs.step(actions)
    assert envs.observation_space.contains(observations)
    np.testing.assert_array_equal(infos["action_clipped"], [False, True])
    assert rewards.shape == (2,)
    assert terminated.shape == truncated.shape == (2,)


@pytest.mark.parametrize("backend", ["Sleigh", "Swimmer"])
def test_call_get_attr_set_attr_on_the_batched_envs(backend: str) -> None:
    settings = {} if backend == "Sleigh" else SMALL
    envs = gymnasium.make_vec(
        f"kutta/{backend}-v0", num_envs=3, vectorization_mode="vector_entry_point", **settings
    )
    # The README's curriculum example.
    assert envs.call("set_u_target_range", 0.6, 1.6) == (None, None, None)
    assert envs.get_attr("u_target_range") == ((0.6, 1.6),) * 3
    observations, _ = envs.reset(seed=1)
    assert np.all((observations[:, 3] >= 0.6) & (observations[:, 3] <= 1.6))
    envs.set_attr("u_target_range", [(0.2, 0.3)] * 3)
    assert envs.call("u_target_range") == ((0.2, 0.3),) * 3
    envs.set_attr("u_target_range", np.array([0.4, 0.5]))  # one value for all
    assert envs.get_attr("u_target_range") == ((0.4, 0.5),) * 3
    with pytest.raises(ParameterError, match="share 'u_target_range'"):
        envs.set_attr("u_target_range", [(0.1, 0.2), (0.3, 0.4), (0.1, 0.2)])
    with pytest.raises(ParameterError, match="3 values"):
        envs.set_attr("u_target_range", (0.6, 1.6))
    with pytest.raises(ParameterError, match="low <= high"):
        envs.call("set_u_target_range", 3.0, 2.0)
    with pytest.raises(ParameterError, match="no public attribute"):
        envs.get_attr("_runner")
