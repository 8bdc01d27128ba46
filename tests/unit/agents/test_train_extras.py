"""``kutta train`` with observation extras and wrappers: tiny runs, their checkpoints and
policies on the recorded environment, pre-training's target, and the refusals."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

import kutta
from kutta.agents import trainer
from kutta.agents.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from kutta.agents.config import config_to_toml, load_config
from kutta.agents.networks import Actor
from kutta.agents.policy_record import policy_record
from kutta.cli import app
from kutta.envs.spec import EnvironmentSpec
from kutta.experiments.evaluation import evaluate_policy
from kutta.experiments.policy_environment import choose_environment

FIVE = ["u", "omega", "theta_e", "u_t", "v"]
#: What every run here shares: two iterations of short episodes, few updates.
COMMON = """\
iterations = 2
updates_per_iteration = 2
checkpoint_every = 1
tensorboard = false
progress_bar = false

[dpg]
sample_size = 40

[init]
actor = "random"
"""
#: The sleigh with the five-input layout and every wrapper.
SLEIGH = f"""\
trajectories_per_iteration = 3
evaluate_every = 1
evaluation_targets = [1.0]
{COMMON}
[environment]
backend = "sleigh"
episode_seconds = 5.0
observations = {json.dumps(FIVE)}
wrappers = {{noise = {{std = 0.02}}, latency = {{steps = 2}}, randomize = {{mass = [0.8, 1.2]}}}}
"""
#: The swimmer (a small foil, one-second episodes) with the five-input layout.
SWIMMER = f"""\
trajectories_per_iteration = 1
evaluate_every = 0
{COMMON}
[environment]
backend = "swimmer"
episode_seconds = 1.0
observations = {json.dumps(FIVE)}

