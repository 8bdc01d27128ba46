"""stable-baselines3 is optional: kutta's baselines import it only when they run."""

from __future__ import annotations

import importlib
import importlib.util
from types import ModuleType

from kutta.errors import ParameterError

#: The optional extra that installs stable-baselines3 with kutta.
EXTRA = "baselines"
#: The message of a missing stable-baselines3.
MISSING = (
    "the SB3 baselines need stable-baselines3, which is not installed: install kutta's "
    f"optional extra {EXTRA!r} (pip install 'kutta[{EXTRA}]') or pip install "
    "'stable-baselines3>=2.3'"
)


def available() -> bool:
    """True if stable-baselines3 can be imported."""
    return importlib.util.find_spec("stable_baselines3") is not None


def require() -> ModuleType:
    """The ``stable_baselines3`` module, or a ParameterError naming the optional extra."""
    try:
        return importlib.import_module("stable_baselines3")
    except ImportError:
        raise ParameterError(MISSING) from None
