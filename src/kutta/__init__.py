"""kutta: physics-informed reinforcement learning for fish-like swimming robots.

Importing kutta registers its Gymnasium environments (``kutta/Sleigh-v0``).
"""

from kutta._version import __version__
from kutta.envs.registration import register_envs

register_envs()

__all__ = ["__version__"]
