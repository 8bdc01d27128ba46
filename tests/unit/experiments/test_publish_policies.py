"""`kutta publish-policies`: a reproduction's best checkpoints as plain policy folders."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from kutta.cli import app
from kutta.errors import ParameterError
from kutta.experiments.publish import FILES, publish_policies
from kutta.policy import Policy

ROOT = Path(__file__).resolve().parents[3]
SHIPPED = ROOT / "policies" / "quick-low-speed"


def _reproduction(out: Path, names: dict[str, str]) -> Path:
    """A reproduction folder whose runs ``{stage: run}`` hold the shipped checkpoint as
    their ``best`` (a relative link to a hidden folder, as the trainer writes it)."""
    for run, stage in names.items():
        folder = out / stage / run / "checkpoints"
        shutil.copytree(SHIPPED, folder / ".best.abc")
        (folder / "best").symlink_to(".best.abc")
    return out


def test_the_published_runs_are_copied_whole_and_load_as_checkpoints(tmp_path: Path) -> None:
    out = _reproduction(
        tmp_path / "repro",
        {
            "low-pretrain-s0": "surrogate",
            "low-random-s0": "surrogate",  # not published: the random-init comparison
            "transfer-low-s0": "swimmer",
            "improved-transfer-low-s1": "improved",
        },
    )
    to = tmp_path / "policies"
    result = CliRunner().invoke(app, ["publish-policies", str(out), "--to", str(to)])
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["policies"] == [
        "low-pretrain-s0",
        "transfer-low-s0",
        "improved-transfer-low-s1",
    ]
    for name in ("low-pretrain-s0", "transfer-low-s0", "improved-transfer-low-s1"):
        folder = to / name
        assert sorted(p.name for p in folder.iterdir()) == sorted(FILES)
        assert not folder.is_symlink()
        for file in FILES:
            assert (folder / file).read_bytes() == (SHIPPED / file).read_bytes()
        policy, shipped = Policy.load(folder), Policy.load(SHIPPED)
        observation = np.array([0.5, 0.1, -0.2, 1.0])
        assert policy.torque(observation) == shipped.torque(observation)
    assert not (to / "low-random-s0").exists()
    index = json.loads((to / "index.json").read_text())
    entry = index["policies"][1]
    assert entry["source"] == "swimmer/transfer-low-s0/checkpoints/best"
    assert entry["reward"]["speed_squared"] == 1.0
    readme = (to / "README.md").read_text()
    assert "| `improved-transfer-low-s1` |" in readme
    assert not list(to.glob(".*"))  # no half-written folder left beside them


def test_a_second_publication_replaces_each_folder(tmp_path: Path) -> None:
    out = _reproduction(tmp_path / "repro", {"transfer-low-s0": "swimmer"})
    to = tmp_path / "policies"
    (to / "transfer-low-s0").mkdir(parents=True)
    (to / "transfer-low-s0" / "stale.txt").write_text("old")
    publish_policies(out, to)
    assert sorted(p.name for p in (to / "transfer-low-s0").iterdir()) == sorted(FILES)


def test_nothing_to_publish_and_a_damaged_checkpoint_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="holds no trained run"):
        publish_policies(tmp_path, tmp_path / "to")
    out = _reproduction(tmp_path / "repro", {"direct-s0": "swimmer"})
    best = out / "swimmer" / "direct-s0" / "checkpoints" / ".best.abc" / "weights.npz"
    best.write_bytes(best.read_bytes()[:100])
    with pytest.raises(ParameterError, match=r"weights\.npz"):
        publish_policies(out, tmp_path / "to")
    assert not (tmp_path / "to" / "direct-s0").exists()
    result = CliRunner().invoke(app, ["publish-policies", str(tmp_path / "missing")])
    assert result.exit_code != 0
    assert "is not a folder" in result.output
    (tmp_path / "a-file").write_text("not a folder")
    result = CliRunner().invoke(
        app, ["publish-policies", str(out), "--to", str(tmp_path / "a-file")]
    )
    assert result.exit_code != 0
    assert "--to" in result.output
    assert (tmp_path / "a-file").read_text() == "not a folder"
