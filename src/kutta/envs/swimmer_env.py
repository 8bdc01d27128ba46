"""``kutta/Swimmer-v0``: the swimming task on the panel-method hydrofoil.

The same task as ``kutta/Sleigh-v0`` (observation, action, reward, options: the same task
code) over the free-swimming foil of :mod:`kutta.panel.swimmer`. The lateral velocity v
and the wake are not observed: the paper's partial observability.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from kutta import checks
from kutta.envs.swimming_env import SwimmingEnv
from kutta.envs.task import DEFAULT_TASK, TaskConfig
from kutta.errors import ParameterError
from kutta.panel import DEFAULT_PANELS
from kutta.panel.swimmer import FOILS, Swimmer, SwimmerParams, default_geometry


def resolve_swimmer_params(params: SwimmerParams | str | os.PathLike[str] | None) -> SwimmerParams:
    """Accept a :class:`SwimmerParams`, ``None`` (the defaults) or a TOML file's ``[swimmer]``."""
    if params is None:
        return SwimmerParams()
    if isinstance(params, SwimmerParams):
        return params
    if Path(params).suffix != ".toml":
        raise ParameterError(
            f"swimmer params must be a SwimmerParams, None or a .toml file, got {params!r}"
        )
    return SwimmerParams.from_toml(params)


class SwimmerBackend:
    """B free swimmers, each with its own wake, advanced one after the other."""

    def __init__(
        self,
        params: SwimmerParams,
        batch_size: int,
        dt: float,
        foil: str = "naca0018",
        panels: int = DEFAULT_PANELS,
        substeps: int = 1,
    ) -> None:
        if foil not in FOILS:
            raise ParameterError(f"foil must be one of {FOILS}, got {foil!r}")
        self.batch_size = checks.positive_int("batch_size", batch_size)
        self.dt = checks.positive("dt", dt)
        geometry = default_geometry(foil, checks.positive_int("panels", panels))
        self.swimmers = [
            Swimmer(params, geometry, control_dt=self.dt, substeps=substeps)
            for _ in range(self.batch_size)
        ]

    def reset(self, initial_states: np.ndarray) -> None:
        for swimmer, state in zip(self.swimmers, initial_states, strict=True):
            swimmer.reset(state)

    def step(self, torque: np.ndarray) -> None:
        for swimmer, tau in zip(self.swimmers, torque, strict=True):
            swimmer.step(float(tau))

    def kinematics(self) -> np.ndarray:
        return np.array([[s.u, s.omega, s.x, s.y, s.theta] for s in self.swimmers])

    def extras(self) -> dict[str, np.ndarray]:
        return {
            "v": np.array([s.v for s in self.swimmers]),
            "force_x_body": np.array([s.force_body[0] for s in self.swimmers]),
            "force_y_body": np.array([s.force_body[1] for s in self.swimmers]),
            "moment": np.array([s.moment for s in self.swimmers]),
            "bound_circulation": np.array([s.bound_circulation for s in self.swimmers]),
            "wake_size": np.array([len(s.wake_circulations) for s in self.swimmers]),
        }

    def outline(self, index: int) -> np.ndarray:
        return self.swimmers[index].outline_world()

    def wake(self, index: int) -> tuple[np.ndarray, np.ndarray] | None:
        swimmer = self.swimmers[index]
        return swimmer.wake_positions, swimmer.wake_circulations


class SwimmerEnv(SwimmingEnv):
    """Swim the panel-method hydrofoil at a target speed and heading.

    ## Description
    A rigid NACA 0018 (or Joukowski) foil of chord 1 BL, free in three degrees of freedom,
    driven by an internal rotor's torque, in an inviscid fluid simulated by an unsteady
    vortex panel method with a shed wake (:mod:`kutta.panel`).

    ## Action Space, Observation Space, Rewards, Starting State, Episode End
    As ``kutta/Sleigh-v0`` (:class:`~kutta.envs.sleigh_env.SleighEnv`): the same task code.
    Speeds are in BL/s. The lateral velocity v and the wake are not observed; ``info``
    adds v, the body-frame fluid force and moment, the bound circulation and the wake size.
    A reset clears the wake.

    ## Arguments
    ``params`` (a :class:`~kutta.panel.swimmer.SwimmerParams`, ``None`` for the defaults,
    or a ``.toml`` file with a ``[swimmer]`` table), ``foil`` (``"naca0018"`` or
    ``"joukowski"``), ``panels``, ``substeps`` (solver steps per control step),
    ``u_target_range``, ``dt``, ``episode_seconds``, ``torque_limit``, ``render_mode``.
    """

    def __init__(
        self,
        params: SwimmerParams | str | os.PathLike[str] | None = None,
        foil: str = "naca0018",
        panels: int = DEFAULT_PANELS,
        substeps: int = 1,
        u_target_range: tuple[float, float] = DEFAULT_TASK.u_target_range,
        dt: float = DEFAULT_TASK.dt,
        episode_seconds: float = DEFAULT_TASK.episode_seconds,
        torque_limit: float = DEFAULT_TASK.torque_limit,
        render_mode: str | None = None,
    ) -> None:
        config = TaskConfig(
            dt=dt,
            episode_seconds=episode_seconds,
            torque_limit=torque_limit,
            u_target_range=u_target_range,
        )
        backend = SwimmerBackend(
            resolve_swimmer_params(params), 1, config.dt, foil, panels, substeps
        )
        super().__init__(backend, config, render_mode)
