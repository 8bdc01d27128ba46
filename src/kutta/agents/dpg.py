"""One update of the paper's DPG, eqs. (15)-(17), with supervised Adam fits.

An update samples transitions from the buffer, then

1. critic targets ``Q_target = r + gamma Q(s+1, mu(s+1))`` (eq. 15); the bootstrap is cut
   only at a true terminal state. The time limit that ends every kutta episode is a
   truncation, not a terminal state, so the critic bootstraps through it;
2. actor targets ``mu_target = mu(s) + alpha dQ/da(s, mu(s))`` (eq. 16), with dQ/da by
   the critic's exact backward pass to its action input (``"autograd"``, the default) or by
   eq. (17)'s central difference with step ``da = 1e-5`` (deviations 36);
3. fits the critic, then the actor, to these targets: ``epochs`` epochs of mini-batch Adam
   each (:mod:`kutta.agents.fitting`; deviations 25).

Both targets are computed from the networks as they were before the update's fits, by the
compiled forward and backward passes of :mod:`kutta.agents.fitting` (not torch), in the
update's ``precision`` (float64, or float32 as the paper's Keras).

Beyond the paper (deviations 45), ``target_rate < 1`` keeps target networks ``mu'`` and
``Q'`` (copies of the actor and critic when the DPG stage starts): eq. (15) then reads
``r + gamma Q'(s+1, mu'(s+1))``, and after each update's fits both follow the learner by
Polyak averaging, ``theta' <- tau theta + (1 - tau) theta'`` with ``tau = target_rate``.
Eq. (16) keeps the learning critic. ``target_rate = 1`` (the default) is the paper's update:
no copies are kept, the targets come from the networks themselves.
With ``alpha = 0`` (the first iterations, while the critic catches up with a pre-trained
actor) the actor's fit is skipped.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kutta import checks
from kutta.agents.buffer import ReplayBuffer
from kutta.agents.fitting import (
    PRECISIONS,
    AdamSettings,
    FittedNetwork,
    batch_forward,
    dtype_of,
    epoch_orders,
    fit,
    input_gradient,
)
from kutta.agents.networks import Actor, Critic, MultiLayerPerceptron, StateDict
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
        batch_size: mini-batch of each Adam step (Keras' default 32, deviations 25).
        gradient: dQ/da by ``"autograd"`` or ``"finite-difference"`` (eq. 17).
        finite_difference_step: ``da`` of eq. (17).
        precision: arithmetic of the targets and the fits, ``"float32"`` (the default, as
            the paper's Keras; 1.6x faster here, and the same final rewards as float64
            within the spread of seeds: docs/rl.md) or ``"float64"``; the networks stay
            float64 modules holding the values.
        adam: the optimiser's settings, shared by actor and critic.
        target_rate: Polyak rate tau of the target networks of eq. (15), in (0, 1]; 1 (the
            paper): no target networks (beyond the paper: deviations 45).
        action_bound: when > 0, the raw actions of eq. (16)'s actor targets and of eq.
            (15)'s bootstrap ``mu(s+1)`` are clipped to ``[-action_bound, action_bound]``
            (actor-output units; 0, the paper: no bound). The torque ``tau_m tanh(a /
            tau_m)`` is saturated there, so the bound changes no torque by more than
            ``tau_m (1 - tanh(bound / tau_m))``, but it keeps the actor from drifting along
            that flat direction, where the critic, fed the raw action, only extrapolates
            (deviations 46; the swimmer stages use 3 tau_m).
    """

    gamma: float = 0.99
    alpha: float = 0.01
    sample_size: int = 1000
    epochs: int = 5
    batch_size: int = 32
    gradient: str = "autograd"
    finite_difference_step: float = 1e-5
    precision: str = "float32"
    adam: AdamSettings = field(default_factory=AdamSettings)
    target_rate: float = 1.0
    action_bound: float = 0.0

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
        if self.precision not in PRECISIONS:
            raise ParameterError(
                f"dpg.precision must be one of {', '.join(PRECISIONS)}, got {self.precision!r}"
            )
        rate = checks.positive("dpg.target_rate", self.target_rate)
        if rate > 1.0:
            raise ParameterError(
                f"dpg.target_rate must lie in (0, 1] (1: no target networks), got {rate!r}"
            )
        object.__setattr__(self, "target_rate", rate)
        bound = checks.non_negative("dpg.action_bound", self.action_bound)
        object.__setattr__(self, "action_bound", bound)

    @property
    def uses_targets(self) -> bool:
        """Whether the update keeps target networks (``target_rate < 1``)."""
        return self.target_rate < 1.0


