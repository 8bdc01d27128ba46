"""``kutta export``: ONNX, TorchScript and C against the float64 policy, and bad input.

Each agreement test runs on the paper's four-input layout (a random actor, the shipped
policy) and on a five-input one (u, omega, theta_e, u_t, v).
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import kutta
from kutta.agents.checkpoint import Checkpoint, save_checkpoint
from kutta.agents.networks import Actor
from kutta.agents.policy_record import policy_record
from kutta.cli import app
from kutta.envs.spec import EnvironmentSpec
from kutta.envs.task import observation_bounds
from kutta.export import export_policy

ROOT = Path(__file__).resolve().parents[3]
SHIPPED = ROOT / "policies" / "quick-low-speed"
#: Observations drawn uniformly in the observation box.
SAMPLES = 10_000
#: Largest |torque difference| an export may show, as a fraction of tau_m.
TOLERANCE = 1e-4
#: The five-input layout: the paper's four and the sway speed.
FIVE = ("u", "omega", "theta_e", "u_t", "v")
#: Per component, the envelope a body reaches (a few BL/s, rad/s).
NEAR = {"u": (-1.0, 3.0), "omega": (-3.0, 3.0), "theta_e": (-np.pi, np.pi), "u_t": (0.0, 2.0)}
NEAR["v"] = (-1.0, 1.0)


def _checkpoint(directory: Path, observations: tuple[str, ...] | None = None) -> Path:
    """A random actor (weights scaled up, so the box's corners saturate the output) with a
    recorded environment of tau_m = 3, the paper's layout or ``observations``."""
    layout = {} if observations is None else {"observations": observations}
    spec = EnvironmentSpec.sleigh("high-speed", torque_limit=3.0, **layout)
    actor = Actor(len(spec.task.observations))
    actor.initialise(np.random.default_rng(11))
    state = {k: 2.0 * v for k, v in actor.numpy_state().items()}
    save_checkpoint(directory, Checkpoint({"actor": state}, {"policy": policy_record(spec)}))
    return directory


@pytest.fixture(
    scope="module",
    params=["random", "shipped", "five-inputs"],
    ids=["random-actor", "shipped-policy", "five-input-actor"],
)
def checkpoint(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    if request.param == "shipped":
        if not SHIPPED.is_dir():
            pytest.skip(f"no shipped policy at {SHIPPED}")
        return SHIPPED
    layout = FIVE if request.param == "five-inputs" else None
    return _checkpoint(tmp_path_factory.mktemp("export") / "best", layout)


def _observations(names: tuple[str, ...]) -> np.ndarray:
    """Half uniform in the observation box of ``names``, half in the envelope a body reaches."""
    rng = np.random.default_rng(2024)
    low, high = (bound.astype(np.float64) for bound in observation_bounds(names))
    wide = rng.uniform(low, high, size=(SAMPLES // 2, len(names)))
    near_low, near_high = zip(*(NEAR[name] for name in names), strict=True)
    near = rng.uniform(near_low, near_high, (SAMPLES // 2, len(names)))
    return np.concatenate([wide, near]).astype(np.float32).astype(np.float64)


def _report(name: str, difference: float, limit: float) -> None:
    print(f"{name}: max |torque difference| {difference:.3g} = {difference / limit:.3g} tau_m")


@pytest.mark.parametrize("format_name", ["onnx", "torchscript"])
def test_an_export_agrees_with_the_float64_policy(
    checkpoint: Path, tmp_path: Path, format_name: str
) -> None:
    if format_name == "onnx":
        pytest.importorskip("onnx", reason="the ONNX export needs onnx (kutta[export])")
        pytest.importorskip("onnxruntime", reason="ONNX checks need onnxruntime (kutta[export])")
    policy = kutta.Policy.load(checkpoint)
    suffix = {"onnx": ".onnx", "torchscript": ".pt"}[format_name]
    (out,) = export_policy(policy, format_name, tmp_path / f"policy{suffix}")
    exported = kutta.Policy.load(out)
    assert exported.observation_fields == policy.observation_fields
    observations = _observations(policy.observation_fields)
    difference = float(np.max(np.abs(exported.torque(observations) - policy.torque(observations))))
    _report(f"{format_name} {checkpoint.name}", difference, policy.torque_limit)
    assert difference <= TOLERANCE * policy.torque_limit
    assert (exported.torque_limit, exported.dt) == (policy.torque_limit, policy.dt)
    assert exported.environment == policy.environment
    actions = exported(observations)
    np.testing.assert_allclose(actions, exported.torque(observations) / policy.torque_limit)
    assert exported(observations[0]).shape == (1,)


def test_torchscript_runs_without_kutta(checkpoint: Path, tmp_path: Path) -> None:
    policy = kutta.Policy.load(checkpoint)
    (out,) = export_policy(policy, "torchscript", tmp_path / "policy.pt")
    row = [1.0, 0.0, 0.1, 1.0, -0.2][: len(policy.observation_fields)]
    script = (
        "import sys, warnings, torch\n"
        "warnings.simplefilter('ignore', DeprecationWarning)\n"
        f"m = torch.jit.load({str(out)!r})\n"
        f"t = m(torch.tensor([{row!r}]))\n"
        "assert 'kutta' not in sys.modules, 'kutta was imported'\n"
        "print(float(t[0, 0]))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, cwd=tmp_path
    )
    expected = float(policy.torque(row)[0])
    assert float(done.stdout) == pytest.approx(expected, abs=TOLERANCE * policy.torque_limit)


def _compiler() -> str:
    for name in ("cc", "gcc", "clang"):
        if shutil.which(name):
            return name
    pytest.skip("no C compiler (cc, gcc or clang) on PATH: the C export is not compiled")


def test_the_c_export_compiles_and_agrees(checkpoint: Path, tmp_path: Path) -> None:
    compiler = _compiler()
    policy = kutta.Policy.load(checkpoint)
    source, header = export_policy(policy, "c", tmp_path / "kutta_policy.c")
    assert header == tmp_path / "kutta_policy.h"
    library = tmp_path / "libkutta_policy.so"
    flags = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-O2", "-shared", "-fPIC"]
    subprocess.run(
        [compiler, *flags, str(source), "-o", str(library), "-lm"],
        check=True,
        capture_output=True,
    )
    function = ctypes.CDLL(str(library)).kutta_policy
    function.argtypes = [ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_float)]
    function.restype = ctypes.c_int
    size = len(policy.observation_fields)
    observations = _observations(policy.observation_fields)
    torques = np.empty(SAMPLES)
    obs, torque = (ctypes.c_float * size)(), ctypes.c_float()
    for row, values in enumerate(observations):
        obs[:] = values.tolist()
        assert function(obs, ctypes.byref(torque)) == 0
        torques[row] = torque.value
    difference = float(np.max(np.abs(torques - policy.torque(observations)[:, 0])))
    _report(f"c {checkpoint.name}", difference, policy.torque_limit)
    assert difference <= TOLERANCE * policy.torque_limit
    obs[:] = [1.0, float("nan"), 0.0, 1.0, 0.0][:size]
    assert function(obs, ctypes.byref(torque)) == -2
    assert torque.value == 0.0
    obs[:] = [*([0.5] * (size - 1)), float("inf")]  # the last input is checked too
    assert function(obs, ctypes.byref(torque)) == -2
    assert function(None, ctypes.byref(torque)) == -1
    text = header.read_text()
    assert "int kutta_policy(const float obs[KUTTA_POLICY_INPUTS], float *torque);" in text
    assert f"#define KUTTA_POLICY_INPUTS {size}\n" in text
    for index, name in enumerate(policy.observation_fields):
        assert f" * obs[{index}] = {name} " in text
    assert "#define KUTTA_POLICY_DT 1.e-01f" in text


def _export(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(app, ["export", *args])
    return result.exit_code, result.output


def test_the_command_refuses_bad_input_and_writes_nothing(tmp_path: Path) -> None:
    checkpoint = _checkpoint(tmp_path / "best")
    (tmp_path / "empty").mkdir()
    cases = [
        (["--format", "tflite", "--out", str(tmp_path / "p.onnx")], "--format must be one of"),
        (["--format", "onnx", "--out", str(tmp_path / "no" / "p.onnx")], "does not exist"),
        (["--format", "c", "--out", str(tmp_path / "p.onnx")], "a c export is a .c file"),
        (["--format", "onnx", "--out", str(tmp_path / "dir.onnx")], "is a directory"),
    ]
    (tmp_path / "dir.onnx").mkdir()
    before = sorted(tmp_path.iterdir())
    for args, message in cases:
        code, output = _export(str(checkpoint), *args)
        assert code == 2, output
        assert message in output
        assert output.count("\n") == 1
    code, output = _export(
        str(tmp_path / "nothing"), "--format", "c", "--out", str(tmp_path / "p.c")
    )
    assert code == 2
    assert "is not a checkpoint directory" in output
    code, output = _export(str(tmp_path / "empty"), "--format", "c", "--out", str(tmp_path / "p.c"))
    assert code == 2
    assert "not a kutta checkpoint" in output
    assert sorted(tmp_path.iterdir()) == before
    assert list((tmp_path / "empty").iterdir()) == []


def test_the_command_writes_the_c_pair(tmp_path: Path) -> None:
    checkpoint = _checkpoint(tmp_path / "best")
    code, output = _export(str(checkpoint), "--format", "c", "--out", str(tmp_path / "p.c"))
    assert code == 0, output
    assert (tmp_path / "p.c").is_file()
    assert (tmp_path / "p.h").is_file()
    assert '#include "p.h"' in (tmp_path / "p.c").read_text()
