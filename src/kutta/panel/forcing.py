"""A free swimmer forced by tau = A sin(f t) from rest: the limit-cycle runs of Fig. 2b and 3."""

from __future__ import annotations

import time as clock
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from kutta import checks
from kutta.errors import ParameterError
from kutta.panel.geometry import Contour
from kutta.panel.swimmer import Swimmer, SwimmerParams


@dataclass(frozen=True)
class ForcedRun:
    """A swimmer trajectory under tau = A sin(f t), held per control step, from rest.

    Attributes: t (T + 1,) [s]; u, v, omega, x, y, theta (T + 1,); tau (T,) torque held
    over each step; force (T, 2) body-frame fluid force and moment (T,) at the end of
    each step; bound_circulation (T,); wake_positions (M, 2), wake_circulations (M,) at
    the end; snapshot_times (S,), snapshot_sizes (S,), snapshot_positions (sum M_s, 2),
    snapshot_circulations (sum M_s,): wake snapshots; wall_seconds; iterations (Newton
    iterations in all); steps.
    """

    t: np.ndarray
    u: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    tau: np.ndarray
    force: np.ndarray
    moment: np.ndarray
    bound_circulation: np.ndarray
    wake_positions: np.ndarray
    wake_circulations: np.ndarray
    snapshot_times: np.ndarray
    snapshot_sizes: np.ndarray
    snapshot_positions: np.ndarray
    snapshot_circulations: np.ndarray
    wall_seconds: float
    iterations: int
    steps: int


def simulate_forced(
    params: SwimmerParams | None,
    amplitude: float,
    duration: float,
    control_dt: float = 0.1,
    substeps: int = 1,
    geometry: Contour | None = None,
    frequency: float = 1.0,
    snapshot_every: int = 0,
    swimmer: Swimmer | None = None,
    progress: bool = False,
) -> ForcedRun:
    """Swim from rest under tau = amplitude sin(frequency t), held per control step.

    Args:
        params, geometry, control_dt, substeps: as for :class:`Swimmer` (ignored when a
            ready ``swimmer`` is passed; it is reset).
        amplitude: A [torque]; frequency: f [rad/s]; duration: [s], a whole number of
            control steps.
        snapshot_every: keep a wake snapshot every this many control steps (0: none).
        progress: show a tqdm progress bar.
    """
    amp = checks.finite("amplitude", amplitude)
    freq = checks.finite("frequency", frequency)
    sim = swimmer or Swimmer(params, geometry, control_dt, substeps)
    sim.reset()
    steps = round(checks.positive("duration", duration) / sim.control_dt)
    if steps < 1:
        raise ParameterError(f"duration must be at least one control step, got {duration!r}")
    states = np.zeros((steps + 1, 7))
    tau = amp * np.sin(freq * sim.control_dt * np.arange(steps))
    force, moment, bound = np.zeros((steps, 2)), np.zeros(steps), np.zeros(steps)
    snap_t: list[float] = []
    snap_p: list[np.ndarray] = []
    snap_g: list[np.ndarray] = []
    iterator: Iterable[int] = range(steps)
    if progress:
        from tqdm import tqdm

        iterator = tqdm(range(steps), desc="swim", unit="step", leave=False)
    start = clock.perf_counter()
    start_iterations = sim.iterations
    for k in iterator:
        sim.step(float(tau[k]))
        states[k + 1] = (sim.time, sim.u, sim.v, sim.omega, sim.x, sim.y, sim.theta)
        force[k], moment[k], bound[k] = sim.force_body, sim.moment, sim.bound_circulation
        if snapshot_every and (k + 1) % snapshot_every == 0:
            snap_t.append(sim.time)
            snap_p.append(sim.wake_positions)
            snap_g.append(sim.wake_circulations)
    wall = clock.perf_counter() - start
    cols = states.T
    return ForcedRun(
        t=cols[0],
        u=cols[1],
        v=cols[2],
        omega=cols[3],
        x=cols[4],
        y=cols[5],
        theta=cols[6],
        tau=tau,
        force=force,
        moment=moment,
        bound_circulation=bound,
        wake_positions=sim.wake_positions,
        wake_circulations=sim.wake_circulations,
        snapshot_times=np.array(snap_t),
        snapshot_sizes=np.array([len(g) for g in snap_g], dtype=np.int64),
        snapshot_positions=np.concatenate(snap_p) if snap_p else np.zeros((0, 2)),
        snapshot_circulations=np.concatenate(snap_g) if snap_g else np.zeros(0),
        wall_seconds=wall,
        iterations=sim.iterations - start_iterations,
        steps=steps,
    )
