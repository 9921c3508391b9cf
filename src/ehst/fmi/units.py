"""Unit strings (``"m/s2"``, ``"N.s/m"``, ``"m3/(s.Pa)"``) -> FMI 2.0 BaseUnit exponents."""

from __future__ import annotations

import re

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
