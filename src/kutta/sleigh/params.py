"""Parameters of the dissipative Chaplygin sleigh (paper eqs. 6-10).

The sleigh is dimensionless. Its five parameters, with the paper's symbols:

========================  ======  ===============================================
field                     paper   meaning
========================  ======  ===============================================
``mass``                  m       mass
``inertia``               I       yaw moment of inertia about the centre of mass C
``constraint_distance``   b       distance from C back to the knife edge P
``damping_u``             c_u     viscous damping of the longitudinal speed u
``damping_omega``         c_w     viscous damping of the yaw rate omega
========================  ======  ===============================================
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from kutta import checks
from kutta.errors import ParameterError
from kutta.fileio import read_toml_table

#: Names accepted by :meth:`SleighParams.preset` and by the environments' ``params``.
PRESET_NAMES = ("low-speed", "high-speed")

#: Paper symbols accepted as aliases of the field names in TOML files.
_SYMBOL_ALIASES = {
    "m": "mass",
    "I": "inertia",
    "b": "constraint_distance",
    "c_u": "damping_u",
    "c_w": "damping_omega",
}


@dataclass(frozen=True)
class SleighParams:
    """Validated, immutable parameters ``(m, I, b, c_u, c_w)`` of the Chaplygin sleigh.

    Mass, inertia and ``b`` must be finite and positive; the two dampings finite and
    non-negative.

    >>> SleighParams.preset("low-speed").mass
    0.93
    """

    mass: float
    inertia: float
    constraint_distance: float
    damping_u: float
    damping_omega: float

    def __post_init__(self) -> None:
        for name in ("mass", "inertia", "constraint_distance"):
            object.__setattr__(self, name, checks.positive(name, getattr(self, name)))
        for name in ("damping_u", "damping_omega"):
            object.__setattr__(self, name, checks.non_negative(name, getattr(self, name)))

    @property
    def effective_inertia(self) -> float:
        """``I + m b^2``, the yaw inertia about the constraint point P (eq. 7)."""
        return self.inertia + self.mass * self.constraint_distance**2

    @classmethod
    def low_speed(cls) -> SleighParams:
        """The paper's low-speed surrogate, fitted to the swimmer at ``tau = sin t``."""
        return cls(
            mass=0.93,
            inertia=0.98,
            constraint_distance=0.068,
            damping_u=0.041,
            damping_omega=0.0043,
        )

    @classmethod
    def high_speed(cls) -> SleighParams:
        """The paper's high-speed surrogate, fitted to the swimmer at ``tau = 1.2 sin t``."""
        return cls(
            mass=0.36, inertia=0.93, constraint_distance=0.17, damping_u=0.026, damping_omega=0.058
        )

    @classmethod
    def preset(cls, name: str) -> SleighParams:
        """The preset called ``name``, one of :data:`PRESET_NAMES`."""
        if name == "low-speed":
            return cls.low_speed()
        if name == "high-speed":
            return cls.high_speed()
        raise ParameterError(
            f"unknown sleigh preset {name!r}; allowed: {', '.join(map(repr, PRESET_NAMES))}"
        )

    @classmethod
    def from_mapping(cls, values: dict[str, Any], source: str = "parameters") -> SleighParams:
        """Build from a mapping of field names (or the paper's symbols) to numbers."""
        resolved: dict[str, Any] = {}
        fields = {f.name for f in dataclasses.fields(cls)}
        for key, value in values.items():
            name = _SYMBOL_ALIASES.get(key, key)
            if name not in fields:
                raise ParameterError(
                    f"{source}: unknown sleigh parameter {key!r}; allowed: "
                    f"{', '.join(sorted(fields))} (or the symbols m, I, b, c_u, c_w)"
                )
            if name in resolved:
                raise ParameterError(f"{source}: sleigh parameter {name!r} given twice")
            resolved[name] = value
        missing = fields - resolved.keys()
        if missing:
            raise ParameterError(
                f"{source}: missing sleigh parameter(s) {', '.join(sorted(missing))}"
            )
        return cls(**resolved)

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> SleighParams:
        """Read parameters from the ``[sleigh]`` table of a TOML file (see :meth:`to_toml`)."""
        table = read_toml_table(path, "sleigh", "sleigh parameter file", "with the five parameters")
        return cls.from_mapping(table, source=str(Path(path)))

    def to_toml(self) -> str:
        """The parameters as a TOML document with a ``[sleigh]`` table."""
        lines = ["[sleigh]"]
        lines += [f"{f.name} = {getattr(self, f.name)!r}" for f in dataclasses.fields(self)]
        return "\n".join(lines) + "\n"

    def as_dict(self) -> dict[str, float]:
        """The five parameters by field name."""
        return dataclasses.asdict(self)


def resolve_params(params: SleighParams | str | os.PathLike[str]) -> SleighParams:
    """Accept a :class:`SleighParams`, a preset name, or the path of a TOML parameter file."""
    if isinstance(params, SleighParams):
        return params
    if isinstance(params, str) and params in PRESET_NAMES:
        return SleighParams.preset(params)
    if isinstance(params, str | os.PathLike) and str(params).endswith(".toml"):
        return SleighParams.from_toml(params)
    raise ParameterError(
        f"params must be a SleighParams, a preset name ({', '.join(PRESET_NAMES)}) or the "
        f"path of a .toml file, got {params!r}"
    )
