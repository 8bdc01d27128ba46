"""`kutta track` end to end on a tiny checkpoint, and its refusals of bad input."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from kutta.agents.checkpoint import Checkpoint, save_checkpoint
from kutta.agents.networks import Actor
from kutta.cli import app
from kutta.experiments.track_checkpoint import IDEAL_COLUMNS, TRAJECTORY_COLUMNS

runner = CliRunner()
#: 20 s of tracking at dt 0.1 on the sleigh: 200 steps, well under a second each.
SHORT = ["--backend", "sleigh", "--max-seconds", "20", "--speeds", "0:1.0,10:1.5"]
WRITTEN = {
    "trajectory.npz",
    "trajectory.csv",
    "path.csv",
    "tracking.png",
    "metrics.json",
    "metrics.csv",
}


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A checkpoint holding a Glorot-initialised actor (what a pre-training run writes)."""
    actor = Actor()
    actor.initialise(np.random.default_rng(0))
    directory = tmp_path_factory.mktemp("ckpt") / "best"
    save_checkpoint(directory, Checkpoint({"actor": actor.numpy_state()}, {"stage": "test"}))
    return directory


def _csv_path(directory: Path) -> Path:
    file = directory / "zigzag.csv"
    file.write_text("x,y\n0,0\n20,5\n40,-5\n60,0\n")
    return file