@dataclass
class Learner:
    """The actor and the critic with their optimiser states, and the target networks of
    eq. (15) when the update keeps them (else None)."""

    actor: FittedNetwork
    critic: FittedNetwork
    target_actor: Actor | None = None
    target_critic: Critic | None = None

    @classmethod
    def create(cls, actor: Actor, critic: Critic, adam: AdamSettings) -> Learner:
        """Wrap the two networks with fresh Adam moments."""
        return cls(FittedNetwork(actor, adam), FittedNetwork(critic, adam))

    def states(self) -> dict[str, StateDict]:
        """Copies of the actor's and the critic's weights by role (``actor``, ``critic``)."""
        return {
            "actor": self.actor.network.numpy_state(),
            "critic": self.critic.network.numpy_state(),
        }

    def copy_targets(self) -> None:
        """Start the target networks as copies of the actor and the critic."""
        actor, critic = self.actor.network, self.critic.network
        self.target_actor, self.target_critic = Actor(actor.sizes[0]), Critic(actor.sizes[0])
        self.target_actor.set_flat_parameters(actor.flat_parameters())
        self.target_critic.set_flat_parameters(critic.flat_parameters())

    def follow(self, rate: float) -> None:
        """Polyak step of both target networks: ``theta' <- rate theta + (1 - rate) theta'``."""
        pairs = ((self.target_actor, self.actor.network), (self.target_critic, self.critic.network))
        for target, source in pairs:
            if target is None:
                raise ParameterError("the learner has no target networks (copy_targets first)")
            mixed = rate * source.flat_parameters() + (1.0 - rate) * target.flat_parameters()
            target.set_flat_parameters(mixed)


@dataclass(frozen=True)
class UpdateResult:
    """Losses of one update: mean squared errors of the last epoch of each fit."""

    critic_loss: float
    actor_loss: float


def _flat(network: MultiLayerPerceptron, dtype: type[np.floating[Any]]) -> np.ndarray:
    return network.flat_parameters().astype(dtype, copy=False)


def _sizes(network: MultiLayerPerceptron) -> np.ndarray:
    return np.asarray(network.sizes, dtype=np.int64)


def _rows(array: np.ndarray, dtype: type[np.floating[Any]]) -> np.ndarray:
    return np.ascontiguousarray(array, dtype=dtype)


def _bounded(actions: np.ndarray, bound: float) -> np.ndarray:
    """``actions`` clipped to ``[-bound, bound]``, or unchanged if ``bound`` is 0."""
    return np.clip(actions, -bound, bound) if bound > 0.0 else actions


def critic_targets(
    actor: Actor,
    critic: Critic,
    batch: dict[str, np.ndarray],
    gamma: float,
    precision: str = "float64",
    action_bound: float = 0.0,
) -> np.ndarray:
    """Eq. (15): (N, 1) float64 ``r + gamma (1 - terminated) Q(s+1, mu(s+1))``.

    ``batch`` holds (N,) rewards, (N, n) next_states and (N,) bool terminated. The
    bootstrap ``Q(s+1, mu(s+1))`` is evaluated in ``precision`` (then widened), with
    ``mu(s+1)`` clipped to ``action_bound`` when it is > 0 (:class:`DPGSettings`).
    """
    dtype = dtype_of(precision)
    next_states = _rows(batch["next_states"], dtype)
    next_actions = _bounded(
        batch_forward(_flat(actor, dtype), _sizes(actor), next_states), action_bound
    )
    inputs = np.concatenate([next_states, next_actions], axis=1)
    bootstrap = batch_forward(_flat(critic, dtype), _sizes(critic), inputs)[:, 0]
    alive = ~np.asarray(batch["terminated"], dtype=bool)
    targets: np.ndarray = (batch["rewards"] + gamma * alive * bootstrap.astype(np.float64))[:, None]
    return targets


