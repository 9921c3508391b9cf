"""Unit definitions as SSP and FMI 2.0 write them: SI base exponents, factor and offset.

A value ``v`` in a unit is ``factor * v + offset`` in the base unit ``kg^a m^b s^c ...``.
Two units are *compatible* when their exponents agree, and *equal* when factor and offset
agree too. ehst never converts: a connection is accepted only between equal units.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..fmi.units import BASE, UnitError, base_exponents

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