@pytest.mark.parametrize("name", ["line", "sinusoid", "circle", "square", "figure-eight", "csv"])
def test_track_writes_trajectory_figure_and_metrics(
    checkpoint: Path, tmp_path: Path, name: str
) -> None:
    path = str(_csv_path(tmp_path)) if name == "csv" else name
    out = tmp_path / "out"
    result = runner.invoke(
        app, ["track", str(checkpoint), "--path", path, "--out", str(out), *SHORT, "--json"]
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["path"] == ("zigzag" if name == "csv" else name)
    assert {p.name for p in out.iterdir()} == WRITTEN
    assert report == json.loads((out / "metrics.json").read_text())
    metrics = report["metrics"]
    assert metrics["duration"] == pytest.approx(20.0)
    assert 0.0 <= metrics["fraction_completed"] < 0.5  # an untrained actor barely moves
    assert metrics["sight_horizon"] == 10.0
    assert metrics["progress_window"] == 10.0
    with np.load(out / "trajectory.npz", allow_pickle=False) as data:
        ideal = {f"ideal_{column}" for column in IDEAL_COLUMNS}
        assert set(TRAJECTORY_COLUMNS) | {"reference_path"} | ideal == set(data.files)
        # The ideal pursuer runs at the schedule's speeds: it is far ahead of the untrained
        # actor, and its cross-track distance is the floor reported beside the actor's.
        assert metrics["ideal_mean_cross_track"] == pytest.approx(
            float(np.mean(data["ideal_cross_track"]))
        )
        assert metrics["ideal_fraction_completed"] > metrics["fraction_completed"]
        assert metrics["mean_progress_speed"] == pytest.approx(
            float(np.mean(data["progress_speed"]))
        )
        assert data["t"].shape == (200,)
        started = data["t"] - 0.1  # row k holds the reference in force during step k
        np.testing.assert_allclose(data["u_reference"][started < 10.0 - 1e-9], 1.0)
        np.testing.assert_allclose(data["u_reference"][started > 10.0 - 1e-9], 1.5)
        # The applied torque is the attenuated raw output, tau = tau_m tanh(a / tau_m), to
        # the float32 precision of the env action.
        expected = 4.0 * np.tanh(data["raw_action"] / 4.0)
        np.testing.assert_allclose(data["torque"], expected, rtol=1e-6, atol=1e-7)
        assert metrics["mean_cross_track"] == pytest.approx(float(np.mean(data["cross_track"])))
    rows = (out / "trajectory.csv").read_text().splitlines()
    assert rows[0] == ",".join(TRAJECTORY_COLUMNS)
    assert len(rows) == 201
    assert (out / "tracking.png").stat().st_size > 10_000
    header, values = (out / "metrics.csv").read_text().splitlines()
    assert header.split(",")[0] == "path"
    assert sorted(header.split(",")[1:]) == sorted(metrics)
    assert float(values.split(",")[header.split(",").index("sight_horizon")]) == 10.0


def test_text_summary_without_json(checkpoint: Path, tmp_path: Path) -> None:
    result = runner.invoke(
        app, ["track", str(checkpoint), "--out", str(tmp_path / "o"), *SHORT, "--max-seconds", "2"]
    )
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith("line on sleigh (d = 10 BL): mean cross-track")
    assert "ideal pursuer 0.00" in result.stdout  # the floor on a straight line
    assert "along the path" in result.stdout


#: A sight horizon, a progress window, a speed gain and a heading gain other than the defaults.
CHANGED = [
    *("--sight-horizon", "6", "--progress-window", "4", "--speed-gain", "0.1"),
    *("--heading-gain", "0.05", "--json"),
]


def test_the_sight_horizon_and_progress_window_are_reported(
    checkpoint: Path, tmp_path: Path
) -> None:
    out = tmp_path / "o"
    result = runner.invoke(
        app,
        ["track", str(checkpoint), "--path", "square", "--out", str(out), *SHORT, *CHANGED],
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["metrics"]["sight_horizon"] == 6.0
    assert report["metrics"]["progress_window"] == 4.0
    assert report["progress_window"] == 4.0
    assert report["speed_gain"] == report["metrics"]["speed_gain"] == 0.1
    assert "mean_speed_boost" in report["metrics"]
    assert report["heading_gain"] == report["metrics"]["heading_gain"] == 0.05
    assert "mean_heading_trim" in report["metrics"]


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--path", "spiral"], "--path 'spiral' is neither a built-in path nor a file"),
        (["--speeds", "0:1.0,fast"], "--speeds '0:1.0,fast': speed schedule item 'fast'"),
        (["--speeds", "5:1.0"], "must start at time 0"),
        (["--speeds", "0:20"], "u_target must lie within \\[0, 10.0\\]"),
        (["--path", "BAD_CSV"], "line 3, column 2 \\(y\\) is 'abc', not a number"),
        (["--backend", "fluid"], "--backend must be one of swimmer, sleigh"),
        (["--sight-horizon", "0"], "--sight-horizon must be > 0"),
        (["--progress-window", "0"], "--progress-window must be > 0"),
        (["--progress-window", "0.1"], "--progress-window must be at least two control"),
        (["--speed-gain", "-1"], "--speed-gain must be >= 0"),
        (["--heading-gain", "-1"], "--heading-gain must be >= 0"),
        (["--path", "octagon"], "allowed: line, sinusoid, circle, square, figure-eight"),
        (["--checkpoint-missing"], "does not exist"),
    ],
)
def test_bad_input_is_refused_and_nothing_is_written(
    checkpoint: Path, tmp_path: Path, arguments: list[str], message: str
) -> None:
    bad_csv = tmp_path / "bad.csv"
    bad_csv.write_text("x,y\n0,0\n1,abc\n")
    source = str(tmp_path / "missing") if arguments == ["--checkpoint-missing"] else str(checkpoint)
    arguments = [
        str(bad_csv) if a == "BAD_CSV" else a for a in arguments if a != "--checkpoint-missing"
    ]
    out = tmp_path / "out"
    result = runner.invoke(
        app,
        [
            "track",
            source,
            "--out",
            str(out),
            "--backend",
            "sleigh",
            "--max-seconds",
            "5",
            *arguments,
        ],
    )
    assert result.exit_code == 2, result.output
    assert "kutta: error:" in result.stderr
    assert re.search(message, result.stderr), result.stderr
    assert not out.exists()