def action_gradient(
    critic: Critic,
    states: np.ndarray,
    actions: np.ndarray,
    method: str,
    step: float = 1e-5,
    precision: str = "float64",
) -> np.ndarray:
    """dQ/da at (N, n) states and (N, 1) raw actions, as (N, 1) float64.

    ``method`` is ``"autograd"`` (the critic's exact backward pass to its action input,
    :func:`~kutta.agents.fitting.input_gradient`, in ``precision``; the same numbers as
    torch autograd to round-off) or ``"finite-difference"`` (eq. 17 with ``da = step``;
    always float64, since float32 round-off of Q over ``2 da`` would swamp the gradient).
    The critic's input is ``(s, a)``: the action's column is the one after the n state
    columns.
    """
    size = np.shape(states)[1]
    if critic.sizes[0] != size + np.shape(actions)[1]:
        raise ParameterError(
            f"the critic reads {critic.sizes[0]} inputs, not {size} state and "
            f"{np.shape(actions)[1]} action column(s)"
        )
    if method == "autograd":
        dtype = dtype_of(precision)
        inputs = np.concatenate([_rows(states, dtype), _rows(actions, dtype)], axis=1)
        gradient = input_gradient(_flat(critic, dtype), _sizes(critic), inputs)
        return gradient[:, size:].astype(np.float64)
    if method == "finite-difference":
        parameters, sizes = _flat(critic, np.float64), _sizes(critic)
        s, a = _rows(states, np.float64), _rows(actions, np.float64)
        plus = batch_forward(parameters, sizes, np.concatenate([s, a + step], axis=1))
        minus = batch_forward(parameters, sizes, np.concatenate([s, a - step], axis=1))
        difference: np.ndarray = (plus - minus) / (2.0 * step)
        return difference
    raise ParameterError(f"method must be one of {', '.join(GRADIENT_METHODS)}, got {method!r}")


def actor_targets(
    actor: Actor,
    critic: Critic,
    states: np.ndarray,
    alpha: float,
    method: str,
    step: float,
    precision: str = "float64",
    action_bound: float = 0.0,
) -> np.ndarray:
    """Eq. (16): (N, 1) float64 ``mu(s) + alpha dQ/da(s, mu(s))`` at (N, n) states.

    ``mu(s)`` is evaluated in ``precision``; dQ/da as :func:`action_gradient` says. With
    ``action_bound`` > 0 the targets are clipped to it (:class:`DPGSettings`).
    """
    dtype = dtype_of(precision)
    greedy = batch_forward(_flat(actor, dtype), _sizes(actor), _rows(states, dtype))
    gradient = action_gradient(critic, states, greedy, method, step, precision)
    targets: np.ndarray = _bounded(greedy.astype(np.float64) + alpha * gradient, action_bound)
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
    precision = settings.precision
    bootstrap_actor, bootstrap_critic = actor, critic
    if settings.uses_targets:
        if learner.target_actor is None or learner.target_critic is None:
            learner.copy_targets()
        assert learner.target_actor is not None
        assert learner.target_critic is not None
        bootstrap_actor, bootstrap_critic = learner.target_actor, learner.target_critic
    bound = settings.action_bound
    q_target = critic_targets(
        bootstrap_actor, bootstrap_critic, batch, settings.gamma, precision, bound
    )
    mu_target = actor_targets(
        actor,
        critic,
        batch["states"],
        alpha,
        settings.gradient,
        settings.finite_difference_step,
        precision,
        bound,
    )
    critic_inputs = np.concatenate([batch["states"], batch["actions"]], axis=1)
    critic_loss = fit(
        learner.critic, critic_inputs, q_target, critic_order, settings.batch_size, precision
    )
    actor_loss = 0.0
    if alpha > 0.0:
        actor_loss = fit(
            learner.actor, batch["states"], mu_target, actor_order, settings.batch_size, precision
        )
    if settings.uses_targets:
        learner.follow(settings.target_rate)
    return UpdateResult(critic_loss=critic_loss, actor_loss=actor_loss)
