"""``kutta/Swimmer-v0``: the swimming task on the panel-method hydrofoil.

The same task as ``kutta/Sleigh-v0`` (observation, action, reward, options: the same task
code) over the free-swimming foil of :mod:`kutta.panel.swimmer`. The lateral velocity v
and the wake are not observed: the paper's partial observability.
"""

from __future__ import annotations

import os
from typing import Any

from kutta.envs.spec import EnvironmentSpec
from kutta.envs.swimming_env import EnvCreator, SwimmingEnv
from kutta.envs.vector import SwimmingVectorEnv
from kutta.panel import DEFAULT_PANELS
from kutta.panel.geometry import Contour
from kutta.panel.swimmer import SwimmerParams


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
    or a ``.toml`` file with a ``[swimmer]`` table), ``foil`` (``"naca0018"``,
    ``"joukowski"``, a NACA 4-digit code such as ``"naca2412"``, a Selig/Lednicer ``.dat``
    file or a :class:`~kutta.panel.geometry.Contour`), ``panels``, ``substeps`` (solver
    steps per control step), ``current`` (an ambient water current,
    :class:`~kutta.envs.current.Current`), ``render_mode``, and any
    :class:`~kutta.envs.task.TaskConfig` field as a keyword (``u_target_range``, ``dt``,
    ``episode_seconds``, ``torque_limit``, ``reward``, ``observations``), and ``wrappers``
    (:func:`kutta.envs.wrappers.apply_wrappers`' schema: through ``gymnasium.make`` the
    Gymnasium wrappers, here and in :class:`SwimmerVectorEnv` the same disturbances inside
    the task, draw for draw). All options: docs/environments.md.
    """

    def __init__(
        self,
        params: SwimmerParams | str | os.PathLike[str] | None = None,
        foil: str | os.PathLike[str] | Contour = "naca0018",
        panels: int = DEFAULT_PANELS,
        substeps: int = 1,
        render_mode: str | None = None,
        **task: Any,
    ) -> None:
        spec = EnvironmentSpec.swimmer(params, foil, panels, substeps, **task)
        super().__init__(spec.make_backend(1), spec.task, render_mode, spec.wrappers)
        self.environment_spec = spec


class SwimmerVectorEnv(SwimmingVectorEnv):
    """``num_envs`` swimmers in lock step (each with its own wake, stepped one after the
    other); arguments as :class:`SwimmerEnv` (no ``render_mode``)."""

    def __init__(
        self,
        num_envs: int,
        params: SwimmerParams | str | os.PathLike[str] | None = None,
        foil: str | os.PathLike[str] | Contour = "naca0018",
        panels: int = DEFAULT_PANELS,
        substeps: int = 1,
        **task: Any,
    ) -> None:
        spec = EnvironmentSpec.swimmer(params, foil, panels, substeps, **task)
        super().__init__(spec.make_backend(num_envs), spec.task, spec.wrappers)
        self.environment_spec = spec


#: ``kutta/Swimmer-v0``'s entry point: :class:`SwimmerEnv` with the ``wrappers`` keyword.
make_swimmer_env = EnvCreator(SwimmerEnv)
