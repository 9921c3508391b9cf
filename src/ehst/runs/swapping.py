"""``--swap NAME=FMU`` as ``ehst run``, ``compare`` and ``iterate`` apply it: the scenario with
the FMU swapped in, less what the new FMU does not have.

* a scenario parameter of the component the new FMU does not declare is dropped;
* a connection into an input of the component the new FMU does not have is dropped (a
  controller that needs no ``acc_ref`` simply does not get it);

each with one warning naming what was dropped. A connection *from* an output the new FMU
lacks stays an error (``resolve_system`` reports it): something needs that signal.
"""

from __future__ import annotations

import dataclasses
from types import MappingProxyType

from ..cosim.interface import FmuInterface, FmuLoadError
from ..cosim.system import builtin_or_file
from ..scenario.overrides import parse_swap
from .loading import load_any

__all__ = ["keep_declared_inputs", "keep_declared_parameters", "swapped_scenario"]


def swapped_scenario(path, overrides, swaps) -> tuple[object, list[str]]:
    """The scenario of ``path`` with ``overrides`` and ``swaps`` applied and each swapped
    component's undeclared parameters and inputs dropped; the warnings saying what was."""
    scenario = load_any(path, overrides, swaps)
    notes = []
    for item in swaps:
        name = (parse_swap(item) if isinstance(item, str) else item)[0]
        scenario, dropped = keep_declared_parameters(scenario, name)
        if dropped:
            notes.append(f"{name}: the swapped-in FMU declares no parameter(s) "
                         f"{', '.join(dropped)}: not applied")
        scenario, cut = keep_declared_inputs(scenario, name)
        if cut:
            notes.append(f"{name}: the swapped-in FMU has no input(s) {', '.join(cut)}: "
                         "their connections are dropped")
    return scenario, notes


def _interface(scenario, name: str) -> FmuInterface | None:
    """The model description of component ``name``'s FMU, or None (resolve_system reports
    an FMU that cannot be read, with the key)."""
    try:
        return FmuInterface.read(builtin_or_file(scenario.component(name)))
    except FmuLoadError:
        return None


def keep_declared_parameters(scenario, name: str):
    """Drop the parameters of component ``name`` its (swapped-in) FMU does not declare."""
    spec = scenario.component(name)
    interface = _interface(scenario, name)
    if interface is None:
        return scenario, []
    declared = {p.name for p in interface.ports_of("parameter")}
    kept = {k: v for k, v in spec.parameters.items() if k in declared}
    dropped = sorted(set(spec.parameters) - set(kept))
    if not dropped:
        return scenario, []
    spec = dataclasses.replace(spec, parameters=MappingProxyType(kept))
    components = tuple(spec if c.name == name else c for c in scenario.components)
    return dataclasses.replace(scenario, components=components), dropped


def keep_declared_inputs(scenario, name: str):
    """Drop the connections into inputs of component ``name`` its FMU does not have; the
    scenario and the names of those inputs (in the scenario's order)."""
    interface = _interface(scenario, name)
    if interface is None:
        return scenario, []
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
