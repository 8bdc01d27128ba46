"""Scheduled maps: dependencies respected, longest first, cycles refused, no orphans."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from workers import log_start_and_finish

from kutta.errors import ParameterError
from kutta.parallel import InProcessExecutor, ProcessPoolExecutor, Schedule


def _events(log: Path) -> list[tuple[str, int]]:
    return [(word, int(i)) for word, i in (line.split() for line in log.read_text().splitlines())]


def test_schedule_hands_out_longest_ready_first_and_releases_dependents() -> None:
    schedule = Schedule(4, after=[[], [], [0], []], cost=[1.0, 5.0, 9.0, 5.0])
    assert schedule.pop() == 1  # 2 is the costliest but waits for 0; 1 and 3 tie: lower index
    assert schedule.pop() == 3
    assert schedule.pop() == 0
    assert not schedule.has_ready()
    schedule.finish(0)
    assert schedule.pop() == 2
    for index in (1, 3, 2):
        schedule.finish(index)
    assert schedule.finished


@pytest.mark.parametrize(
    ("after", "message"),
    [([[1], [0]], "cycle"), ([[0]], "not other items"), ([[5]], "not other items")],
)
def test_schedule_refuses_cycles_and_unknown_items(after: list[list[int]], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        Schedule(len(after), after=after)


def test_in_process_map_runs_in_schedule_order(tmp_path: Path) -> None:
    log = tmp_path / "log"
    items = [(i, str(log), 0.0) for i in range(4)]
    done: list[int] = []
    results = InProcessExecutor().map_scheduled(
        log_start_and_finish,
        items,
        after=[[], [], [3], []],
        cost=[1.0, 2.0, 9.0, 0.5],
        on_done=lambda i, _: done.append(i),
    )
    assert results == [0, 1, 2, 3]  # results in the items' order
    assert done == [1, 0, 3, 2]
    assert [i for word, i in _events(log) if word == "start"] == done


def test_pool_starts_dependents_only_after_their_inputs_and_keeps_workers_busy(
    tmp_path: Path,
) -> None:
    log = tmp_path / "log"
    # 0 is long; 1 -> 2 -> 3 is a chain of short items that must run while 0 does.
    # The long item outlasts the chain by far, so the order holds on a loaded machine too.
    items = [(0, str(log), 3.0), (1, str(log), 0.05), (2, str(log), 0.05), (3, str(log), 0.05)]
    with ProcessPoolExecutor(workers=2) as pool:
        results = pool.map_scheduled(
            log_start_and_finish, items, after=[[], [], [1], [2]], cost=[3.0, 1.0, 1.0, 1.0]
        )
    assert results == [0, 1, 2, 3]
    events = _events(log)
    position = {event: k for k, event in enumerate(events)}
    for before, later in ((1, 2), (2, 3)):
        assert position[("end", before)] < position[("start", later)]
    assert events[-1] == ("end", 0)  # the chain ran beside the long item, not after it


def test_pool_workers_exit_when_their_parent_is_killed(tmp_path: Path) -> None:
    script = textwrap.dedent(
        f"""
        import sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from workers import sleep_and_report_pid
        from kutta.parallel import ProcessPoolExecutor
        pool = ProcessPoolExecutor(workers=2)
        print(*pool.map(sleep_and_report_pid, [0.0, 0.0]), flush=True)
        pool.map(sleep_and_report_pid, [600.0, 600.0])
        """
    )
    parent = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert parent.stdout is not None
    workers = [int(pid) for pid in parent.stdout.readline().split()]
    assert len(workers) >= 1
    time.sleep(0.5)  # the long items have started
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    parent.stdout.close()
    deadline = time.monotonic() + 10.0
    alive = set(workers)
    while alive and time.monotonic() < deadline:
        alive = {pid for pid in alive if _running(pid)}
        time.sleep(0.1)
    assert not alive, f"workers {sorted(alive)} outlived their killed parent"


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    status = Path(f"/proc/{pid}/stat")
    return not (status.exists() and status.read_text().split()[2] == "Z")


def test_a_killed_resource_tracker_gives_no_tracebacks() -> None:
    script = textwrap.dedent(
        f"""
        import os, signal, sys, time
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from multiprocessing import resource_tracker
        from workers import seeded_draws
        from kutta.parallel import ProcessPoolExecutor
        pool = ProcessPoolExecutor(workers=2)
        first = pool.map(seeded_draws, [1, 2, 3])
        os.kill(resource_tracker._resource_tracker._pid, signal.SIGKILL)
        time.sleep(0.3)
        again = pool.map(seeded_draws, [1, 2, 3])
        pool.close()
        print(all((a == b).all() for a, b in zip(first, again)))
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=True
    )
    assert done.stdout.strip() == "True"  # results unaffected
    assert "Traceback" not in done.stderr, done.stderr
    assert "KeyError" not in done.stderr, done.stderr
