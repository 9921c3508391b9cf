"""Preparing a run, as every command does it: a scenario file (TOML or SSP) with its
``--set`` overrides and ``--swap`` replacements, into a checked system and the warnings to
print (:class:`PreparedRun`). Nothing is written and no FMU is loaded yet.

A swapped-in FMU keeps what it can of the component it replaces:

* a scenario parameter of the component the new FMU does not declare is dropped;
* a connection into an input of the component the new FMU does not have is dropped (a
  controller that needs no ``acc_ref`` simply does not get it);

each with one warning naming what was dropped. A connection *from* an output the new FMU
lacks stays an error (``resolve_system`` reports it): something needs that signal.

Each model description is read once (the swap's trimming and the resolution share the
interfaces read), and the algebraic-loop check of the gauss-seidel order is part of it.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from types import MappingProxyType
from typing import NamedTuple

from ..cosim.interface import FmuInterface, FmuLoadError
from ..cosim.plan import check_order
from ..cosim.system import System, builtin_or_file, resolve_system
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
    scenario = load_any(path, overrides, swaps)
    interfaces: dict[Path, FmuInterface] = {}
    notes = []
    for item in swaps:
        name = (parse_swap(item) if isinstance(item, str) else item)[0]
        interface = _interface(scenario, name, interfaces)
        if interface is None:  # resolve_system reports the FMU that cannot be read
            continue
        scenario, dropped = _keep_declared_parameters(scenario, name, interface)
        if dropped:
            notes.append(f"{name}: the swapped-in FMU declares no parameter(s) "
                         f"{', '.join(dropped)}: not applied")
        scenario, cut = _keep_declared_inputs(scenario, name, interface)
        if cut:
            notes.append(f"{name}: the swapped-in FMU has no input(s) {', '.join(cut)}: "
                         "their connections are dropped")
    return prepare_scenario(scenario, notes, interfaces)


def prepare_scenario(scenario, notes=(), interfaces=None) -> PreparedRun:
    """The checked run of a loaded ``scenario`` (``notes``: warnings so far; ``interfaces``:
    model descriptions already read, by path)."""
    system = resolve_system(scenario, interfaces=interfaces)
    check_order(system)
    return PreparedRun(system, (*notes, *system.notes))


def _interface(scenario, name: str, interfaces: dict) -> FmuInterface | None:
    """The model description of component ``name``'s FMU (read into ``interfaces``), or
    None for one that cannot be read."""
    try:
        path = Path(builtin_or_file(scenario.component(name)))
        if path not in interfaces:
            interfaces[path] = FmuInterface.read(path)
    except FmuLoadError:
        return None
    return interfaces[path]


def _keep_declared_parameters(scenario, name: str, interface: FmuInterface):
    """Drop the parameters of component ``name`` its (swapped-in) FMU does not declare."""
    spec = scenario.component(name)
    declared = {p.name for p in interface.ports_of("parameter")}
    kept = {k: v for k, v in spec.parameters.items() if k in declared}
    dropped = sorted(set(spec.parameters) - set(kept))
    if not dropped:
        return scenario, []
    spec = dataclasses.replace(spec, parameters=MappingProxyType(kept))
    components = tuple(spec if c.name == name else c for c in scenario.components)
    return dataclasses.replace(scenario, components=components), dropped


def _keep_declared_inputs(scenario, name: str, interface: FmuInterface):
    """Drop the connections into inputs of component ``name`` its FMU does not have; the
    scenario and the names of those inputs (in the scenario's order)."""
    declared = {p.name for p in interface.ports_of("input")}
    declared |= {s.name for p in interface.ports_of("input") for s in p.scalars}
    kept, cut = [], []
    for conn in scenario.connections:
        if conn.target.component == name and conn.target.variable not in declared:
            cut.append(conn.target.variable)
        else:
            kept.append(conn)
    if not cut:
        return scenario, []
    return dataclasses.replace(scenario, connections=tuple(kept)), cut
