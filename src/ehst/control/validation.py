"""Exception types and range checks shared by the control blocks."""

from __future__ import annotations

import math

from ..errors import EhstError


class ControlParameterError(ValueError, EhstError):
    """A controller or reference parameter outside its allowed range (the message names it)."""


class ReferenceSignalError(ControlParameterError):
    """A reference-signal parameter that is invalid (the message names it and its range)."""


class RecordError(ReferenceSignalError):
    """A ground-motion record that cannot be read (the message names the file and line)."""


def check_range(
    name: str,
    value: float,
    low: float,
    high: float = math.inf,
    *,
    unit: str = "",
    low_inclusive: bool = False,
    high_inclusive: bool = True,
    error: type[ControlParameterError] = ControlParameterError,
) -> float:
    """Return ``float(value)`` if it is finite and inside the range, else raise ``error``.

    Parameters
    ----------
    name : parameter name used in the message.
    value : the value to check (any unit; ``unit`` is only printed).
    low, high : range bounds; ``high`` may be ``inf``.
    low_inclusive, high_inclusive : whether the bounds themselves are allowed.
    error : the exception type raised.
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise error(f"parameter '{name}' = {value!r} is not a number") from None
    low_ok = v >= low if low_inclusive else v > low
    high_ok = v <= high if high_inclusive else v < high
    if not (math.isfinite(v) and low_ok and high_ok):
        lb = "[" if low_inclusive else "("
        if math.isinf(high):
            hb = "inf)"
        else:
            hb = f"{high:g}" + ("]" if high_inclusive else ")")
        suffix = f" {unit}" if unit else ""
        raise error(
            f"parameter '{name}' = {value!r} is out of range: expected a finite value in "
            f"{lb}{low:g}, {hb}{suffix}"
        )
    return v
