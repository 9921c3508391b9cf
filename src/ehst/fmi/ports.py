"""The ports of an ehst FMU slave: :class:`Port` (a declared scalar or vector), :class:`Pool`
(the float storage of the Real ports) and the vector-element naming ``name[k]`` (1-based) that
every FMU, SSP and cross-check file of ehst uses."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..physics.jit import kernel

#: ``name[k]``: element k (1-based) of the vector port ``name`` (groups: name, k)
VECTOR_ELEMENT = re.compile(r"^(.+)\[(\d+)\]$")


@dataclass
class Port:
    """One declared port: an input, output or parameter, scalar (size None) or vector."""

    name: str
    causality: str  # "parameter", "input", "output"
    size: int | None
    units: tuple[str, ...]
    description: str
    depends_on: tuple[str, ...] = ()
    low: float | None = None
    high: float | None = None
    pattern: dict | None = None  # outputs: input name -> bool matrix, or None for "all"

    def scalar_names(self) -> list[str]:
        """FMI names: ``name`` for a scalar, ``name[1]``..``name[n]`` for a vector."""
        if self.size is None:
            return [self.name]
        return [f"{self.name}[{k + 1}]" for k in range(self.size)]


class RealSlot(NamedTuple):
    """Where the value of one Real scalar of a slave lives: ``values[index]`` of a pool
    array, of port ``port``; ``is_input``: a write may go there."""

    values: np.ndarray
    index: int
    port: str
    is_input: bool


class Pool:
    """Float64 storage of one kind of Real port: each port a slice of a shared array, in
    declaration order (a new array of at least ``CHUNK`` values when one is full)."""

    CHUNK = 256

    def __init__(self):
        self._arrays: list[np.ndarray] = []
        self._used = 0
        self._filled: list[np.ndarray] = []  # the used part of each array

    def take(self, n: int) -> tuple[np.ndarray, np.ndarray, int]:
        """(a view of n values, the array it is in, its offset there)."""
        if not self._arrays or self._used + n > len(self._arrays[-1]):
            self._arrays.append(np.zeros(max(self.CHUNK, n)))
            self._filled.append(self._arrays[-1][:0])
            self._used = 0
        store, offset = self._arrays[-1], self._used
        self._used += n
        self._filled[-1] = store[:self._used]
        return store[offset:self._used], store, offset

    def all_finite(self) -> bool:
        """True if every value taken is finite (one compiled loop per array)."""
        for values in self._filled:
            if not all_finite(values):
                return False
        return True


@kernel
def all_finite(values) -> bool:
    """True if every value of the float array is finite: a compiled loop, 0.2 us for a port
    pool (numpy's isfinite().all() costs 1 us; a v.v shortcut would warn on overflow, which
    a host running with warnings as errors would turn into an exception in a callback)."""
    for value in values.flat:
        if not math.isfinite(value):
            return False
    return True


@kernel
def any_nonzero(values) -> bool:
    """True if some value of the float array is not zero (NaN counts): a compiled loop,
    0.2 us against 1.5 us for numpy's ``any()`` on a port."""
    for value in values.flat:
        if value != 0.0:
            return True
    return False
