"""A whole scenario as one FMI 2.0 co-simulation FMU, built with the FMU Manipulation Toolbox.

``ehst export-fmu SCENARIO -o loop.fmu [--expose comp.param,...]`` embeds the scenario's FMUs
in an FMU container (``fmu_manipulation_toolbox``'s ``FMUContainer``, whose native runtime
steps the embedded FMUs); this module only decides what goes in:

* **order** (sequential mode): the container steps the embedded FMUs one after the other,
  each one setting its inputs from the latest outputs, stepping, then getting its outputs.
  An FMU placed after the FMUs it reads sees their outputs of the same step; one placed
  before them sees those of the previous step: a *one-step delay*. The order here is a
  topological order of the links into inputs that some output depends on directly (ModelStructure):
  the only links left going backwards, keeping the one-step delay, end at inputs that feed
  no output directly (the plant's valve currents), where ehst's gauss-seidel master also
  applies the value of the communication point at the start of the step. An FMU whose
  outputs form independent groups (each output declares its direct dependencies, and no
  group shares an input) that the wiring needs at two places of the order is embedded once
  per group, with the same parameters: the DofMapping's measurement side (strokes to
  pose) and command side (DOF currents to valve currents). That split assumes the groups
  share no state; ehst's DofMapping is static kinematics;
* **outputs**: every output the scenario's ``[record]`` and ``[metrics]`` name, as
  ``component.variable[k]``;
* **parameters**: the scenario's values (``loop_delay_steps`` included) as start values of
  the embedded FMUs; ``expose`` names ``component.parameter`` to make settable from the host
  instead, as container parameters of the same name, whose start value is the scenario's;
* **experiment**: the scenario's start, stop and step.

Parallel mode (``sequential=False``, the toolbox's default) steps every FMU from the outputs
of the previous step: every link keeps a one-step delay, ehst's ``jacobi``.

Why the toolbox's own ``fmucontainer -container paper.ssp -sequential`` route is not used
(it exposes no outputs and runs in parallel mode): docs/external-tools.md.
"""

from __future__ import annotations

import logging
import os
import shutil
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..cosim.errors import CosimError
from ..cosim.system import System, resolve_system
from ..scenario.model import Scenario
from .container_description import complete_model_description, unit_of


class ContainerExportError(CosimError):
    """The scenario cannot be written as an FMU container (the message says why)."""


@dataclass(frozen=True)
class Instance:
    """One embedded FMU: a component, or one output group of it."""

    name: str  # the container's name for it, e.g. 'mapping' or 'mapping_2'
    component: int  # index in the system
    outputs: frozenset  # output vrs it serves
    inputs: frozenset  # input vrs it is given


@dataclass
class ContainerPlan:
    """What :func:`export_fmu` embeds, in order, and which links go backwards."""

    instances: list[Instance]
    delayed: list[str] = field(default_factory=list)  # 'a.y -> b.u' links of one-step delay
    outputs: list[tuple[int, int, str]] = field(default_factory=list)  # (comp, vr, exposed)

    def describe(self) -> list[str]:
        """Lines for the user: the order, then the delayed links."""
        lines = ["order: " + ", ".join(i.name for i in self.instances)]
        lines += [f"one-step delay: {link}" for link in self.delayed]
        return lines


def container_plan(system: System) -> ContainerPlan:
    """The embedded FMUs in stepping order (sequential mode), and the links of one-step delay.

    Raises
    ------
    ContainerExportError
        If the order cannot keep every link into a direct-feedthrough input forward (a loop
        of direct feedthrough: also refused by ehst's own master).
    """
    instances = _instances(system)
    owner = {}
    for inst in instances:
        for vr in inst.outputs:
            owner[(inst.component, vr)] = inst.name
        for vr in inst.inputs:
            owner[(inst.component, "in", vr)] = inst.name
    direct = _direct_inputs(system)
    edges: dict[str, set] = {i.name: set() for i in instances}
    for link in system.links:
        for s, t in zip(link.source_vrs, link.target_vrs, strict=True):
            if (link.target, t) in direct:
                edges[owner[(link.source, s)]].add(owner[(link.target, "in", t)])
    order = _topological([i.name for i in instances], edges)
    rank = {name: k for k, name in enumerate(order)}
    by_name = {i.name: i for i in instances}
    delayed = []
    for link in system.links:
        s, t = link.source_vrs[0], link.target_vrs[0]
        if rank[owner[(link.source, s)]] >= rank[owner[(link.target, "in", t)]]:
            delayed.append(link.label)
    plan = ContainerPlan([by_name[name] for name in order], delayed)
    plan.outputs = _exposed_outputs(system)
    return plan


