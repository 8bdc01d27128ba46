"""An SB3 ``VecEnv`` over kutta's batched environments: n bodies stepped in one call.

:class:`KuttaVecEnv` runs n bodies of one :class:`~kutta.envs.spec.EnvironmentSpec` (the
sleigh surrogate, or the panel-method swimmer for fine-tuning) through kutta's
:class:`~kutta.envs.vector.SwimmingVectorEnv`, so all n sleighs advance with one call of
the compiled RK4 kernel. It follows stable-baselines3's conventions:

* auto-reset on the step that ends an episode: the returned observation is the next
  episode's first, the last one is in ``info["terminal_observation"]``;
* kutta's episodes end by their time limit (all n bodies at once, ``episode_seconds / dt``
  steps), never by a terminal state: such a step has ``done`` True and
  ``info["TimeLimit.truncated"]`` True, so SB3's replay buffer (``handle_timeout_termination``)
  bootstraps from the terminal observation. A body that leaves the physical envelope (a
  failed simulation, which a torque of at most ``tau_m`` does not cause) is the only
  terminal state: done, not truncated, reward 0, ``info["failure"]`` says why, and it
  restarts at rest where it was while the others run on;
* seeds: ``seed(s)`` gives body i the seed ``s + i`` at the next reset, as SB3's
  ``DummyVecEnv`` gives its i-th environment. Each body draws its target speed from its
  own generator, exactly as a ``kutta/Sleigh-v0`` reset with that seed does, so the n
  bodies reproduce n separate environments stepped with the same actions
  (``tests/unit/baselines/test_vec_env.py``);
* ``get_attr`` / ``set_attr`` / ``env_method`` map to kutta's ``get_attr`` / ``set_attr`` /
  ``call``. The n bodies share one task, so a setting applies to all of them: an
  ``indices`` that names only some bodies is refused. The target-speed range is set with
  :meth:`KuttaVecEnv.set_u_target_range` (or ``env_method("set_u_target_range", low, high)``).

Infos hold SB3's keys only (``TimeLimit.truncated``, ``terminal_observation``,
``failure``): the per-body pose and torque of kutta's infos would cost a dictionary entry
per body and step that training does not read.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from kutta import checks
from kutta.baselines.dependency import MISSING
from kutta.envs.spec import EnvironmentSpec
from kutta.envs.task import validate_target_range
from kutta.errors import ParameterError

try:
    from stable_baselines3.common.vec_env import VecEnv
    from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvStepReturn
except ImportError:  # pragma: no cover - the optional extra is missing
    raise ParameterError(MISSING) from None

#: What a body's reset option falls back to when only some bodies give it (u_t: its draw).
_OPTION_DEFAULTS: dict[str, Any] = {"theta_target": 0.0, "initial_state": np.zeros(5)}


class KuttaVecEnv(VecEnv):
    """n bodies of ``spec`` as one SB3 vector environment (see the module's description).

    Args:
        spec: the environment (its task's ``u_target_range`` unless ``u_target_range``).
        n_envs: n, the bodies stepped together.
        u_target_range: (low, high) of the uniform draw of each body's u_t at reset.
    """

    def __init__(
        self,
        spec: EnvironmentSpec,
        n_envs: int,
        u_target_range: tuple[float, float] | None = None,
    ) -> None:
        self.environment_spec = spec
        self._env = spec.make_vector_env(checks.positive_int("n_envs", n_envs))
        if u_target_range is not None:
            self._env.u_target_range = validate_target_range(u_target_range)
        self._rngs = [np.random.default_rng() for _ in range(n_envs)]
        self._actions = np.zeros((n_envs, 1))
        super().__init__(n_envs, self._env.single_observation_space, self._env.single_action_space)

    # -- the target speeds ----------------------------------------------------------------

    @property
    def u_target_range(self) -> tuple[float, float]:
        """(low, high) of the draw of u_t at each reset [BL/s]."""
        return self._env.u_target_range

    def set_u_target_range(self, low: float, high: float) -> None:
        """Draw u_t from U[low, high] from the next reset on (the curriculum's knob)."""
        self._env.u_target_range = validate_target_range((low, high))

    # -- SB3's VecEnv interface -----------------------------------------------------------

    def reset(self) -> np.ndarray:
        """Reset all n bodies (with the seeds and options given since the last reset);
        return (n, k) float32 observations."""
        for index, seed in enumerate(self._seeds):
            if seed is not None:
                self._rngs[index] = np.random.default_rng(seed)
        observation = self._reset_bodies(self._options)
        self._reset_seeds()
        self._reset_options()
        return observation

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        observation, reward, terminated, truncated, infos = self._env.step(self._actions)
        dones = terminated | truncated
        failures = infos.get("failure")
        step_infos: list[dict[str, Any]] = []
        for index in range(self.num_envs):
            info: dict[str, Any] = {
                "TimeLimit.truncated": bool(truncated[index] and not terminated[index])
            }
            if dones[index]:
                info["terminal_observation"] = observation[index].copy()
            if terminated[index] and failures is not None:
                info["failure"] = str(failures[index])
            step_infos.append(info)
        if truncated.any():  # the shared time limit: every body starts its next episode
            observation = self._reset_bodies([{}] * self.num_envs)
        return observation, reward.astype(np.float32), dones, step_infos

    def close(self) -> None:
        """Nothing to release (the bodies live in this process)."""

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The shared attribute ``attr_name`` of kutta's vector env, once per index."""
        values = self._env.get_attr(self._public(attr_name))
        return [values[index] for index in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set the shared attribute ``attr_name`` to ``value`` (for all bodies)."""
        self._all_bodies(indices, f"set_attr({attr_name!r})")
        self._env.set_attr(self._public(attr_name), [value] * self.num_envs)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        """Call ``method_name`` of kutta's vector env once (it acts on every body); its
        result once per index."""
        self._all_bodies(indices, f"env_method({method_name!r})")
        results = self._env.call(self._public(method_name), *method_args, **method_kwargs)
        return list(results)

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """No body is a Gymnasium-wrapped environment."""
        return [False for _ in self._get_indices(indices)]

    # -- helpers --------------------------------------------------------------------------

    def _reset_bodies(self, per_body: Sequence[dict[str, Any]]) -> np.ndarray:
        """Reset all bodies with their SB3 options; (n, k) observations.

        Each body draws u_t from its own generator, as a single env's reset does (even
        when an option gives u_t, which then wins). An option that only some bodies give
        falls back, for the others, to the drawn u_t, theta_target 0 or the rest state.
        """
        low, high = self._env.u_target_range
        drawn = [float(rng.uniform(low, high, size=1)[0]) for rng in self._rngs]
        options: dict[str, Any] = {"u_target": np.array(drawn)}
        for key in sorted({key for body in per_body for key in body}):
            defaults = drawn if key == "u_target" else [_OPTION_DEFAULTS.get(key)] * len(drawn)
            values = [
                body.get(key, default) for body, default in zip(per_body, defaults, strict=True)
            ]
            if any(value is None for value in values):
                raise ParameterError(
                    f"reset option {key!r} must be given for every body or none "
                    f"(allowed options: u_target, theta_target, initial_state)"
                )
            options[key] = np.stack([np.asarray(value, dtype=np.float64) for value in values])
        observation, _ = self._env.reset(options=options)
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return observation

    def _public(self, name: str) -> str:
        if name.startswith("_") or not hasattr(self._env, name):
            raise AttributeError(f"kutta's vector environment has no public attribute {name!r}")
        return name

    def _all_bodies(self, indices: VecEnvIndices, what: str) -> None:
        chosen = list(self._get_indices(indices))
        if sorted(chosen) != list(range(self.num_envs)):
            raise ParameterError(
                f"{what}: the {self.num_envs} bodies of a KuttaVecEnv share one task, so a "
                f"setting applies to all of them; got indices {_describe(indices)}"
            )


def _describe(indices: VecEnvIndices) -> str:
    if isinstance(indices, Sequence):
        return str(list(indices))
    return repr(indices)
