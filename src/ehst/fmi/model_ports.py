"""The one reading of a model description's variables as ports, for the master
(:mod:`ehst.cosim.interface`) and for ``ehst info``/``validate`` (:mod:`ehst.fmi.fmu_info`).

Structured scalars ``name[1]`` .. ``name[n]`` (:data:`ehst.fmi.ports.VECTOR_ELEMENT`) of one
causality and type, indices 1..n without a gap, form one vector port ``name`` (unless a scalar
is called ``name`` itself); the elements of anything else stay ports one by one. Every scalar
is addressable by its own name, a vector's elements included. (The slave side declares its
ports with :class:`ehst.fmi.ports.Port`.)
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from .ports import VECTOR_ELEMENT

__all__ = ["Port", "Scalar", "group_ports", "listed_ports", "read_scalars"]


@dataclass(frozen=True)
class Scalar:
    """One FMI scalar variable."""

    name: str
    vr: int
    type: str  # "Real", "Integer", "Boolean", "String", "Enumeration"
    causality: str
    variability: str
    unit: str | None
    start: object = None  # the start value as its FMI type (None: none)
    description: str = ""
    low: float | None = None  # the declared min (Real, Integer), None: none
    high: float | None = None  # the declared max


@dataclass(frozen=True)
class Port:
    """A scalar variable or a whole structured vector ``name[1..n]`` of one causality/type."""

    name: str
    causality: str
    type: str
    scalars: tuple[Scalar, ...]
    vector: bool

    @property
    def size(self) -> int:
        return len(self.scalars)

    @property
    def vrs(self) -> tuple[int, ...]:
        return tuple(s.vr for s in self.scalars)

    @property
    def units(self) -> tuple[str | None, ...]:
        return tuple(s.unit for s in self.scalars)

    @property
    def starts(self) -> tuple:
        return tuple(s.start for s in self.scalars)

    @property
    def description(self) -> str:
        """The first scalar's description (a vector's without its trailing ``[1]``)."""
        text = self.scalars[0].description
        return re.sub(r"\s*\[1\]$", "", text) if self.vector else text

    @property
    def label(self) -> str:
        """E.g. ``'pose[1..6]'``, or the scalar's name."""
        return f"{self.name}[1..{self.size}]" if self.vector else self.name

    def describe(self) -> str:
        """E.g. ``'output pose[6] (Real)'``."""
        shape = f"[{self.size}]" if self.vector else ""
        return f"{self.causality} {self.name}{shape} ({self.type})"


def read_scalars(model_description) -> list[Scalar]:
    """Every model variable of fmpy's ``model_description``, in its order."""
    return [_scalar(v) for v in model_description.modelVariables]


def group_ports(scalars: list[Scalar]) -> dict[str, Port]:
    """Name -> port: the vectors by their base name, plus every scalar by its own name."""
    ports: dict[str, Port] = {}
    groups: dict[str, list[tuple[int, Scalar]]] = {}
    for s in scalars:
        ports[s.name] = Port(s.name, s.causality, s.type, (s,), vector=False)
        match = VECTOR_ELEMENT.match(s.name)
        if match:
            groups.setdefault(match.group(1), []).append((int(match.group(2)), s))
    for base, members in groups.items():
        members.sort(key=lambda member: member[0])
        indices = [k for k, _ in members]
        kinds = {(s.causality, s.type) for _, s in members}
        if base in ports or indices != list(range(1, len(members) + 1)) or len(kinds) != 1:
            continue  # not a clean vector: its elements stay addressable one by one
        causality, kind = kinds.pop()
        ports[base] = Port(base, causality, kind, tuple(s for _, s in members), vector=True)
    return ports


def listed_ports(ports: dict[str, Port]) -> list[Port]:
    """The top-level ports (vectors whole, not their elements), in value-reference order."""
    elements = {s for p in ports.values() if p.vector for s in p.scalars}
    result = [p for p in ports.values() if p.vector or p.scalars[0] not in elements]
    return sorted(result, key=lambda p: p.scalars[0].vr)


def _scalar(variable) -> Scalar:
    unit = getattr(variable, "unit", None)
    declared = getattr(variable, "declaredType", None)
    if unit is None and declared is not None:
        unit = getattr(declared, "unit", None)
    return Scalar(variable.name, int(variable.valueReference), variable.type,
                  variable.causality or "local", variable.variability or "continuous", unit,
                  _typed(variable.start, variable.type), variable.description or "",
                  _bound(getattr(variable, "min", None)), _bound(getattr(variable, "max", None)))


def _bound(text) -> float | None:
    """A min/max attribute as a number (None where absent or unreadable)."""
    try:
        return None if text is None else float(text)
    except ValueError:
        return None


def _typed(start, kind: str):
    """A start value as its FMI type (fmpy keeps the attribute text)."""
    if start is None or not isinstance(start, str):
        return start
    try:
        if kind == "Real":
            return float(start)
        if kind in ("Integer", "Enumeration"):
            return int(start)
    except ValueError:
        return start
    if kind == "Boolean":
        return start in ("true", "1")
    return start
