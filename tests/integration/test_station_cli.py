"""`kutta station` end to end on a tiny checkpoint, and its refusals of bad input."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from kutta.agents.checkpoint import Checkpoint, save_checkpoint
from kutta.agents.networks import Actor
from kutta.cli import app
from kutta.experiments.station_checkpoint import STATION_COLUMNS

runner = CliRunner()
#: 20 s of station keeping at dt 0.1 on the sleigh: 200 steps.
SHORT = ["--backend", "sleigh", "--max-seconds", "20", "--transient", "5"]
WRITTEN = {"trajectory.npz", "trajectory.csv", "station.png", "metrics.json", "metrics.csv"}


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A checkpoint holding a Glorot-initialised actor (what a pre-training run writes)."""
    actor = Actor()
    actor.initialise(np.random.default_rng(0))
    directory = tmp_path_factory.mktemp("ckpt") / "best"
    save_checkpoint(directory, Checkpoint({"actor": actor.numpy_state()}, {"stage": "test"}))
    return directory


#: A station 10 BL from the start (beyond the near radius), heading +y.
STATION = ["--point", "8,6", "--heading", "90"]


def test_station_writes_trajectory_figure_and_metrics(checkpoint: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    result = runner.invoke(
        app,
        ["station", str(checkpoint), "--out", str(out), *SHORT, *STATION, "--json"],
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert {p.name for p in out.iterdir()} == WRITTEN
    assert report == json.loads((out / "metrics.json").read_text())
    assert report["station"]["point"] == [8.0, 6.0]
    assert report["station"]["heading"] == pytest.approx(math.pi / 2)
    metrics = report["metrics"]
    with np.load(out / "trajectory.npz", allow_pickle=False) as data:
        assert set(STATION_COLUMNS) <= set(data.files)
        assert data["t"].shape == (200,)
        late = data["t"] >= 5.0
        distance = np.hypot(data["x"] - 8.0, data["y"] - 6.0)
        np.testing.assert_allclose(data["distance"], distance)
        assert metrics["mean_distance"] == pytest.approx(float(np.mean(distance[late])))
        error = np.abs(data["heading_error"][late])
        assert metrics["mean_abs_heading_error"] == pytest.approx(float(np.mean(error)))
        # Row k's targets come from the pose before step k (the start, at rest at the
        # origin, for row 0): beyond the near radius of 5 BL, the bearing of the point and
        # u_ref = min(1, 0.1 r).
        x = np.concatenate(([0.0], data["x"][:-1]))
        y = np.concatenate(([0.0], data["y"][:-1]))
        before = np.hypot(8.0 - x, 6.0 - y)
        far = before > 5.0
        assert far[0]  # 10 BL at the start
        np.testing.assert_allclose(data["u_reference"][far], np.minimum(1.0, 0.1 * before[far]))
        bearing = np.arctan2(6.0 - y[far], 8.0 - x[far])
        np.testing.assert_allclose(data["theta_target"][far], bearing, atol=1e-12)
        np.testing.assert_allclose(data["theta_target"][~far], math.pi / 2, atol=1e-12)
    assert metrics["ideal_mean_distance"] < metrics["mean_distance"]
    assert (out / "station.png").stat().st_size > 10_000


@pytest.mark.slow
def test_text_summary_without_json(checkpoint: Path, tmp_path: Path) -> None:
    result = runner.invoke(app, ["station", str(checkpoint), "--out", str(tmp_path / "o"), *SHORT])
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith("station on sleigh after 5 s: mean distance")


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--point", "1"], "--point '1' must be two numbers X,Y"),
        (["--point", "x,1"], "--point x must be a real number"),
        (["--heading", "nan"], "--heading must be finite"),
        (["--gain", "0"], "--gain must be > 0"),
        (["--max-speed", "12"], "--max-speed must be at most 10.0"),
        (["--near-radius", "-1"], "--near-radius must be >= 0"),
        (["--transient", "20"], r"--transient \(20.0 s\) must be shorter than the run"),
        (["--max-seconds", "0"], "--max-seconds must be > 0"),
        (["--backend", "fluid"], "--backend must be one of swimmer, sleigh"),
    ],
)
def test_bad_input_is_refused_and_nothing_is_written(
    checkpoint: Path, tmp_path: Path, arguments: list[str], message: str
) -> None:
    out = tmp_path / "out"
    result = runner.invoke(app, ["station", str(checkpoint), "--out", str(out), *SHORT, *arguments])
    assert result.exit_code == 2, result.output
    assert "kutta: error:" in result.stderr
    assert re.search(message, result.stderr), result.stderr
    assert not out.exists()


def test_a_missing_checkpoint_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "out"
    result = runner.invoke(app, ["station", str(tmp_path / "none"), "--out", str(out), *SHORT])
    assert result.exit_code == 2
    assert "does not exist" in result.stderr
    assert not out.exists()
