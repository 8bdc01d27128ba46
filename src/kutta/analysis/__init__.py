"""Analyses of forced trajectories in reduced velocity space, for the sleigh and the swimmer.

Pure numpy on samples ``(t, u, omega)``: :func:`analyse` summarises a limit cycle (mean
speed, amplitudes, period), :func:`cycle_shape` says whether it is an open figure-8.
"""

from kutta.analysis.cycle_shape import CycleShape, cycle_shape
from kutta.analysis.limit_cycle import (
    LIMIT_CYCLE_DURATION,
    LIMIT_CYCLE_WINDOW,
    LimitCycle,
    analyse,
    settling,
)

__all__ = [
    "LIMIT_CYCLE_DURATION",
    "LIMIT_CYCLE_WINDOW",
    "CycleShape",
    "LimitCycle",
    "analyse",
    "cycle_shape",
    "settling",
]
