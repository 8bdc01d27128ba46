"""Seconds per 1000 DPG updates of another checkout, for before/after comparisons.

Run ``.venv/bin/python benchmarks/ab_updates.py TREE [UPDATES]`` alternately with TREE an
old checkout (``git worktree add --detach /tmp/old COMMIT``) and this one: the tree's own
``src`` and ``benchmarks/bench_dpg.py`` are imported, so each run measures that tree's code
with the same harness. Prints float32 and float64.
"""

from __future__ import annotations

import sys

if __name__ == "__main__":
    tree = sys.argv[1] if len(sys.argv) > 1 else "."
    updates = int(sys.argv[2]) if len(sys.argv) > 2 else 100
    sys.path[:0] = [f"{tree}/src", f"{tree}/benchmarks"]
    import torch

    import bench_dpg
    from kutta.agents.networks import Actor, Critic

    torch.manual_seed(0)
    actor, critic = Actor(), Critic()
    for precision in ("float32", "float64"):
        seconds = bench_dpg.bench_updates(actor, critic, updates, precision)
        print(f"{tree} {precision}: {seconds:.2f} s per 1000 updates", flush=True)
