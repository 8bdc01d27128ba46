"""kutta: physics-informed reinforcement learning for fish-like swimming robots.

Importing kutta registers its Gymnasium environments (``kutta/Sleigh-v0``).
``kutta.Policy`` (:mod:`kutta.policy`) loads a trained policy; it is imported on first use,
so ``import kutta`` stays light.
"""

from typing import TYPE_CHECKING, Any

from kutta._version import __version__
from kutta.envs.registration import register_envs

if TYPE_CHECKING:
    from kutta.policy import Policy

register_envs()

__all__ = ["Policy", "__version__"]


def __getattr__(name: str) -> Any:
    if name == "Policy":
        from kutta.policy import Policy

        return Policy
    raise AttributeError(f"module 'kutta' has no attribute {name!r}")
