"""The ``policy`` entry of a checkpoint's ``state.json``: what the actor needs to run.

Every checkpoint the trainer writes records, beside the weights, what the actor was trained
for, as plain JSON numbers (no path to a parameter file, which a checkpoint moved to a robot
would not find)::

    "policy": {
      "format": 1,
      "observation": ["u", "omega", "theta_e", "u_t"],
      "observation_units": ["BL/s", "rad/s", "rad", "BL/s"],
      "layer_sizes": [4, 40, 40, 40, 40, 40, 1],
      "torque_limit": 4.0,          # tau_m: torque = tau_m tanh(a / tau_m)
      "dt": 0.1,                    # control interval [s]
      "environment": {"backend": "sleigh", "params": {"mass": 0.93, ...},
                      "task": {...}, "substeps": 10, "foil": "naca0018", "panels": 100,
                      "wrappers": null}
    }

``observation`` is the task's layout (``TaskConfig.observations``; the paper's four above,
or e.g. ``["u", "omega", "theta_e", "u_t", "v"]``, then ``layer_sizes`` starts with 5), and
``wrappers`` the training's disturbances (:meth:`WrapperSettings.as_dict
<kutta.envs.disturbances.WrapperSettings.as_dict>`, or null).

:func:`policy_record` writes it from the run's :class:`~kutta.envs.spec.EnvironmentSpec`;
:func:`read_policy_record` checks it (a :class:`~kutta.errors.ParameterError` naming the
field when the layout or the sizes do not fit kutta's actor) and rebuilds the spec.
A checkpoint written before the entry existed holds the paper's four-input networks.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from kutta import checks
from kutta.agents.networks import layer_sizes, state_size
from kutta.envs.disturbances import WrapperSettings
from kutta.envs.spec import EnvironmentSpec
from kutta.envs.task import (
    DEFAULT_TASK,
    OBSERVATION_FIELDS,
    RewardWeights,
    TaskConfig,
    validate_observations,
)
from kutta.envs.task import OBSERVATION_UNITS as UNITS
from kutta.errors import ParameterError
from kutta.panel.swimmer import SwimmerParams
from kutta.sleigh import SleighParams

#: Version of the ``policy`` entry's layout.
RECORD_FORMAT = 1
#: Units of the paper's observation's entries, in :data:`OBSERVATION_FIELDS` order.
OBSERVATION_UNITS = tuple(UNITS[name] for name in OBSERVATION_FIELDS)


def units_of(names: tuple[str, ...]) -> tuple[str, ...]:
    """The units of the observation components ``names``."""
    return tuple(UNITS[name] for name in names)


@dataclass(frozen=True)
class PolicyRecord:
    """A checked ``policy`` entry.

    Attributes:
        torque_limit: ``tau_m``.
        dt: control interval [s].
        environment: the training environment, or None when the checkpoint records none
            (a checkpoint written before the entry existed: the paper's defaults apply).
        observations: the observation's components, in the actor's input order (the
            environment's, when it is recorded).
    """

    torque_limit: float = DEFAULT_TASK.torque_limit
    dt: float = DEFAULT_TASK.dt
    environment: EnvironmentSpec | None = None
    observations: tuple[str, ...] = OBSERVATION_FIELDS


def environment_to_dict(spec: EnvironmentSpec) -> dict[str, Any]:
    """The spec as JSON-ready numbers and names (every body parameter, every task setting)."""
    params = {f.name: getattr(spec.params, f.name) for f in dataclasses.fields(spec.params)}
    params.pop("solver", None)  # derived from density, core_radius and kutta
    task = dataclasses.asdict(spec.task)
    task["u_target_range"] = list(spec.task.u_target_range)
    return {
        "backend": spec.backend,
        "params": params,
        "task": task,
        "substeps": spec.substeps,
        "foil": spec.foil,
        "panels": spec.panels,
        "wrappers": None if spec.wrappers is None else spec.wrappers.as_dict(),
    }


def environment_from_dict(entry: Any, source: str) -> EnvironmentSpec:
    """Inverse of :func:`environment_to_dict` (ParameterError naming ``source`` if damaged)."""
    try:
        if not isinstance(entry, dict):
            raise TypeError(f"must be a table, got {entry!r}")
        backend, params = entry["backend"], dict(entry["params"])
        body: SleighParams | SwimmerParams
        if backend == "sleigh":
            body = SleighParams.from_mapping(params, source)
        elif backend == "swimmer":
            body = SwimmerParams(**params)
        else:
            raise ValueError(f"backend must be sleigh or swimmer, got {backend!r}")
        task = dict(entry["task"])
        task["reward"] = RewardWeights(**task["reward"])
        task["u_target_range"] = tuple(task["u_target_range"])
        if "observations" in task:
            task["observations"] = tuple(task["observations"])
        return EnvironmentSpec(
            body,
            TaskConfig(**task),
            int(entry["substeps"]),
            entry["foil"],
            int(entry["panels"]),
            wrappers=WrapperSettings.resolve(entry.get("wrappers")),
        )
    except (KeyError, TypeError, ValueError) as error:
        raise ParameterError(f"{source}: the policy's environment does not fit: {error}") from None


def policy_record(spec: EnvironmentSpec) -> dict[str, Any]:
    """The ``policy`` entry of a checkpoint of an actor trained on ``spec``."""
    return record_of(spec.torque_limit, spec.dt, spec)


def record_of(
    torque_limit: float,
    dt: float,
    environment: EnvironmentSpec | None,
    observations: tuple[str, ...] = OBSERVATION_FIELDS,
) -> dict[str, Any]:
    """The ``policy`` entry for ``tau_m``, ``dt`` and the training environment (if known);
    the observation is the environment's layout, else ``observations``."""
    names = environment.task.observations if environment is not None else observations
    return {
        "format": RECORD_FORMAT,
        "observation": list(names),
        "observation_units": list(units_of(names)),
        "layer_sizes": list(layer_sizes(state_size(names))),
        "torque_limit": torque_limit,
        "dt": dt,
        "environment": None if environment is None else environment_to_dict(environment),
    }


def read_policy_record(state: dict[str, Any], source: str) -> PolicyRecord:
    """The checked ``policy`` entry of a checkpoint's ``state``; the defaults without one.

    Raises:
        ParameterError: naming ``source`` and the field, if the observation layout, the
            network's sizes, ``tau_m`` or ``dt`` do not fit kutta's actor.
    """
    entry = state.get("policy")
    if entry is None:
        return PolicyRecord()
    if not isinstance(entry, dict):
        raise ParameterError(f"{source}: the policy entry must be a table, got {entry!r}")
    observation = entry.get("observation")
    if not isinstance(observation, list):
        raise ParameterError(
            f"{source}: the policy's observation must be a list of names such as "
            f"{list(OBSERVATION_FIELDS)}, got {observation!r}"
        )
    try:
        names = validate_observations(observation)
    except ParameterError as error:
        raise ParameterError(f"{source}: the policy's observation: {error}") from None
    sizes = entry.get("layer_sizes")
    if sizes != list(layer_sizes(state_size(names))):
        raise ParameterError(
            f"{source}: the policy's layer sizes must be {list(layer_sizes(state_size(names)))} "
            f"for its observation of {len(names)}, got {sizes!r}"
        )
    torque_limit = checks.positive(f"{source}: policy torque_limit", entry.get("torque_limit"))
    dt = checks.positive(f"{source}: policy dt", entry.get("dt"))
    environment = None
    if entry.get("environment") is not None:
        environment = environment_from_dict(entry["environment"], source)
        if (environment.torque_limit, environment.dt) != (torque_limit, dt):
            raise ParameterError(
                f"{source}: the policy's torque_limit and dt ({torque_limit}, {dt}) differ "
                f"from its environment's ({environment.torque_limit}, {environment.dt})"
            )
        if environment.task.observations != names:
            raise ParameterError(
                f"{source}: the policy's observation must be its environment's "
                f"{list(environment.task.observations)}, got {observation!r}"
            )
    return PolicyRecord(torque_limit, dt, environment, names)