[environment.swimmer]
panels = 24
"""


def _train(tmp_path: Path, stage: str, text: str, *sets: str) -> tuple[int, str, Path]:
    config, run = tmp_path / f"{stage}.toml", tmp_path / stage
    config.write_text(text)
    arguments = ["train", stage, "--config", str(config), "--out", str(run), "--no-progress"]
    for item in sets:
        arguments += ["--set", item]
    result = CliRunner().invoke(app, arguments)
    return result.exit_code, result.output, run


def _step_on_the_recorded_environment(policy: kutta.Policy, steps: int = 5) -> np.ndarray:
    """A few steps of ``policy`` on the environment its checkpoint records."""
    assert policy.environment is not None
    env = policy.environment.with_seconds(1.0).make_env()
    observation, _ = env.reset(seed=0, options={"u_target": 1.0})
    for _ in range(steps):
        observation, reward, *_ = env.step(policy(observation))
        assert np.isfinite(reward)
    env.close()
    return np.asarray(observation)


def test_a_swimmer_run_with_five_inputs(tmp_path: Path) -> None:
    code, output, run = _train(tmp_path, "direct-swimmer", SWIMMER)
    assert code == 0, output
    policy = kutta.Policy.load(run / "checkpoints" / "best")
    assert policy.observation_fields == tuple(FIVE)
    assert policy.observation_units == ("BL/s", "rad/s", "rad", "BL/s", "BL/s")
    assert policy.actor is not None
    assert policy.actor["layers.0.weight"].shape == (40, 5)
    latest = load_checkpoint(run / "checkpoints" / "iteration-000002")
    assert latest.networks["critic"]["layers.0.weight"].shape == (40, 6)
    assert latest.buffer is not None
    assert latest.buffer.states.shape[1] == 5
    assert latest.state["policy"]["layer_sizes"][0] == 5
    observation = _step_on_the_recorded_environment(policy)
    assert observation.shape == (5,)
    # the recorded environment is the swimmer of the run, v observed
    assert policy.environment is not None
    assert policy.environment.backend == "swimmer"
    assert policy.environment.panels == 24


def test_a_sleigh_run_with_noise_latency_and_randomised_bodies(tmp_path: Path) -> None:
    code, output, run = _train(tmp_path, "surrogate-dpg", SLEIGH)
    assert code == 0, output
    resolved = load_config("surrogate-dpg", run / "config.toml")
    assert resolved.environment.wrappers == {
        "randomize": {"mass": [0.8, 1.2], "inertia": [0.9, 1.1], "damping": [0.8, 1.2]},
        "latency": {"steps": 2},
        "noise": {"std": 0.02},
    }
    assert load_config("surrogate-dpg", None, []).environment.wrappers == {}
    policy = kutta.Policy.load(run / "checkpoints" / "best")
    assert policy.environment == resolved.environment.spec()
    entry = load_checkpoint(run / "checkpoints" / "final").state["policy"]
    assert entry["environment"]["wrappers"] == resolved.environment.wrappers
    assert entry["observation"] == FIVE
    _step_on_the_recorded_environment(policy)
    buffer = load_checkpoint(run / "checkpoints" / "iteration-000002").buffer
    assert buffer is not None
    assert (len(buffer), buffer.state_size) == (2 * 3 * 50, 5)
    report = evaluate_policy(run / "checkpoints" / "best", None, [1.0], seconds=10.0, transient=5.0)
    assert report.environment is not None
    assert report.environment["observations"] == FIVE
    assert report.environment["wrappers"] == resolved.environment.wrappers
    # resuming with one more iteration takes the run's own config and buffer
    resumed = CliRunner().invoke(
        app,
        [
            "train",
            "surrogate-dpg",
            "--out",
            str(run),
            "--resume",
            "--no-progress",
            "--set",
            "iterations=3",
        ],
    )
    assert resumed.exit_code == 0, resumed.output
    assert json.loads(resumed.stdout)["iterations"] == 3


def test_the_same_seed_gives_the_same_disturbed_run(tmp_path: Path) -> None:
    sets = [
        "iterations=2",
        "trajectories_per_iteration=2",
        "updates_per_iteration=1",
        "dpg.sample_size=30",
        "environment.episode_seconds=3.0",
        "evaluate_every=0",
        "init.actor=random",
        "tensorboard=false",
        "progress_bar=false",
        f"environment.observations={json.dumps(FIVE)}",
        "environment.wrappers.noise.std=0.05",
        "environment.wrappers.latency=1",
        "environment.wrappers.randomize.damping=[0.5, 1.5]",
    ]
    config = load_config("surrogate-dpg", None, sets)
    assert load_config("surrogate-dpg", None, []) != config
    first = trainer.train(config, tmp_path / "first")
    second = trainer.train(config, tmp_path / "second")
    assert first.best_reward == second.best_reward
    a = load_checkpoint(tmp_path / "first" / "checkpoints" / "final").networks["actor"]
    b = load_checkpoint(tmp_path / "second" / "checkpoints" / "final").networks["actor"]
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    clean = trainer.train(load_config("surrogate-dpg", None, sets[:-3]), tmp_path / "clean")
    assert clean.best_reward != first.best_reward  # the disturbances change the run


def _pretrain_report(tmp_path: Path, name: str, *sets: str) -> dict[str, Any]:
    base = [
        "pretrain.evaluation_seconds=100.0",
        "pretrain.evaluation_window=50.0",
        "tensorboard=false",
        "progress_bar=false",
        *sets,
    ]
    result = trainer.train(load_config("pretrain", None, base), tmp_path / name)
    assert result.pretrain is not None
    return result.pretrain


def test_pre_training_fits_the_law_whatever_the_layout_and_leaves_the_wrappers_out(
    tmp_path: Path,
) -> None:
    paper = _pretrain_report(tmp_path, "paper")
    five = _pretrain_report(
        tmp_path,
        "five",
        f"environment.observations={json.dumps(FIVE)}",
        "environment.wrappers.noise.std=0.5",
        "environment.wrappers.latency=3",
    )
    # eq. (12) reads theta_e alone: its run does not depend on the layout, and it runs
    # without the noise and the latency
    assert five["law_limit_cycle"] == paper["law_limit_cycle"]
    assert np.isfinite(five["fit_loss"])
    actor = load_checkpoint(tmp_path / "five" / "checkpoints" / "final").networks["actor"]
    assert actor["layers.0.weight"].shape == (40, 5)


def test_an_old_four_input_checkpoint_still_loads_and_refuses_a_five_input_run(
    tmp_path: Path,
) -> None:
    old = tmp_path / "old"
    actor = Actor()
    actor.initialise(np.random.default_rng(0))
    save_checkpoint(old, Checkpoint({"actor": actor.numpy_state()}, {"iteration": 1}))
    assert kutta.Policy.load(old).observation_fields == ("u", "omega", "theta_e", "u_t")
    code, output, run = _train(
        tmp_path,
        "surrogate-dpg",
        SLEIGH.replace('actor = "random"', f'actor = "checkpoint"\ncheckpoint = "{old}"'),
    )
    assert code == 2
    assert "init.checkpoint" in output
    assert "holds networks of the observation ['u', 'omega', 'theta_e', 'u_t']" in output
    assert not run.exists()


def _five_input_checkpoint(directory: Path) -> Path:
    spec = EnvironmentSpec.sleigh(observations=tuple(FIVE))
    actor = Actor(5)
    actor.initialise(np.random.default_rng(1))
    save_checkpoint(
        directory, Checkpoint({"actor": actor.numpy_state()}, {"policy": policy_record(spec)})
    )
    return directory


REFUSED = [
    (
        'observations = ["u", "force_x"]',
        r"\[environment\] observations \['force_x'\] need the swimmer",
    ),
    ('observations = ["u", "w"]', r"environment\.observations: unknown observation\(s\) \['w'\]"),
    ("wrappers = {randomise = {}}", r"environment\.wrappers: unknown wrapper\(s\) \['randomise'\]"),
    ("wrappers = {latency = -1}", r"environment\.wrappers\.latency\.steps must be a whole number"),
    ("wrappers = {noise = {std = {force_y = 0.1}}}", r"wrappers\.noise\.std: unknown observation"),
    ("wrappers = {noise = {sigma = 0.1}}", r"unknown wrappers\.noise setting\(s\) sigma"),
    ("wrappers = {randomize = {mass = [0.0, 1.0]}}", r"wrappers\.randomize\.mass must be a range"),
]


@pytest.mark.parametrize(("line", "message"), REFUSED)
def test_bad_combinations_are_refused_naming_the_key(
    tmp_path: Path, line: str, message: str
) -> None:
    text = f'{COMMON}\n[environment]\nbackend = "sleigh"\n{line}\n'
    code, output, run = _train(tmp_path, "surrogate-dpg", text)
    assert code == 2, output
    assert output.count("\n") == 1
    assert re.search(message, output), output
    assert not run.exists()


def test_observations_given_twice_and_a_layout_the_backend_lacks_are_refused(
    tmp_path: Path,
) -> None:
    twice = SWIMMER.replace("panels = 24", 'panels = 24\nobservations = ["u", "omega"]')
    code, output, _ = _train(tmp_path, "direct-swimmer", twice)
    assert code == 2
    assert "observations is given twice" in output
    checkpoint = _five_input_checkpoint(tmp_path / "five")
    forces = EnvironmentSpec.swimmer(observations=("u", "force_x"))
    actor = Actor(2)
    save_checkpoint(
        tmp_path / "forces",
        Checkpoint({"actor": actor.numpy_state()}, {"policy": policy_record(forces)}),
    )
    result = CliRunner().invoke(
        app,
        ["evaluate", str(tmp_path / "forces"), "--backend", "sleigh", "--out", str(tmp_path / "e")],
    )
    assert result.exit_code == 2
    assert "--backend sleigh cannot run this policy: it observes ['force_x']" in result.output
    # the five-input sleigh policy runs on the swimmer with its layout
    chosen = choose_environment(kutta.Policy.load(checkpoint), 1.0, backend="swimmer")
    assert chosen.spec.task.observations == tuple(FIVE)
    assert config_to_toml(load_config("surrogate-dpg", None, [])).count("observations") == 1
