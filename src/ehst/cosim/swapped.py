"""What a swapped-in FMU keeps of the component it replaces (``--swap NAME=FMU``, applied by
:func:`~ehst.cosim.system.resolve_system` to the components it is told were swapped):

* a scenario parameter of the component the new FMU does not declare is dropped;
* a connection into an input of the component the new FMU does not have is dropped (a
  controller that needs no ``acc_ref`` simply does not get it);

each with one warning naming what was dropped. A connection *from* an output the new FMU
lacks stays an error (the resolution reports it): something needs that signal.
"""

from __future__ import annotations

import dataclasses
from types import MappingProxyType

from .interface import FmuInterface

__all__ = ["kept_for_swaps"]


def kept_for_swaps(scenario, interfaces: dict[str, FmuInterface], swapped) -> tuple:
    """``scenario`` less what the FMUs of the ``swapped`` components (by name, read in
    ``interfaces``) lack; the warnings saying what was dropped."""
    notes = []
    for name in swapped:
        interface = interfaces.get(name)
        if interface is None:
            continue
        scenario, dropped = _keep_declared_parameters(scenario, name, interface)
        if dropped:
            notes.append(f"{name}: the swapped-in FMU declares no parameter(s) "
                         f"{', '.join(dropped)}: not applied")
        scenario, cut = _keep_declared_inputs(scenario, name, interface)
        if cut:
            notes.append(f"{name}: the swapped-in FMU has no input(s) {', '.join(cut)}: "
                         "their connections are dropped")
    return scenario, notes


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
