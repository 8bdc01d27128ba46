"""SIGKILL of `kutta train` and `kutta reproduce` running a process pool leaves no process."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

KUTTA = [sys.executable, "-m", "kutta"]


def _group_members(group: int) -> set[int]:
    """Pids of live (not zombie) processes in process group ``group``."""
    members = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        state, process_group = fields[0], int(fields[2])
        if process_group == group and state != "Z":
            members.add(int(entry.name))
    return members


def _kill_when_pool_works(arguments: list[str], tmp_path: Path, started: str) -> set[int]:
    """Start kutta in its own process group; SIGKILL it once its pool has done work.

    ``started`` is a glob (under ``tmp_path``) of a ``metrics.csv`` that gets a row only
    after the workers ran items, so they are past their start-up. Returns the processes of
    the group still alive 5 s after the kill.
    """
    process = subprocess.Popen(
        KUTTA + arguments,
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    group = process.pid
    deadline = time.monotonic() + 300.0
    while time.monotonic() < deadline:
        assert process.poll() is None, "kutta ended before it was killed"
        if any(_rows(path) >= 1 for path in tmp_path.glob(started)):
            break
        time.sleep(0.2)
    assert len(_group_members(group)) >= 4, "no pool (parent, resource tracker, 2 workers)"
    process.send_signal(signal.SIGKILL)
    process.wait()
    time.sleep(5.0)
    return _group_members(group)


def _rows(path: Path) -> int:
    try:
        return max(0, path.read_text().count("\n") - 1)
    except OSError:
        return 0


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads the process table from /proc")
def test_sigkill_of_train_with_a_pool_leaves_no_process(tmp_path: Path) -> None:
    survivors = _kill_when_pool_works(
        [
            "train",
            "direct-swimmer",
            "--out",
            "run",
            "--no-progress",
            "--executor",
            "process",
            "--workers",
            "2",
            "--set",
            "iterations=12",
            "--set",
            "trajectories_per_iteration=4",
            "--set",
            "environment.episode_seconds=50",
        ],
        tmp_path,
        "run/metrics.csv",
    )
    assert not survivors, f"processes {sorted(survivors)} outlived the killed kutta train"


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads the process table from /proc")
def test_sigkill_of_reproduce_with_a_pool_leaves_no_process(tmp_path: Path) -> None:
    survivors = _kill_when_pool_works(
        ["reproduce", "--quick", "--out", "repro", "--no-progress", "--executor", "process"],
        tmp_path,
        "repro/surrogate/*/metrics.csv",
    )
    assert not survivors, f"processes {sorted(survivors)} outlived the killed kutta reproduce"
