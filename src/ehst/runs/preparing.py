"""Preparing a run, as every command does it: a scenario file (TOML or SSP) with its
``--set`` overrides and ``--swap`` replacements, into a checked system and the warnings to
print (:class:`PreparedRun`). Nothing is written and no FMU is loaded yet.

One descent through the layers: the file is loaded (:func:`.loading.load_any`), then resolved
against its FMUs' model descriptions, each read once (:func:`ehst.cosim.system.resolve_system`:
a swapped-in FMU keeps only the parameters and input connections it has, with a warning;
a built-in Specimen's parameters are checked as its FMU checks them), then its gauss-seidel
order is checked for algebraic loops (:func:`ehst.cosim.plan.check_order`).
"""

from __future__ import annotations

from typing import NamedTuple

from ..cosim.plan import check_order
from ..cosim.system import System, resolve_system
from ..scenario.overrides import parse_swap
from .loading import load_any

__all__ = ["PreparedRun", "prepare", "prepare_scenario"]


class PreparedRun(NamedTuple):
    """A checked system and the warnings of its swaps and resolution (for stderr)."""

    system: System
    notes: tuple[str, ...]


def prepare(path, overrides=(), swaps=()) -> PreparedRun:
    """The checked run of the scenario file ``path`` with ``overrides`` (``--set``) and
    ``swaps`` (``--swap``) applied; raises ScenarioError (every problem found) or
    AlgebraicLoopError."""
    swapped = [(parse_swap(item) if isinstance(item, str) else item)[0] for item in swaps]
    return prepare_scenario(load_any(path, overrides, swaps), swapped)


def prepare_scenario(scenario, swapped=()) -> PreparedRun:
    """The checked run of a loaded ``scenario`` (``swapped``: the names of the components a
    ``--swap`` replaced)."""
    system = resolve_system(scenario, swapped=swapped)
    check_order(system)
    return PreparedRun(system, system.notes)
