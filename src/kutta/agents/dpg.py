"""One update of the paper's DPG, eqs. (15)-(17), with supervised Adam fits.

An update samples transitions from the buffer, then

1. critic targets ``Q_target = r + gamma Q(s+1, mu(s+1))`` (eq. 15); the bootstrap is cut
   only at a true terminal state. The time limit that ends every kutta episode is a
   truncation, not a terminal state, so the critic bootstraps through it;
2. actor targets ``mu_target = mu(s) + alpha dQ/da(s, mu(s))`` (eq. 16), with dQ/da by
   autograd (default) or by eq. (17)'s central difference with step ``da = 1e-5``
   (PAPER-NOTES item 8);
3. fits the critic, then the actor, to these targets: ``epochs`` epochs of mini-batch Adam
   each (:mod:`kutta.agents.fitting`; PAPER-NOTES item 7).

Both targets are computed from the networks as they were before the update's fits.
With ``alpha = 0`` (the first iterations, while the critic catches up with a pre-trained
actor) the actor's fit is skipped.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from kutta import checks
from kutta.agents.buffer import ReplayBuffer
from kutta.agents.fitting import AdamSettings, FittedNetwork, epoch_orders, fit
from kutta.agents.networks import Actor, Critic
from kutta.errors import ParameterError

#: Ways of computing dQ/da in eq. (16).
GRADIENT_METHODS = ("autograd", "finite-difference")


@dataclass(frozen=True)
class DPGSettings:
    """Settings of one DPG update (the paper's values as defaults).

    Attributes:
        gamma: discount factor of eq. (15).
        alpha: actor step of eq. (16) once the actor is unfrozen.
        sample_size: transitions sampled from the buffer per update ("batches of 1000").
        epochs: Adam epochs of each fit.
        batch_size: mini-batch of each Adam step (Keras' default 32, PAPER-NOTES item 7).
        gradient: dQ/da by ``"autograd"`` or ``"finite-difference"`` (eq. 17).
        finite_difference_step: ``da`` of eq. (17).
        adam: the optimiser's settings, shared by actor and critic.
    """

    gamma: float = 0.99
    alpha: float = 0.01
    sample_size: int = 1000
    epochs: int = 5
    batch_size: int = 32
    gradient: str = "autograd"
    finite_difference_step: float = 1e-5
    adam: AdamSettings = field(default_factory=AdamSettings)

    def __post_init__(self) -> None:
        gamma = checks.non_negative("dpg.gamma", self.gamma)
        if gamma > 1.0:
            raise ParameterError(f"dpg.gamma must lie in [0, 1], got {gamma!r}")
        object.__setattr__(self, "gamma", gamma)
        object.__setattr__(self, "alpha", checks.non_negative("dpg.alpha", self.alpha))
        for name in ("sample_size", "epochs", "batch_size"):
            object.__setattr__(self, name, checks.positive_int(f"dpg.{name}", getattr(self, name)))
        if self.gradient not in GRADIENT_METHODS:
            raise ParameterError(
                f"dpg.gradient must be one of {', '.join(GRADIENT_METHODS)}, got {self.gradient!r}"
            )
        step = checks.positive("dpg.finite_difference_step", self.finite_difference_step)
        object.__setattr__(self, "finite_difference_step", step)


@dataclass
class Learner:
    """The actor and the critic with their optimiser states."""

    actor: FittedNetwork
    critic: FittedNetwork

    @classmethod
    def create(cls, actor: Actor, critic: Critic, adam: AdamSettings) -> Learner:
        """Wrap the two networks with fresh Adam moments."""
        return cls(FittedNetwork(actor, adam), FittedNetwork(critic, adam))


@dataclass(frozen=True)
class UpdateResult:
    """Losses of one update: mean squared errors of the last epoch of each fit."""

    critic_loss: float
    actor_loss: float


def _tensor(array: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(np.ascontiguousarray(array, dtype=np.float64))


def critic_targets(
    actor: Actor, critic: Critic, batch: dict[str, np.ndarray], gamma: float
) -> np.ndarray:
    """Eq. (15): (N, 1) float64 ``r + gamma (1 - terminated) Q(s+1, mu(s+1))``.

    ``batch`` holds (N,) rewards, (N, 4) next_states and (N,) bool terminated.
    """
    with torch.inference_mode():
        next_states = _tensor(batch["next_states"])
        bootstrap = critic.value(next_states, actor(next_states)).numpy()[:, 0]
    alive = ~np.asarray(batch["terminated"], dtype=bool)
    targets: np.ndarray = (batch["rewards"] + gamma * alive * bootstrap)[:, None]
    return targets


def action_gradient(
    critic: Critic, states: np.ndarray, actions: np.ndarray, method: str, step: float = 1e-5
) -> np.ndarray:
    """dQ/da at (N, 4) states and (N, 1) raw actions, as (N, 1) float64.

    ``method`` is ``"autograd"`` or ``"finite-difference"`` (eq. 17 with ``da = step``).
    """
    s = _tensor(states)
    if method == "autograd":
        a = _tensor(actions).requires_grad_(True)
        (gradient,) = torch.autograd.grad(critic.value(s, a).sum(), a)
        return gradient.numpy().copy()
    if method == "finite-difference":
        with torch.inference_mode():
            plus = critic.value(s, _tensor(actions + step))
            minus = critic.value(s, _tensor(actions - step))
        return ((plus - minus) / (2.0 * step)).numpy()
    raise ParameterError(f"method must be one of {', '.join(GRADIENT_METHODS)}, got {method!r}")


def actor_targets(
    actor: Actor, critic: Critic, states: np.ndarray, alpha: float, method: str, step: float
) -> np.ndarray:
    """Eq. (16): (N, 1) float64 ``mu(s) + alpha dQ/da(s, mu(s))`` at (N, 4) states."""
    with torch.inference_mode():
        greedy: np.ndarray = actor(_tensor(states)).numpy().copy()
    targets: np.ndarray = greedy + alpha * action_gradient(critic, states, greedy, method, step)
    return targets


def update(
    learner: Learner,
    buffer: ReplayBuffer,
    rng: np.random.Generator,
    settings: DPGSettings,
    alpha: float,
) -> UpdateResult:
    """One DPG update (eqs. 15-17) from transitions sampled with ``rng``.

    ``alpha`` overrides ``settings.alpha`` (the curriculum freezes the actor with 0).
    """
    actor, critic = learner.actor.network, learner.critic.network
    if not (isinstance(actor, Actor) and isinstance(critic, Critic)):
        raise ParameterError("the learner must hold an Actor and a Critic")
    batch = buffer.batch(buffer.sample_indices(rng, settings.sample_size))
    count = len(batch["rewards"])
    critic_order = epoch_orders(rng, count, settings.epochs)
    actor_order = epoch_orders(rng, count, settings.epochs)
    q_target = critic_targets(actor, critic, batch, settings.gamma)
    mu_target = actor_targets(
        actor, critic, batch["states"], alpha, settings.gradient, settings.finite_difference_step
    )
    critic_inputs = np.concatenate([batch["states"], batch["actions"]], axis=1)
    critic_loss = fit(learner.critic, critic_inputs, q_target, critic_order, settings.batch_size)
    actor_loss = 0.0
    if alpha > 0.0:
        actor_loss = fit(
            learner.actor, batch["states"], mu_target, actor_order, settings.batch_size
        )
    return UpdateResult(critic_loss=critic_loss, actor_loss=actor_loss)
