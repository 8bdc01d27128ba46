"""``kutta dataset`` and ``kutta fit`` end to end on sleigh data."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from kutta.cli import app
from kutta.identify import load_dataset
from kutta.sleigh import SleighParams, resolve_params

#: A fit of noise-free sleigh data made by the same step recovers the preset (issue: 1e-6).
RECOVERY_RTOL = 1e-6
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

runner = CliRunner()


def _dataset(path: Path, preset: str, amplitude: float, duration: float = 30.0) -> None:
    result = runner.invoke(
        app,
        [
            "dataset",
            "--backend",
            "sleigh",
            "--params",
            preset,
            "--amplitude",
            str(amplitude),
            "--duration",
            str(duration),
            "--out",
            str(path),
        ],
    )
    assert result.exit_code == 0, result.output


@pytest.fixture(scope="module")
def data_files(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    folder = tmp_path_factory.mktemp("data")
    low, high = folder / "low.npz", folder / "high.npz"
    _dataset(low, "low-speed", 1.0)
    _dataset(high, "high-speed", 1.2)
    return low, high


def test_dataset_writes_a_described_file(data_files: tuple[Path, Path]) -> None:
    data = load_dataset(data_files[1])
    assert len(data) == 300
    assert data.metadata.backend == "sleigh"
    assert data.metadata.amplitude == 1.2
    assert data.metadata.parameters == SleighParams.high_speed().as_dict()
    assert data.metadata.command.startswith("kutta dataset --backend sleigh --amplitude 1.2")
    assert "--params high-speed" in data.metadata.command


def test_fit_writes_params_json_and_figures(data_files: tuple[Path, Path], tmp_path: Path) -> None:
    out = tmp_path / "fit"
    result = runner.invoke(app, ["fit", str(data_files[1]), "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    printed = json.loads(result.stdout)
    assert set(printed["fits"][0]) == {"dataset", "params", "residual", "u0"}
    assert printed["fits"][0]["u0"]["error"] < RECOVERY_RTOL
    fitted = SleighParams.from_toml(out / "params.toml")
    assert resolve_params(str(out / "params.toml")) == fitted  # what kutta/Sleigh-v0 accepts
    for name, value in SleighParams.high_speed().as_dict().items():
        assert getattr(fitted, name) == pytest.approx(value, rel=RECOVERY_RTOL)
    summary = json.loads((out / "fit.json").read_text())
    assert summary["method"] == "step"
    assert summary["fits"][0]["metadata"]["amplitude"] == 1.2
    for figure in ("fig3a.png", "fig3b.png"):
        assert (out / figure).read_bytes().startswith(PNG_SIGNATURE)


def test_fit_of_two_amplitudes_writes_both_parameter_files(
    data_files: tuple[Path, Path], tmp_path: Path
) -> None:
    result = runner.invoke(app, ["fit", *map(str, data_files), "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "u0 error" in result.stdout
    low = SleighParams.from_toml(tmp_path / "params.toml")
    high = SleighParams.from_toml(tmp_path / "params-2.toml")
    assert low.mass == pytest.approx(SleighParams.low_speed().mass, rel=RECOVERY_RTOL)
    assert high.mass == pytest.approx(SleighParams.high_speed().mass, rel=RECOVERY_RTOL)
    assert len(json.loads((tmp_path / "fit.json").read_text())["fits"]) == 2


def test_fit_euler_method_reports_c_w_as_zero(
    data_files: tuple[Path, Path], tmp_path: Path
) -> None:
    result = runner.invoke(
        app, ["fit", str(data_files[1]), "--out", str(tmp_path), "--method", "euler", "--json"]
    )
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["fits"][0]["params"]["damping_omega"] == 0.0


def test_refused_fit_writes_nothing(tmp_path: Path) -> None:
    zero = tmp_path / "zero.npz"
    _dataset(zero, "low-speed", 0.0)
    out = tmp_path / "out"
    result = runner.invoke(app, ["fit", str(zero), "--out", str(out)])
    assert result.exit_code == 2
    assert "torque is constant" in result.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["dataset", "--backend", "boat", "--out", "x.npz"], "--backend must be one of"),
        (["dataset", "--backend", "sleigh", "--duration", "-1", "--out", "x.npz"], "--duration"),
        (["fit", "missing.npz", "--out", "o"], "does not exist"),
        (["fit", "a.npz", "--out", "o", "--method", "rk45"], "--method must be one of"),
    ],
)
def test_bad_input_is_a_one_line_error(
    arguments: list[str], message: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, arguments)
    assert result.exit_code == 2
    assert message in result.stderr
    assert list(tmp_path.iterdir()) == []