def container_system(scenario: Scenario, sequential: bool) -> System:
    """The scenario resolved for the container's mode.

    Parallel mode is ehst's jacobi: ``loop_delay_steps``, where the scenario leaves it
    unset, is what :mod:`ehst.cosim.loop_delay` computes for jacobi.

    Sequential mode: each embedded FMU sets its inputs, steps, then gets its outputs, so a
    controller placed after its measurement sources steps from t_k with the inputs of
    t_(k+1), and a direct-feedthrough controller then computes its output from a state that
    already took those inputs: its state runs one step ahead of ehst's gauss-seidel, which
    the paper gains' valve-lag inverse does not tolerate. A controller with a latency holds
    its output computed in the step instead, and the sequential order hands that output on
    within the same step, one step early. So every controller with ``latency_steps`` gets
    the scenario's latency plus one, and ``loop_delay_steps`` stays gauss-seidel's: the
    container then steps the same loop as ``ehst run`` of the scenario.
    """
    from ..cosim.interface import ParameterAssignment
    from ..cosim.loop_delay import LATENCY, latency_of

    algorithm = "gauss-seidel" if sequential else "jacobi"
    scenario = replace(scenario, simulation=replace(scenario.simulation, algorithm=algorithm))
    system = resolve_system(scenario)
    if not sequential:
        return system
    components = list(system.components)
    for index, comp in enumerate(components):
        port = comp.interface.port(LATENCY)
        if port is None or port.causality != "parameter":
            continue
        held = ParameterAssignment(LATENCY, port.type, port.vrs, (latency_of(comp) + 1,))
        parameters = tuple(p for p in comp.parameters if p.name != LATENCY) + (held,)
        components[index] = replace(comp, parameters=parameters)
    return replace(system, components=tuple(components))


def _direct_inputs(system: System) -> set:
    """(component, input vr) that some output of the component depends on directly."""
    found = set()
    for c, comp in enumerate(system.components):
        inputs = [p.scalars[0].vr for p in comp.interface.ports.values()
                  if not p.vector and p.causality == "input"]
        for deps in comp.interface.dependencies.values():
            found |= {(c, i) for i in (inputs if deps is None else deps)}
    return found


def _instances(system: System) -> list[Instance]:
    """Every component, split into independent output groups when they are driven by
    different components (the DofMapping: from the plant, and from the controller)."""
    drivers: dict = {}  # (component, input vr) -> driving component
    for link in system.links:
        for t in link.target_vrs:
            drivers[(link.target, t)] = link.source
    result = []
    for c, comp in enumerate(system.components):
        iface = comp.interface
        inputs = frozenset(p.scalars[0].vr for p in iface.ports.values()
                           if not p.vector and p.causality == "input")
        outputs = dict(iface.dependencies)
        groups = _output_groups(outputs) if all(outputs.values()) else []
        merged: dict = {}  # driving components -> (outputs, inputs)
        for outs, ins in groups:
            key = frozenset(drivers.get((c, i)) for i in ins)
            o, i = merged.setdefault(key, (set(), set()))
            o |= outs
            i |= ins
        if len(merged) < 2:
            result.append(Instance(comp.name, c, frozenset(outputs), inputs))
            continue
        parts = sorted(merged.values(), key=lambda g: min(g[0]))
        rest = inputs - set().union(*(ins for _, ins in parts))
        for k, (outs, ins) in enumerate(parts):
            name = comp.name if k == 0 else f"{comp.name}_{k + 1}"
            given = ins | rest if k == 0 else ins
            result.append(Instance(name, c, frozenset(outs), frozenset(given)))
    return result


