"""The panel-method swimmer as a backend of the swimming task: B free swimmers.

Each swimmer (:class:`~kutta.panel.swimmer.Swimmer`) has its own wake and is advanced one
after the other; the task (:mod:`kutta.envs.task`) does everything else.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from kutta import checks
from kutta.errors import ParameterError
from kutta.panel import DEFAULT_PANELS
from kutta.panel.geometry import Contour, check_panels
from kutta.panel.swimmer import Swimmer, SwimmerParams, default_geometry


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
    """B free swimmers, each with its own wake, advanced one after the other.

    ``foil``: any foil :func:`~kutta.panel.swimmer.default_geometry` accepts (a name, a
    NACA 4-digit code, a ``.dat`` file, a :class:`~kutta.panel.geometry.Contour`).
    """

    #: Observation extras the swimmer has: sway velocity, fluid force and moment.
    EXTRA_OBSERVATIONS = ("v", "force_x", "force_y", "moment")

    def __init__(
        self,
        params: SwimmerParams,
        batch_size: int,
        dt: float,
        foil: str | os.PathLike[str] | Contour = "naca0018",
        panels: int = DEFAULT_PANELS,
        substeps: int = 1,
    ) -> None:
        self.params = params
        self.batch_size = checks.positive_int("batch_size", batch_size)
        self.dt = checks.positive("dt", dt)
        geometry = default_geometry(foil, check_panels(panels))
        self.swimmers = [
            Swimmer(params, geometry, control_dt=self.dt, substeps=substeps)
            for _ in range(self.batch_size)
        ]

    def reset(self, initial_states: np.ndarray) -> None:
        for swimmer, state in zip(self.swimmers, initial_states, strict=True):
            swimmer.reset(state)

    def reset_body(self, index: int, state: np.ndarray) -> None:
        self.swimmers[index].reset(state)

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

    def extra_observations(self) -> dict[str, np.ndarray]:
        forces = np.array([s.force_body for s in self.swimmers]).reshape(self.batch_size, 2)
        return {
            "v": np.array([s.v for s in self.swimmers]),
            "force_x": forces[:, 0],
            "force_y": forces[:, 1],
            "moment": np.array([s.moment for s in self.swimmers]),
        }

    def set_params(self, params: object) -> None:
        if not isinstance(params, SwimmerParams):
            raise ParameterError(f"params must be a SwimmerParams, got {params!r}")
        for swimmer in self.swimmers:
            swimmer.set_params(params)
        self.params = params

    def set_body_params(self, index: int, params: object) -> None:
        if not isinstance(params, SwimmerParams):
            raise ParameterError(f"params must be a SwimmerParams, got {params!r}")
        self.swimmers[index].set_params(params)

    def outline(self, index: int) -> np.ndarray:
        return self.swimmers[index].outline_world()

    def wake(self, index: int) -> tuple[np.ndarray, np.ndarray] | None:
        swimmer = self.swimmers[index]
        return swimmer.wake_positions, swimmer.wake_circulations
