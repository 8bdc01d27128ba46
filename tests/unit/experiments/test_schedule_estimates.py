"""The cost estimates that order a reproduction's training runs, longest first."""

from __future__ import annotations

from pathlib import Path

import pytest

from kutta.errors import ParameterError
from kutta.experiments import stages
from kutta.experiments.budgets import FULL
from kutta.experiments.context import Context
from kutta.experiments.training_jobs import chain_seconds, estimated_seconds
from kutta.parallel.executors import InProcessExecutor

#: Wall seconds of the runs of the paper-budget reproduction of 2026-12-17 (two side by side):
#: the estimates must put them in this order, so the short fine-tuning runs fill the end.
MEASURED = {"direct": (450.0, 613.0), "surrogate": (520.0, 578.0), "transfer": (340.0, 366.0)}
#: How far an estimate may be from the measured range: it only orders the runs.
FACTOR = 1.5


def test_full_budget_runs_are_estimated_in_the_order_they_took(tmp_path: Path) -> None:
    context = Context(tmp_path, FULL, InProcessExecutor(), lambda _: None)
    surrogate = stages._surrogate_jobs(context)
    swimmer, _ = stages._swimmer_jobs(context)
    cost = {name: estimated_seconds(job.config) for name, job in {**surrogate, **swimmer}.items()}
    kind = {
        name: "direct"
        if name.startswith("direct")
        else "transfer"
        if "transfer" in name
        else "surrogate"
        for name in cost
    }
    by_kind = {k: [c for n, c in cost.items() if kind[n] == k] for k in MEASURED}
    assert min(by_kind["direct"]) > max(by_kind["surrogate"])
    assert min(by_kind["surrogate"]) > max(by_kind["transfer"])
    for name, estimate in cost.items():
        low, high = MEASURED[kind[name]]
        assert low / FACTOR <= estimate <= high * FACTOR, (name, estimate)


def test_a_job_that_others_wait_for_counts_their_chain() -> None:
    # 0 -> 2 -> 3 (job 2 needs 0, job 3 needs 2); job 1 stands alone.
    chain = chain_seconds([5.0, 6.0, 2.0, 1.0], [[], [], [0], [2]])
    assert chain == [8.0, 6.0, 3.0, 1.0]
    assert chain_seconds([1.0, 2.0], None) == [1.0, 2.0]
    with pytest.raises(ParameterError, match="form a cycle"):
        chain_seconds([1.0, 1.0], [[1], [0]])


def test_the_surrogate_runs_that_fine_tuning_waits_for_go_first(tmp_path: Path) -> None:
    context = Context(tmp_path, FULL, InProcessExecutor(), lambda _: None)
    jobs = {**stages._surrogate_jobs(context), **stages._swimmer_jobs(context)[0]}
    needs = stages._swimmer_jobs(context)[1]
    names = list(jobs)
    after = [[names.index(needs[n])] if n in needs else [] for n in names]
    own = [estimated_seconds(job.config) for job in jobs.values()]
    chain = dict(zip(names, chain_seconds(own, after), strict=True))
    waited_for = {needs[n] for n in needs}
    assert min(chain[n] for n in waited_for) > max(
        chain[n] for n in names if n not in waited_for and not n.startswith("transfer")
    )