def _output_groups(outputs: dict) -> list[tuple[set, set]]:
    """Outputs grouped so that no two groups share an input: [(output vrs, input vrs)]."""
    groups: list[tuple[set, set]] = []
    for vr in sorted(outputs):
        deps = set(outputs[vr])
        joined = [g for g in groups if g[1] & deps]
        outs, ins = {vr}, deps
        for g in joined:
            outs |= g[0]
            ins |= g[1]
            groups.remove(g)
        groups.append((outs, ins))
    return groups


def _topological(names: list[str], edges: dict[str, set]) -> list[str]:
    indegree = dict.fromkeys(names, 0)
    for succs in edges.values():
        for s in succs:
            if s in indegree:
                indegree[s] += 1
    order, ready = [], [n for n in names if indegree[n] == 0]
    while ready:
        node = ready.pop(0)
        order.append(node)
        for s in sorted(edges[node], key=names.index):
            indegree[s] -= 1
            if indegree[s] == 0:
                ready.append(s)
    if len(order) < len(names):
        stuck = [n for n in names if n not in order]
        raise ContainerExportError(f"no sequential order: {', '.join(stuck)} form a loop of "
                                   "direct feedthrough")
    return order


def _exposed_outputs(system: System) -> list[tuple[int, int, str]]:
    """(component, output vr, container name) of every recorded or metric output."""
    seen, result = set(), []
    refs = [(r.component, r.vrs, r.causality) for r in system.recorded]
    metrics = system.scenario.metrics
    if metrics.enabled:
        for ref in (metrics.reference_pose, metrics.pose, metrics.reference_acc, metrics.acc):
            c = system.index(ref.component)
            port = system.components[c].interface.port(ref.variable)
            refs.append((c, port.vrs, port.causality))
    for c, vrs, causality in refs:
        if causality != "output":
            continue
        for vr in vrs:
            if (c, vr) not in seen:
                seen.add((c, vr))
                result.append((c, vr, system.scalar_name(c, vr)))
    return result


def _check_expose(system: System, expose) -> list[tuple[int, str, str]]:
    """(component, parameter scalar name, container name) of every ``comp.param``."""
    result = []
    for name in expose:
        component, _, parameter = name.partition(".")
        names = [c.name for c in system.components]
        if component not in names:
            raise ContainerExportError(f"--expose '{name}': no component '{component}' "
                                       f"(components: {', '.join(names)})")
        comp = system.components[names.index(component)]
        port = comp.interface.port(parameter)
        if port is None or port.causality != "parameter":
            raise ContainerExportError(f"--expose '{name}': {comp.interface.model_name} has no "
                                       f"parameter '{parameter}'")
        for scalar in port.scalars:
            result.append((names.index(component), scalar.name, f"{component}.{scalar.name}"))
    return result


def _start_text(value, kind: str) -> str:
    if kind == "Boolean":
        return "true" if value else "false"
    if kind == "Real":
        return repr(float(value))
    return str(value)


