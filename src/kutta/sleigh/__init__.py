"""The dissipative Chaplygin sleigh with an internal reaction wheel (paper eqs. 6-10)."""

from kutta.sleigh.dynamics import (
    STATE_FIELDS,
    STATE_SIZE,
    constraint_point,
    kinetic_energy,
    reduced_velocity_derivative,
    state_derivative,
)
from kutta.sleigh.integrate import DEFAULT_SUBSTEPS, advance, simulate
from kutta.sleigh.params import PRESET_NAMES, SleighParams, resolve_params

__all__ = [
    "DEFAULT_SUBSTEPS",
    "PRESET_NAMES",
    "STATE_FIELDS",
    "STATE_SIZE",
    "SleighParams",
    "advance",
    "constraint_point",
    "kinetic_energy",
    "reduced_velocity_derivative",
    "resolve_params",
    "simulate",
    "state_derivative",
]
