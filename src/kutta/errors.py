"""Exceptions raised by kutta.

Every error that reaches a user names what was wrong and what is allowed.
"""

from __future__ import annotations


class KuttaError(Exception):
    """Base class of kutta's own errors."""


class ParameterError(KuttaError, ValueError):
    """A parameter, option or input file holds a value kutta refuses."""


class SimulationError(KuttaError, RuntimeError):
    """A simulation went numerically wrong (NaN, divergence, a residual over its tolerance)."""