def export_fmu(scenario: Scenario, out_path, expose=(), sequential: bool = True,
               system: System | None = None) -> ContainerPlan:
    """Write ``scenario`` as one FMU container at ``out_path`` (replaced atomically).

    Parameters
    ----------
    scenario : Scenario
        As loaded by :func:`ehst.scenario.load_scenario` (overrides applied).
    out_path : str or Path
        The ``.fmu`` to write (its folder is created).
    expose : iterable of str
        ``component.parameter`` names made settable from the host.
    sequential : bool
        Sequential mode (ehst's gauss-seidel); False: parallel mode (ehst's jacobi).

    Raises
    ------
    ScenarioError
        If the scenario does not check against its FMUs (missing FMU, non-Real connection...).
    ContainerExportError
        For an unknown ``expose`` name, or if the toolbox refuses the container.
    """
    from fmu_manipulation_toolbox.container import FMUContainer, FMUContainerError

    system = system if system is not None else container_system(scenario, sequential)
    exposed = _check_expose(system, expose)
    plan = container_plan(system)
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".ehst_container_", dir=out_path.parent))
    toolbox_log = logging.getLogger("fmu_manipulation_toolbox")
    level = toolbox_log.level
    toolbox_log.setLevel(logging.CRITICAL)  # the split instances leave inputs unconnected
    try:
        files = _staged_fmus(system, plan, staging)
        identifier = _identifier(out_path.stem)
        container = FMUContainer(identifier, staging, fmi_version=2)
        sim = scenario.simulation
        container.start_time, container.stop_time = sim.start_time, sim.stop_time
        _wire(container, system, plan, exposed, files)
        built = staging / f"{identifier}.fmu"
        container.make_fmu(built.name, sim.step_size, sequential=sequential)
        units = {name: unit_of(system, c, vr) for c, vr, name in plan.outputs}
        units.update({name: unit_of(system, c, system.components[c].interface.port(scalar)
                                  .scalars[0].vr) for c, scalar, name in exposed})
        complete_model_description(built, system, units)
        os.replace(built, out_path)
    except FMUContainerError as error:
        raise ContainerExportError(f"FMU container: {error.reason}") from None
    finally:
        toolbox_log.setLevel(level)
        shutil.rmtree(staging, ignore_errors=True)
    return plan


def _staged_fmus(system: System, plan: ContainerPlan, staging: Path) -> dict[str, str]:
    """Copy each component's FMU into ``staging`` once: component name -> file name."""
    files = {}
    for inst in plan.instances:
        comp = system.components[inst.component]
        if comp.name not in files:
            files[comp.name] = f"{comp.name}.fmu"
            shutil.copyfile(comp.interface.path, staging / files[comp.name])
    return files


def _wire(container, system: System, plan: ContainerPlan, exposed, files: dict) -> None:
    """Give ``container`` its instances, links, outputs, exposed inputs and start values."""
    by_comp: dict[int, list[Instance]] = {}
    for inst in plan.instances:
        comp = system.components[inst.component]
        container.get_fmu(files[comp.name], f"{inst.name}.fmu")
        by_comp.setdefault(inst.component, []).append(inst)
    owner_out = {(i.component, vr): i for i in plan.instances for vr in i.outputs}
    owner_in = {(i.component, vr): i for i in plan.instances for vr in i.inputs}
    for link in system.links:
        for s, t in zip(link.source_vrs, link.target_vrs, strict=True):
            a, b = owner_out[(link.source, s)], owner_in[(link.target, t)]
            container.add_link(f"{a.name}.fmu", system.scalar_name(link.source, s)
                               .split(".", 1)[1], f"{b.name}.fmu",
                               system.scalar_name(link.target, t).split(".", 1)[1])
    for link in container.links.values():  # their locals would take the outputs' names
        link.name = f"links.{link.name}"
    for c, vr, name in plan.outputs:
        inst = owner_out[(c, vr)]
        container.add_output(f"{inst.name}.fmu", name.split(".", 1)[1], name)
    for c, scalar, name in exposed:
        for inst in by_comp[c]:
            container.add_input(name, f"{inst.name}.fmu", scalar)
    for c, comp in enumerate(system.components):
        for assignment in comp.parameters:
            port = comp.interface.port(assignment.name)
            for scalar, value in zip(port.scalars, assignment.values, strict=True):
                text = _start_text(value, assignment.type)
                for inst in by_comp[c]:  # an exposed parameter: the container's start
                    container.add_start_value(f"{inst.name}.fmu", scalar.name, text)


def _identifier(stem: str) -> str:
    """A C identifier from the file name (the container's modelIdentifier)."""
    ident = "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in stem)
    return ident if ident and not ident[0].isdigit() else f"fmu_{ident}"
