"""Damaged checkpoints are refused with the file named; a replaced one is never missing."""

from __future__ import annotations

import io
import json
import os
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from kutta.agents.buffer import ReplayBuffer
from kutta.agents.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from kutta.agents.networks import Actor, Critic
from kutta.errors import ParameterError


def _checkpoint(seed: int = 0) -> Checkpoint:
    actor, critic = Actor(), Critic()
    actor.initialise(np.random.default_rng(seed))
    critic.initialise(np.random.default_rng(seed + 1))
    buffer = ReplayBuffer(8)
    states = np.ones((2, 4), np.float32)
    buffer.add(states, np.ones((2, 1)), np.ones(2), states, np.zeros(2, bool))
    networks = {"actor": actor.numpy_state(), "critic": critic.numpy_state()}
    return Checkpoint(networks, {"iteration": seed}, buffer=buffer)


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _random_bytes(path: Path) -> None:
    path.write_bytes(np.random.default_rng(0).bytes(4000))


def _object_array(path: Path) -> None:
    buffer = io.BytesIO()
    np.savez(buffer, **{"actor.body.0.weight": np.array([{"a": 1}], dtype=object)})
    path.write_bytes(buffer.getvalue())


def _wrong_shape(path: Path) -> None:
    with np.load(path) as data:
        arrays = {key: data[key] for key in data.files}
    key = next(k for k in arrays if k.startswith("actor."))
    arrays[key] = np.zeros((3, 3))
    np.savez(path, **arrays)


def _bad_json(path: Path) -> None:
    path.write_text('{"iteration": ')


def _json_list(path: Path) -> None:
    path.write_text("[1, 2]")


def _buffer_wrong_shape(path: Path) -> None:
    with np.load(path) as data:
        arrays = {key: data[key] for key in data.files}
    arrays["states"] = np.zeros((2, 7), np.float32)
    with zipfile.ZipFile(path, "w") as archive:
        for key, value in arrays.items():
            stream = io.BytesIO()
            np.save(stream, value)
            archive.writestr(f"{key}.npy", stream.getvalue())


DAMAGE: dict[str, tuple[str, Callable[[Path], None], str]] = {
    "truncated weights": ("weights.npz", _truncate, "weights.npz is damaged or truncated"),
    "random bytes as weights": ("weights.npz", _random_bytes, "weights.npz is not"),
    "object array in weights": ("weights.npz", _object_array, "object or pickled data"),
    "wrong-shape weights": ("weights.npz", _wrong_shape, "must be a float array of shape"),
    "truncated buffer": ("buffer.npz", _truncate, "buffer.npz is damaged or truncated"),
    "wrong-shape buffer": ("buffer.npz", _buffer_wrong_shape, "buffer.npz does not fit"),
    "broken state JSON": ("state.json", _bad_json, "cannot read the checkpoint state"),
    "state JSON not an object": ("state.json", _json_list, "must hold a JSON object"),
}


@pytest.mark.parametrize("case", list(DAMAGE))
def test_damaged_checkpoint_files_are_refused_naming_the_file(case: str, tmp_path: Path) -> None:
    name, damage, message = DAMAGE[case]
    directory = save_checkpoint(tmp_path / "best", _checkpoint())
    damage(directory / name)
    with pytest.raises(ParameterError, match=message) as refused:
        load_checkpoint(directory)
    assert name in str(refused.value)


def test_replacing_a_checkpoint_is_one_rename_and_a_failed_switch_keeps_the_old_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "best"
    save_checkpoint(target, _checkpoint(1))
    assert load_checkpoint(target).state["iteration"] == 1
    real_replace = os.replace

    def killed_at_the_switch(source: object, destination: object) -> None:
        if Path(str(destination)) == target:
            raise KeyboardInterrupt  # the process dies here
        real_replace(source, destination)  # type: ignore[arg-type]

    monkeypatch.setattr(os, "replace", killed_at_the_switch)
    with pytest.raises(KeyboardInterrupt):
        save_checkpoint(target, _checkpoint(2))
    monkeypatch.setattr(os, "replace", real_replace)
    assert load_checkpoint(target).state["iteration"] == 1  # the old one, whole
    save_checkpoint(target, _checkpoint(3))  # the next save cleans up what the kill left
    assert load_checkpoint(target).state["iteration"] == 3
    assert list(tmp_path.glob(".best*")) == [target.resolve()]


def test_a_checkpoint_of_the_earlier_layout_is_replaced_by_the_linked_one(tmp_path: Path) -> None:
    target = tmp_path / "final"
    save_checkpoint(tmp_path / "elsewhere", _checkpoint(4))
    os.replace((tmp_path / "elsewhere").resolve(), target)  # a plain directory, as before
    (tmp_path / "elsewhere").unlink()
    assert json.loads((target / "state.json").read_text())["iteration"] == 4
    save_checkpoint(target, _checkpoint(5))
    assert target.is_symlink()
    assert load_checkpoint(target).state["iteration"] == 5
    assert list(tmp_path.glob(".final*")) == [target.resolve()]


def test_resume_after_a_damaged_latest_pointer_continues_from_the_newest_checkpoint(
    tmp_path: Path,
) -> None:
    import dataclasses

    from kutta.agents.config import load_config
    from kutta.agents.trainer import train

    config = dataclasses.replace(
        load_config("surrogate-dpg-random-init"),
        iterations=2,
        trajectories_per_iteration=1,
        updates_per_iteration=1,
        checkpoint_every=1,
        evaluate_every=0,
        tensorboard=False,
        progress_bar=False,
        environment=dataclasses.replace(
            load_config("surrogate-dpg").environment, episode_seconds=2.0
        ),
        dpg=dataclasses.replace(load_config("surrogate-dpg").dpg, sample_size=16),
    )
    run = tmp_path / "run"
    train(config, run)
    (run / "checkpoints" / "latest.json").write_text("{broken")
    result = train(dataclasses.replace(config, iterations=3), run, resume=True)
    assert result.iterations == 3
    rows = (run / "metrics.csv").read_text().splitlines()
    assert len(rows) == 1 + 3  # the two earlier iterations kept, one more
