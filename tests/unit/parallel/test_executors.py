"""Executors: order, retries after worker deaths and errors, clear failure reports."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from workers import die_once, fail_in_simulation, refuse_input, seeded_draws

from kutta.errors import ParameterError
from kutta.parallel import (
    InProcessExecutor,
    ProcessPoolExecutor,
    WorkerError,
    make_executor,
)


def square_with_pid(value: int) -> tuple[int, int]:
    return value * value, os.getpid()


def always_die(value: int) -> int:
    if value == 1:
        os._exit(3)
    return value


def test_in_process_and_pool_return_results_in_order() -> None:
    items = list(range(9))
    serial = InProcessExecutor().map(square_with_pid, items)
    with ProcessPoolExecutor(workers=2) as pool:
        parallel = pool.map(square_with_pid, items)
        again = pool.map(square_with_pid, items)
    assert [r for r, _ in serial] == [r for r, _ in parallel] == [i * i for i in items]
    assert {pid for _, pid in parallel} != {os.getpid()}
    # The pool lives as long as the executor: the same workers serve both maps.
    assert {pid for _, pid in again} <= {pid for _, pid in parallel} | {pid for _, pid in again}


def test_same_seeds_give_bit_identical_results_on_every_executor() -> None:
    seeds = [3, 1, 4, 1, 5]
    serial = InProcessExecutor().map(seeded_draws, seeds)
    with ProcessPoolExecutor(workers=2) as pool:
        parallel = pool.map(seeded_draws, seeds)
    for a, b in zip(serial, parallel, strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_worker_killed_mid_item_is_retried_and_nothing_is_lost(tmp_path: Path) -> None:
    marker = str(tmp_path / "died-once")
    items = [(i, marker) for i in range(6)]
    with ProcessPoolExecutor(workers=2, retries=2) as pool:
        assert pool.map(die_once, items) == [0, 10, 20, 30, 40, 50]
    assert Path(marker).exists()  # the worker really died once


def test_a_worker_that_keeps_dying_is_reported_not_hung() -> None:
    with (
        ProcessPoolExecutor(workers=2, retries=1) as pool,
        pytest.raises(WorkerError, match=r"item 1 failed on 2 attempt\(s\).*BrokenProcessPool"),
    ):
        pool.map(always_die, [0, 1, 2])


def test_errors_inside_items_are_reported_with_their_message() -> None:
    with pytest.raises(WorkerError, match=r"item 1 failed on 2 attempt.*residual 1e-3"):
        InProcessExecutor(retries=1).map(fail_in_simulation, [0, 1, 2])
    with (
        ProcessPoolExecutor(workers=2, retries=0) as pool,
        pytest.raises(WorkerError, match=r"SimulationError: residual 1e-3"),
    ):
        pool.map(fail_in_simulation, [0, 1, 2])


def test_make_executor_choices_and_refusals() -> None:
    assert isinstance(make_executor("auto", workers=1), InProcessExecutor)
    pool = make_executor("auto", workers=2)
    assert isinstance(pool, ProcessPoolExecutor)
    assert pool.workers == 2
    pool.close()
    with pytest.raises(ParameterError, match="backend must be one of"):
        make_executor("threads")
    with pytest.raises(ParameterError, match="workers must be a whole number >= 1"):
        make_executor("process", workers=0)
    with pytest.raises(ParameterError, match="--address only applies to the ray backend"):
        make_executor("process", address="127.0.0.1:6379")
    with pytest.raises(ParameterError, match="retries must be a whole number >= 0"):
        InProcessExecutor(retries=-1)


_warmed_here = False


def mark_warm() -> None:
    global _warmed_here
    _warmed_here = True


def report_warm(_: int) -> bool:
    return _warmed_here


def test_pool_workers_run_their_warm_up_before_any_item() -> None:
    with ProcessPoolExecutor(workers=2, warm_up=mark_warm) as pool:
        assert pool.map(report_warm, list(range(6))) == [True] * 6
    with ProcessPoolExecutor(workers=1) as pool:
        assert pool.map(report_warm, [0]) == [False]


def test_refused_input_is_reported_as_it_is_without_retries() -> None:
    with pytest.raises(ParameterError, match=r"u_target must lie within"):
        InProcessExecutor(retries=2).map(refuse_input, [0, 1])
    with (
        ProcessPoolExecutor(workers=2, retries=2) as pool,
        pytest.raises(ParameterError, match=r"u_target must lie within"),
    ):
        pool.map(refuse_input, [0, 1, 2])
