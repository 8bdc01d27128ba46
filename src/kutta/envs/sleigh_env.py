"""``kutta/Sleigh-v0``: the swimming task on the Chaplygin sleigh surrogate."""

from __future__ import annotations

import os
from typing import Any

from kutta.envs.spec import EnvironmentSpec
from kutta.envs.swimming_env import EnvCreator, SwimmingEnv
from kutta.envs.vector import SwimmingVectorEnv
from kutta.sleigh import DEFAULT_SUBSTEPS, SleighParams


class SleighEnv(SwimmingEnv):
    """Swim the Chaplygin sleigh at a target speed and heading (paper eqs. 6-10, 13).

    ## Description
    A dissipative Chaplygin sleigh driven by an internal reaction wheel (paper eqs. 6-10),
    the surrogate of the fish-like swimmer. The agent sets the wheel's torque every
    control step to swim at the target speed ``u_t`` along the heading ``theta_target``.

    ## Action Space
    ``Box(-1, 1, (1,), float32)``: the torque on the body is ``torque_limit * action``
    (``tau_m = 4`` by default; deviations 6), held over the control step.

    ## Observation Space
    ``Box((4,), float32)``: ``(u, omega, theta_e, u_t)`` with
    ``theta_e = wrap(theta_target - theta)`` in (-pi, pi]; bounds in
    :mod:`kutta.envs.task`.

    ## Rewards
    Eq. (13) on the state after the step:
    ``-(u - u_t)^2 - 0.2 |u - u_t| - 0.5 theta_e^2 - 0.1 |theta_e|``.

    ## Starting State
    Rest at the origin, heading 0, unless ``options["initial_state"]`` gives
    ``(u, omega, x, y, theta)``. ``u_t`` comes from ``options["u_target"]`` or is drawn
    uniformly from ``u_target_range``; ``theta_target`` from ``options["theta_target"]``
    or 0.

    ## Episode End
    Never terminated; truncated after ``episode_seconds / dt`` steps (100 s, 1000 steps).

    ## Arguments
    ``params`` (a :class:`~kutta.sleigh.SleighParams`, a preset name ``"low-speed"`` /
    ``"high-speed"``, or a ``.toml`` file), ``substeps`` (RK4 steps per control step),
    ``render_mode`` (``None`` or ``"rgb_array"``), ``current`` (an ambient water current,
    :class:`~kutta.envs.current.Current`), and any :class:`~kutta.envs.task.TaskConfig`
    field as a keyword (``u_target_range``, ``dt``, ``episode_seconds``, ``torque_limit``,
    ``reward``, ``observations``: the sleigh offers the extra ``v = b omega``, no fluid
    force), and ``wrappers`` (:func:`kutta.envs.wrappers.apply_wrappers`' schema: through
    ``gymnasium.make`` the Gymnasium wrappers, here and in :class:`SleighVectorEnv` the
    same disturbances inside the task, draw for draw). All options: docs/environments.md.
    """

    def __init__(
        self,
        params: SleighParams | str | os.PathLike[str] = "low-speed",
        substeps: int = DEFAULT_SUBSTEPS,
        render_mode: str | None = None,
        **task: Any,
    ) -> None:
        spec = EnvironmentSpec.sleigh(params, substeps, **task)
        super().__init__(spec.make_backend(1), spec.task, render_mode, spec.wrappers)
        self.environment_spec = spec


class SleighVectorEnv(SwimmingVectorEnv):
    """``num_envs`` Chaplygin sleighs in lock step; arguments as :class:`SleighEnv`."""

    def __init__(
        self,
        num_envs: int,
        params: SleighParams | str | os.PathLike[str] = "low-speed",
        substeps: int = DEFAULT_SUBSTEPS,
        **task: Any,
    ) -> None:
        spec = EnvironmentSpec.sleigh(params, substeps, **task)
        super().__init__(spec.make_backend(num_envs), spec.task, spec.wrappers)
        self.environment_spec = spec


#: ``kutta/Sleigh-v0``'s entry point: :class:`SleighEnv` with the ``wrappers`` keyword.
make_sleigh_env = EnvCreator(SleighEnv)
