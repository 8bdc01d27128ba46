"""The order in which a scheduled map starts its items: dependencies, then longest first.

:meth:`kutta.parallel.executors.Executor.map_scheduled` runs items that may depend on
each other (a fine-tuning run needs its surrogate run's checkpoint). :class:`Schedule`
decides which item starts next: among the items whose dependencies have all finished,
the one with the largest estimated cost, ties broken by index. Longest-first keeps the
workers busy until the end: the short items fill the gaps the long ones leave.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable, Sequence
from typing import Any

from kutta.errors import ParameterError


class Schedule:
    """Ready items of a dependency graph, handed out longest first.

    Args:
        count: number of items, indexed ``0 .. count - 1``.
        after: ``after[i]`` holds the indices that must finish before item i starts
            (none when omitted).
        cost: ``cost[i]`` is item i's estimated cost, any unit (all equal when omitted).
        on_done: called with an item's index and result as it finishes.

    Raises:
        ParameterError: if the lengths differ, an index is out of range or the
            dependencies have a cycle.
    """

    def __init__(
        self,
        count: int,
        after: Sequence[Sequence[int]] | None = None,
        cost: Sequence[float] | None = None,
        on_done: Callable[[int, Any], None] | None = None,
    ) -> None:
        needs = [set(a) for a in after] if after is not None else [set() for _ in range(count)]
        costs = [float(c) for c in cost] if cost is not None else [0.0] * count
        if len(needs) != count or len(costs) != count:
            raise ParameterError(
                f"after and cost must have one entry per item ({count}), got "
                f"{len(needs)} and {len(costs)}"
            )
        for index, need in enumerate(needs):
            if any(not 0 <= j < count or j == index for j in need):
                raise ParameterError(f"item {index} depends on {sorted(need)}: not other items")
        self._cost = costs
        self._waiting = needs
        self._dependents: list[list[int]] = [[] for _ in range(count)]
        for index, need in enumerate(needs):
            for j in need:
                self._dependents[j].append(index)
        self._ready: list[tuple[float, int]] = []
        for index, need in enumerate(needs):
            if not need:
                heapq.heappush(self._ready, (-costs[index], index))
        self._unfinished = count
        self._results: dict[int, Any] = {}
        self._on_done = on_done
        _refuse_cycles(needs, self._dependents)

    @property
    def finished(self) -> bool:
        """True once every item has finished."""
        return self._unfinished == 0

    def has_ready(self) -> bool:
        """True if an item can start now."""
        return bool(self._ready)

    def pop(self) -> int:
        """The next item to start: the costliest ready one (lowest index among equals)."""
        return heapq.heappop(self._ready)[1]

    def requeue(self, index: int) -> None:
        """Put a started item back (its attempt failed and it will run again)."""
        heapq.heappush(self._ready, (-self._cost[index], index))

    def finish(self, index: int, result: Any = None) -> None:
        """Record that item ``index`` finished with ``result``; its dependents may start."""
        self._results[index] = result
        if self._on_done is not None:
            self._on_done(index, result)
        self._unfinished -= 1
        for dependent in self._dependents[index]:
            waiting = self._waiting[dependent]
            waiting.discard(index)
            if not waiting:
                heapq.heappush(self._ready, (-self._cost[dependent], dependent))

    def results(self) -> list[Any]:
        """Every item's result, in the items' order (once :attr:`finished`)."""
        return [self._results[i] for i in range(len(self._cost))]


def _refuse_cycles(needs: list[set[int]], dependents: list[list[int]]) -> None:
    """ParameterError if the dependency graph has a cycle (Kahn's algorithm)."""
    remaining = [len(n) for n in needs]
    free = [i for i, r in enumerate(remaining) if r == 0]
    seen = 0
    while free:
        index = free.pop()
        seen += 1
        for dependent in dependents[index]:
            remaining[dependent] -= 1
            if remaining[dependent] == 0:
                free.append(dependent)
    if seen != len(needs):
        stuck = [i for i, r in enumerate(remaining) if r > 0]
        raise ParameterError(f"the items' dependencies have a cycle (among items {stuck})")
