"""Stage 1 of the curriculum: imprint the periodic law of eq. (12) into the actor.

The law ``tau = 0.3 sin t + 0.05 theta_e`` -- eq. (12) with the stabilising sign of the
heading term (deviations 1: the printed ``- 0.05 theta_e`` spins the sleigh up
without bound) -- is run on the surrogate for 100 s at dt = 0.1, and the actor is fitted
to its (state, raw action) pairs by 5 epochs of mini-batch Adam (section "Curriculum
learning"). The raw target is ``a = tau_m artanh(tau / tau_m)``, so that the attenuated
actor reproduces the law's torque.

The actor has no time input, so its gait is its own: :func:`pretrain` reports the limit
cycle of the law and that of the pre-trained actor in closed loop, both from rest.

The actor's inputs are the task's observation in its layout (``TaskConfig.observations``),
as the law's run observes it; the target is the law's torque whatever the layout: eq. (12)
reads theta_e only, so u, omega, u_t and the extras (v) have zero weight in it, and the fit
may use them or not. Pre-training imprints the law on the undisturbed task: the
environment's wrappers (sensor noise, latency, randomised bodies) are left out of the law's
run, the fit and the limit-cycle report; they begin with DPG.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kutta import checks
from kutta.agents.fitting import AdamSettings, FittedNetwork, epoch_orders, fit
from kutta.agents.networks import torque_to_raw
from kutta.agents.rollout import EpisodeSpec, rollout
from kutta.analysis import LimitCycle, analyse
from kutta.envs.spec import EnvironmentSpec
from kutta.errors import ParameterError


@dataclass(frozen=True)
class PretrainSettings:
    """Settings of the pre-training stage (the paper's values as defaults).

    Attributes:
        amplitude: amplitude of the law's ``sin t`` term [-] (0.3).
        heading_gain: gain of the law's ``theta_e`` term [1/rad] (0.05, stabilising sign).
        duration: length of the law's trajectory [s] (100 s, 1000 samples at dt 0.1).
        u_target: the u_t the samples carry (the law ignores it; the curriculum's first u_t).
        epochs: Adam epochs of the fit (5).
        batch_size: Adam mini-batch (Keras' 32).
        adam: optimiser settings.
        evaluation_seconds: closed-loop run of law and actor for the limit-cycle report [s].
        evaluation_window: final part of that run analysed as the limit cycle [s].
    """

    amplitude: float = 0.3
    heading_gain: float = 0.05
    duration: float = 100.0
    u_target: float = 1.0
    epochs: int = 5
    batch_size: int = 32
    adam: AdamSettings = field(default_factory=AdamSettings)
    evaluation_seconds: float = 300.0
    evaluation_window: float = 100.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", checks.finite("pretrain.amplitude", self.amplitude))
        object.__setattr__(
            self, "heading_gain", checks.finite("pretrain.heading_gain", self.heading_gain)
        )
        for name in ("duration", "evaluation_seconds", "evaluation_window"):
            object.__setattr__(self, name, checks.positive(f"pretrain.{name}", getattr(self, name)))
        object.__setattr__(
            self, "u_target", checks.non_negative("pretrain.u_target", self.u_target)
        )
        for name in ("epochs", "batch_size"):
            object.__setattr__(
                self, name, checks.positive_int(f"pretrain.{name}", getattr(self, name))
            )
        if self.evaluation_window > self.evaluation_seconds:
            raise ParameterError(
                f"pretrain.evaluation_window ({self.evaluation_window}) must not exceed "
                f"pretrain.evaluation_seconds ({self.evaluation_seconds})"
            )


@dataclass(frozen=True)
class LawTrajectory:
    """The law's run: (T + 1, n) float32 observations (the task's layout), (T,) torques,
    (T + 1,) times [s], and (T + 1,) float64 true u and omega."""

    observations: np.ndarray
    torques: np.ndarray
    times: np.ndarray
    u: np.ndarray
    omega: np.ndarray


@dataclass(frozen=True)
class PretrainResult:
    """What pre-training produced: the fit's loss and both limit cycles."""

    loss: float
    law_cycle: LimitCycle
    actor_cycle: LimitCycle
    data: LawTrajectory

    def as_dict(self) -> dict[str, object]:
        """A JSON-ready report."""
        return {
            "fit_loss": self.loss,
            "law_limit_cycle": self.law_cycle.as_dict(),
            "actor_limit_cycle": self.actor_cycle.as_dict(),
        }


def law_torque(time: float, theta_error: float, settings: PretrainSettings) -> float:
    """Eq. (12) with the stabilising sign: ``A sin t + k theta_e`` [-]."""
    return settings.amplitude * float(np.sin(time)) + settings.heading_gain * theta_error


def run_law(
    environment: EnvironmentSpec, settings: PretrainSettings, seconds: float
) -> LawTrajectory:
    """Run the law from rest for ``seconds`` [s], the torque held over each control step
    (on ``environment`` as given: :func:`pretrain` leaves its wrappers out)."""
    env = environment.with_seconds(seconds).make_vector_env(1)
    observation, info = env.reset(seed=0, options={"u_target": settings.u_target})
    dt = environment.dt
    steps = round(seconds / dt)
    observations = np.zeros((steps + 1, observation.shape[1]), dtype=np.float32)
    torques = np.zeros(steps)
    u, omega = np.zeros(steps + 1), np.zeros(steps + 1)
    observations[0], u[0], omega[0] = observation[0], info["u"][0], info["omega"][0]
    for k in range(steps):
        torques[k] = law_torque(k * dt, float(info["theta_error"][0]), settings)
        observation, _, _, _, info = env.step(np.array([[torques[k] / environment.torque_limit]]))
        observations[k + 1], u[k + 1], omega[k + 1] = observation[0], info["u"][0], info["omega"][0]
    env.close()
    return LawTrajectory(observations, torques, np.arange(steps + 1) * dt, u, omega)


def limit_cycle_of(u: np.ndarray, omega: np.ndarray, dt: float, window: float) -> LimitCycle:
    """:func:`kutta.sleigh.analyse` of the last ``window`` seconds of (T + 1,) u and omega.

    Both are rounded to float32 first, as the paper's observation holds them (the numbers
    of the reports written before the observation could have another layout).
    """
    times = np.arange(len(u)) * dt
    return analyse(
        times,
        np.asarray(u).astype(np.float32).astype(np.float64),
        np.asarray(omega).astype(np.float32).astype(np.float64),
        window,
    )


def pretrain(
    actor: FittedNetwork,
    environment: EnvironmentSpec,
    settings: PretrainSettings,
    rng: np.random.Generator,
) -> PretrainResult:
    """Fit ``actor`` (in place) to the law's trajectory; report both limit cycles.

    ``rng`` shuffles the fit's mini-batches. The environment's wrappers are left out
    (module docstring).
    """
    environment = environment.without_wrappers()
    data = run_law(environment, settings, settings.duration)
    states = data.observations[:-1].astype(np.float64)
    targets = torque_to_raw(data.torques, environment.torque_limit)[:, None]
    order = epoch_orders(rng, len(states), settings.epochs)
    loss = fit(actor, states, targets, order, settings.batch_size)
    dt = environment.dt
    seconds, window = settings.evaluation_seconds, settings.evaluation_window
    law = run_law(environment, settings, seconds)
    closed_loop = environment.with_seconds(seconds)
    spec = EpisodeSpec(seed=0, u_target=settings.u_target)
    (trajectory,) = rollout(actor.network.numpy_state(), closed_loop, [spec])
    return PretrainResult(
        loss=loss,
        law_cycle=limit_cycle_of(law.u, law.omega, dt, window),
        actor_cycle=limit_cycle_of(trajectory.infos["u"], trajectory.infos["omega"], dt, window),
        data=data,
    )
