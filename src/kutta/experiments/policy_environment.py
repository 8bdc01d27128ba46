"""Which environment a trained policy runs on in ``kutta evaluate`` and ``kutta track``.

By default the one it was trained on: the backend and the full body parameters recorded in
its checkpoint (:mod:`kutta.agents.policy_record`), at its ``dt`` and ``tau_m``, with its
observation layout and its training disturbances (sensor noise, actuation latency,
randomised bodies: the robot it was trained for). Explicit flags override: another
``--backend`` takes that backend's defaults, ``--sleigh-params`` a preset or a parameter
file; the policy's observation layout and disturbances go with it (a layout that backend
cannot observe is refused). A checkpoint that records no environment (written before the
record existed) runs on the paper's defaults, as before.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from kutta.envs.backend import SleighBackend
from kutta.envs.spec import BACKENDS, EnvironmentSpec
from kutta.envs.task import EXTRA_OBSERVATIONS
from kutta.errors import ParameterError
from kutta.policy import Policy


@dataclass(frozen=True)
class ChosenEnvironment:
    """The environment a run uses and, in words and as JSON, where it came from."""

    spec: EnvironmentSpec
    origin: str

    def describe(self) -> dict[str, Any]:
        """JSON-ready: backend, parameters, observation, wrappers and origin (metrics.json)."""
        from kutta.agents.policy_record import environment_to_dict

        entry = environment_to_dict(self.spec)
        return {
            "backend": entry["backend"],
            "params": entry["params"],
            "observations": list(self.spec.task.observations),
            "wrappers": entry["wrappers"],
            "origin": self.origin,
        }


def describe_line(entry: Mapping[str, Any]) -> str:
    """One terminal line of :meth:`ChosenEnvironment.describe`: body, parameters, origin."""
    params = ", ".join(f"{k}={v!r}" for k, v in entry["params"].items() if v is not None)
    return f"the {entry['backend']} ({params}): {entry['origin']}"


def choose_environment(
    policy: Policy,
    episode_seconds: float,
    backend: str | None = None,
    sleigh_params: str | None = None,
    swimmer_options: Mapping[str, Any] | None = None,
    default_backend: str = "sleigh",
) -> ChosenEnvironment:
    """The environment ``policy`` runs on, episodes of ``episode_seconds`` [s].

    ``backend`` / ``sleigh_params`` / ``swimmer_options`` are the explicit flags (None or
    empty: not given); ``default_backend`` serves a checkpoint that records no environment.
    """
    trained = policy.environment
    chosen = backend if backend is not None else (trained.backend if trained else default_backend)
    if chosen not in BACKENDS:
        raise ParameterError(f"--backend must be one of {', '.join(BACKENDS)}, got {chosen!r}")
    overridden = (chosen == "sleigh" and sleigh_params is not None) or (
        chosen == "swimmer" and bool(swimmer_options)
    )
    if trained is not None and trained.backend == chosen and not overridden:
        return ChosenEnvironment(
            trained.with_seconds(episode_seconds), "the policy's training environment"
        )
    task: dict[str, Any] = {
        "dt": policy.dt,
        "torque_limit": policy.torque_limit,
        "episode_seconds": episode_seconds,
        "observations": policy.observation_fields,
    }
    if trained is not None and trained.wrappers is not None:
        task["wrappers"] = trained.wrappers
    offered = SleighBackend.EXTRA_OBSERVATIONS if chosen == "sleigh" else EXTRA_OBSERVATIONS
    missing = [n for n in policy.observation_fields if n in EXTRA_OBSERVATIONS and n not in offered]
    if missing:
        raise ParameterError(
            f"--backend {chosen} cannot run this policy: it observes {missing}, which the "
            f"{chosen} does not have (its extras: {', '.join(offered)})"
        )
    spec = _override(chosen, task, sleigh_params, swimmer_options)
    if chosen == "sleigh":
        origin = (
            f"--sleigh-params {sleigh_params}"
            if sleigh_params is not None
            else "the paper's low-speed preset"
        )
    else:
        origin = "the swimmer's options" if swimmer_options else "the swimmer's defaults"
    if trained is None:
        origin += " (the checkpoint records no training environment)"
    elif trained.backend != chosen:
        origin += f" (--backend {chosen}; the policy was trained on the {trained.backend})"
    return ChosenEnvironment(spec, origin)


def _override(
    backend: str,
    task: dict[str, Any],
    sleigh_params: str | None,
    swimmer_options: Mapping[str, Any] | None,
) -> EnvironmentSpec:
    """The chosen backend's environment with the policy's task settings."""
    if backend == "sleigh":
        return EnvironmentSpec.sleigh(sleigh_params or "low-speed", **task)
    return EnvironmentSpec.swimmer(**{**task, **dict(swimmer_options or {})})
