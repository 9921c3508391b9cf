"""Units in ehst: unit strings (``"m/s2"``, ``"N.s/m"``, ``"m3/(s.Pa)"``) -> FMI 2.0 BaseUnit
exponents, the unit definitions SSP and FMI 2.0 write (SI base exponents, factor, offset), and
the units of a pose vector.

A value ``v`` in a unit is ``factor * v + offset`` in the base unit ``kg^a m^b s^c ...``.
Two units are *compatible* when their exponents agree, and *equal* when factor and offset
agree too. ehst never converts: a connection is accepted only between equal units.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..errors import EhstError

BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

# derived unit -> base exponents
_SYMBOLS: dict[str, dict[str, int]] = {
    "kg": {"kg": 1},
    "m": {"m": 1},
    "s": {"s": 1},
    "A": {"A": 1},
    "K": {"K": 1},
    "mol": {"mol": 1},
    "cd": {"cd": 1},
    "rad": {"rad": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "Hz": {"s": -1},
    "J": {"kg": 1, "m": 2, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3},
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
}
_TOKEN = re.compile(r"^([A-Za-z]+)(-?\d+)?$")


class UnitError(ValueError, EhstError):
    """A unit string this module cannot parse."""


def _add_product(text: str, sign: int, out: dict[str, int]) -> None:
    text = text.strip()
    if text.startswith("(") and text.endswith(")"):
        text = text[1:-1]
    if text in ("", "1"):
        return
    for token in text.split("."):
        match = _TOKEN.match(token)
        if not match or match.group(1) not in _SYMBOLS:
            raise UnitError(f"unknown unit token '{token}' (known: {', '.join(_SYMBOLS)})")
        power = int(match.group(2) or 1) * sign
        for base, exponent in _SYMBOLS[match.group(1)].items():
            out[base] = out.get(base, 0) + exponent * power


def base_exponents(unit: str) -> dict[str, int]:
    """Exponents of the SI base units (and rad) of ``unit``; ``"1"`` is dimensionless."""
    numerator, _, denominator = unit.partition("/")
    out: dict[str, int] = {}
    _add_product(numerator, 1, out)
    _add_product(denominator, -1, out)
    return {k: v for k, v in out.items() if v != 0}


#: Units of a pose-like vector X Y Z Rx Ry Rz (rotations in rad).
POSE_UNITS = ("m", "m", "m", "rad", "rad", "rad")
#: Units of a wrench Fx Fy Fz Mx My Mz.
WRENCH_UNITS = ("N", "N", "N", "N.m", "N.m", "N.m")


def pose_units(suffix: str = "") -> tuple[str, ...]:
    """Units of a 6-DOF vector and its time derivatives: suffix '/s', '/s2' or '/s3'."""
    return tuple(u + suffix for u in POSE_UNITS)

__all__ = ["BASE", "UnitDefinition", "fmu_unit_definitions", "unit_definition"]


@dataclass(frozen=True)
class UnitDefinition:
    """One unit: its name, SI base exponents (in ``BASE`` order), factor and offset."""

    name: str
    exponents: tuple[int, ...]
    factor: float = 1.0
    offset: float = 0.0

    def compatible(self, other: UnitDefinition) -> bool:
        """Same physical dimension (same base exponents)."""
        return self.exponents == other.exponents

    def equal(self, other: UnitDefinition) -> bool:
        """The same unit: no conversion needed between them."""
        return self.compatible(other) and (self.factor, self.offset) == (other.factor,
                                                                         other.offset)

    def base_attributes(self) -> dict[str, str]:
        """Attributes of an FMI/SSP ``BaseUnit`` element (zeros and defaults left out)."""
        attributes = {k: str(e) for k, e in zip(BASE, self.exponents, strict=True) if e}
        if self.factor != 1.0:
            attributes["factor"] = repr(self.factor)
        if self.offset != 0.0:
            attributes["offset"] = repr(self.offset)
        return attributes

    @classmethod
    def from_attributes(cls, name: str, attributes) -> UnitDefinition:
        """From a ``BaseUnit`` element's attributes (absent exponents are 0); ValueError if
        one is not a number."""
        exponents = tuple(int(attributes.get(k, 0)) for k in BASE)
        return cls(name, exponents, float(attributes.get("factor", 1.0)),
                   float(attributes.get("offset", 0.0)))


def unit_definition(name: str) -> UnitDefinition | None:
    """The definition ehst's unit parser gives ``name`` (``"m/s2"``, ``"N"``), or None if the
    name uses a symbol it does not know."""
    try:
        exponents = base_exponents(name)
    except UnitError:
        return None
    return UnitDefinition(name, tuple(exponents.get(k, 0) for k in BASE))


def fmu_unit_definitions(model_description) -> dict[str, UnitDefinition]:
    """Unit name -> definition from an fmpy model description's ``UnitDefinitions``."""
    result = {}
    for unit in model_description.unitDefinitions:
        base = unit.baseUnit
        if base is None:
            result[unit.name] = UnitDefinition(unit.name, (0,) * len(BASE))
            continue
        result[unit.name] = UnitDefinition(
            unit.name, tuple(int(getattr(base, k)) for k in BASE), float(base.factor),
            float(base.offset))
    return result
