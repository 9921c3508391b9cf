"""A scenario's parameter values against the ``min``/``max`` its FMU declares: a value out of
range is refused when the scenario is resolved (before any FMU is instantiated), with the
range in the message, as the FMU would refuse it at initialization."""

from __future__ import annotations

import math

from .interface import Port

__all__ = ["range_problem"]


def range_problem(name: str, port: Port, values) -> str | None:
    """Why ``values`` (one per scalar of ``port``, already of its type) are out of the
    declared range, or None; Real and Integer parameters only."""
    if port.type not in ("Real", "Integer"):
        return None
    for scalar, value in zip(port.scalars, values, strict=True):
        low = -math.inf if scalar.low is None else scalar.low
        high = math.inf if scalar.high is None else scalar.high
        if scalar.low is None and scalar.high is None:
            continue
        if not (math.isfinite(value) and low <= value <= high):
            kind = "an integer" if port.type == "Integer" else "a finite value"
            unit = f" {scalar.unit}" if scalar.unit and scalar.unit != "1" else ""
            return (f"'{name}' = {value!r} is out of range: expected {kind} in "
                    f"[{low:g}, {high:g}]{unit} (the FMU's min/max)")
    return None
