"""Check a scenario against its FMUs' model descriptions and resolve it to value references.

:func:`resolve_system` reads every component's model description (building a built-in FMU on
demand) and checks, collecting every problem into one
:class:`~ehst.scenario.errors.ScenarioError`: parameter names and types (Real, Integer, Boolean,
String; unknown names are errors), connection ends (an output to an input, both Real), sizes
(a vector of n to a vector of n), units (element by element, unless ``check_units = false``),
inputs driven twice, and recorded variables.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..errors import closest_names
from ..scenario.errors import Problem, ScenarioError
from ..scenario.model import ComponentSpec, Scenario, VariableRef
from ..scenario.size_limits import record_size_problem
from .interface import FmuInterface, FmuLoadError, ParameterAssignment, Port
from .loop_delay import with_loop_delays
from .parameter_values import parameter_assignments
from .port_units import note_unitless, unit_message, unitless_notes, units_clash
from .specimen_check import specimen_problem
from .swapped import kept_for_swaps


@dataclass(frozen=True)
class Component:
    """A checked component: its spec, its FMU's interface, its typed parameter values."""

    name: str
    spec: ComponentSpec
    interface: FmuInterface
    parameters: tuple[ParameterAssignment, ...]


@dataclass(frozen=True)
class Link:
    """A checked connection at scalar level: ``source_vrs[i]`` drives ``target_vrs[i]``."""

    source: int  # component index
    source_vrs: tuple[int, ...]
    target: int
    target_vrs: tuple[int, ...]
    label: str


@dataclass(frozen=True)
class Recorded:
    """A recorded variable: CSV column names and the scalars they read."""

    component: int
    ref: str  # "component.variable" as the user wrote it (or expanded from '*')
    columns: tuple[str, ...]
    vrs: tuple[int, ...]
    causality: str


@dataclass(frozen=True)
class Watched:
    """A variable an interlock reads at every communication point: an output, or an input
    driven by a connection (read as its source output)."""

    component: int
    ref: str  # "component.variable" as the scenario wrote it
    names: tuple[str, ...]  # "component.scalar" of each element
    vrs: tuple[int, ...]
    units: tuple[str | None, ...]
    causality: str  # "output" or "input"


@dataclass(frozen=True)
class System:
    """A scenario resolved to components, scalar links, recorded and watched scalars."""

    scenario: Scenario
    components: tuple[Component, ...]
    links: tuple[Link, ...]
    recorded: tuple[Recorded, ...]
    watched: tuple[Watched, ...] = ()
    loop_delays: tuple = ()  # LoopDelay of every controller with loop_delay_steps
    notes: tuple[str, ...] = ()  # warnings of the resolution (ports without a unit)

    def watched_of(self, ref) -> Watched:
        """The resolved :class:`Watched` of ``ref`` (a VariableRef or its string)."""
        return next(w for w in self.watched if w.ref == str(ref))

    def index(self, name: str) -> int:
        """Index of the component called ``name``."""
        return next(i for i, c in enumerate(self.components) if c.name == name)

    def scalar_name(self, component: int, vr: int) -> str:
        """``component.variable`` of a value reference (for messages)."""
        comp = self.components[component]
        for port in comp.interface.ports.values():
            if not port.vector and port.scalars[0].vr == vr:
                return f"{comp.name}.{port.name}"
        return f"{comp.name}.<vr {vr}>"

    def port_name(self, component: int, vr: int) -> str:
        """``component.port`` (vector base name, if the scalar is an element of one)."""
        comp = self.components[component]
        for port in comp.interface.ports.values():
            if port.vector and vr in port.vrs:
                return f"{comp.name}.{port.name}"
        return self.scalar_name(component, vr)


FmuResolver = Callable[[ComponentSpec], Path]  # FmuLoadError for an FMU it cannot give


def builtin_or_file(spec: ComponentSpec) -> Path:
    """The .fmu file of a component: its path, or the built-in FMU (built on demand);
    FmuLoadError for a built-in name that is unknown or whose build fails."""
    if spec.path is not None:
        return spec.path
    from ..fmi.build import BuildError, builtin_fmu

    try:
        return builtin_fmu(spec.builtin)
    except BuildError as error:
        raise FmuLoadError(str(error)) from None


def resolve_system(scenario: Scenario, resolver: FmuResolver = builtin_or_file,
                   interfaces: dict[Path, FmuInterface] | None = None,
                   swapped=()) -> System:
    """Check ``scenario`` against its FMUs and resolve it; raise ScenarioError listing all
    problems found. ``interfaces``: model descriptions already read, by path (kept, and added
    to); ``swapped``: the names of components whose FMU a ``--swap`` replaced, which keep only
    the parameters and input connections their FMU has (:mod:`.swapped`, with a warning in
    the system's notes)."""
    problems: list[Problem] = []
    cache: dict[Path, FmuInterface] = {} if interfaces is None else interfaces
    read = {}
    for spec in scenario.components:
        interface = _interface(spec, resolver, cache, problems, scenario)
        if interface is not None:
            read[spec.name] = interface
    scenario, notes = kept_for_swaps(scenario, read, swapped)
    components = [Component(spec.name, spec, read[spec.name],
                            tuple(parameter_assignments(spec, read[spec.name], problems,
                                                        scenario)))
                  for spec in scenario.components if spec.name in read]
    if not problems:  # within the declared ranges: what a built-in Specimen refuses beyond
        problems += [p for p in (specimen_problem(spec, scenario.source)
                                 for spec in scenario.components) if p is not None]
    if problems:  # ports cannot be checked without every FMU
        raise ScenarioError(problems)
    by_name = {c.name: i for i, c in enumerate(components)}
    unitless: dict[str, list[str]] = {}
    links = _links(scenario, components, by_name, problems, scenario.source, unitless)
    recorded = _recorded(scenario, components, by_name, problems, scenario.source)
    too_big = record_size_problem(scenario, recorded)
    if too_big:
        problems.append(Problem(scenario.source, "record", too_big))
    if scenario.metrics.enabled:
        _check_metrics(scenario, components, by_name, problems, scenario.source)
    watched = _watched(scenario, components, by_name, links, problems)
    if problems:
        raise ScenarioError(problems)
    notes += unitless_notes(components, unitless)
    return with_loop_delays(System(scenario, tuple(components), tuple(links), tuple(recorded),
                                   tuple(watched), notes=tuple(notes)))


def _interface(spec, resolver, cache, problems, scenario) -> FmuInterface | None:
    key = f"components.{spec.name}.fmu"
    origin = scenario.source_of(key)
    try:
        path = Path(resolver(spec))
        if path not in cache:
            cache[path] = FmuInterface.read(path)
    except FmuLoadError as error:
        problems.append(Problem(origin, key, str(error)))
        return None
    return cache[path]


def _what(interface: FmuInterface) -> str:
    return f"{interface.model_name} ('{interface.path.name}')"


def _end(ref: VariableRef, causality: str, components, by_name, key, problems, source):
    comp = components[by_name[ref.component]]
    port = comp.interface.port(ref.variable)
    if port is None or port.causality != causality:
        names = closest_names(ref.variable, [p.name for p in comp.interface.ports_of(causality)])
        actual = "none" if port is None else f"one is an {port.causality}"
        problems.append(Problem(source, key, f"'{ref}': {_what(comp.interface)} has no "
                                f"{causality} '{ref.variable}' ({actual}); its {causality}s: "
                                f"{names}"))
        return None
    if port.type != "Real":
        problems.append(Problem(source, key, f"'{ref}' is {port.type}: only Real variables "
                                "can be connected"))
        return None
    return port


def _links(scenario, components, by_name, problems, source, unitless) -> list[Link]:
    """The connections as links; ``unitless`` collects component -> its connected ports that
    declare no unit where the other end declares one (accepted: :mod:`.port_units`)."""
    links = []
    driven: dict[tuple[int, int], str] = {}
    for index, conn in enumerate(scenario.connections):
        prefix = f"connections[{index}]"
        out = _end(conn.source, "output", components, by_name, prefix + ".from", problems,
                   source)
        inp = _end(conn.target, "input", components, by_name, prefix + ".to", problems, source)
        if out is None or inp is None:
            continue
        label = f"{conn.source} -> {conn.target}"
        if out.size != inp.size:
            problems.append(Problem(source, prefix, f"size mismatch: '{conn.source}' has "
                                    f"{out.size} element(s), '{conn.target}' has {inp.size}: "
                                    "expected equal sizes"))
            continue
        if conn.check_units and units_clash(out, inp):
            problems.append(Problem(source, prefix, unit_message(conn, out, inp)))
            continue
        if conn.check_units:
            note_unitless(conn, out, inp, unitless)
        target = by_name[conn.target.component]
        clash = [s.name for s in inp.scalars if (target, s.vr) in driven]
        if clash:
            first = next(s for s in inp.scalars if (target, s.vr) in driven)
            problems.append(Problem(source, prefix + ".to", f"'{conn.target.component}."
                                    f"{clash[0]}' is already driven by "
                                    f"{driven[(target, first.vr)]}: an input takes one "
                                    "connection"))
            continue
        for s in inp.scalars:
            driven[(target, s.vr)] = f"{prefix} ({label})"
        links.append(Link(by_name[conn.source.component], out.vrs, target, inp.vrs, label))
    return links


def _columns(component: str, port: Port) -> tuple[str, ...]:
    return tuple(f"{component}.{s.name}" for s in port.scalars)


def _recorded(scenario, components, by_name, problems, source) -> list[Recorded]:
    result = []
    seen: set[str] = set()
    for index, ref in enumerate(scenario.record.variables):
        key = f"record.variables[{index}]"
        ci = by_name[ref.component]
        comp = components[ci]
        if ref.variable == "*":
            ports = [p for p in comp.interface.ports_of("output") if p.type == "Real"]
        else:
            port = comp.interface.port(ref.variable)
            if port is None:
                problems.append(Problem(source, key, f"'{ref}': {_what(comp.interface)} has no "
                                        f"variable '{ref.variable}'"))
                continue
            if port.type != "Real":
                problems.append(Problem(source, key, f"'{ref}' is {port.type}: only Real "
                                        "variables can be recorded"))
                continue
            ports = [port]
        for port in ports:
            columns = tuple(c for c in _columns(comp.name, port) if c not in seen)
            if not columns:
                continue
            seen.update(columns)
            vrs = tuple(s.vr for s in port.scalars if f"{comp.name}.{s.name}" in columns)
            result.append(Recorded(ci, f"{comp.name}.{port.name}", columns, vrs,
                                   port.causality))
    return result


def _check_metrics(scenario, components, by_name, problems, source) -> None:
    for key, ref in zip(("reference_pose", "pose", "reference_acc", "acc"),
                        scenario.metrics.variables(), strict=True):
        port = components[by_name[ref.component]].interface.port(ref.variable)
        if port is None or port.type != "Real" or port.size != 6:
            got = "nothing" if port is None else f"{port.describe()}"
            problems.append(Problem(source, f"metrics.{key}", f"'{ref}': expected a Real "
                                    f"vector of 6 (X Y Z Rx Ry Rz), found {got}"))


def _watched(scenario, components, by_name, links, problems) -> list[Watched]:
    """The variables of ``[interlocks]``, each an output or an input driven by a connection."""
    spec = scenario.interlocks
    if not spec.enabled:
        return []
    wanted = []
    if spec.pose_error_max is not None and scenario.metrics.enabled:
        wanted += [(ref, "interlocks.pose_error_max") for ref in
                   (scenario.metrics.reference_pose, scenario.metrics.pose)]
    wanted += [(limit.variable, f"{limit.key}.variable") for limit in spec.limits]
    if spec.on_trip == "hold":
        wanted += _hold_signals(scenario, components, by_name, problems)
    driven = {(link.target, vr) for link in links for vr in link.target_vrs}
    result: dict[str, Watched] = {}
    for ref, key in wanted:
        source = scenario.source_of(key)
        ci = by_name[ref.component]
        interface = components[ci].interface
        port = interface.port(ref.variable)
        outputs = ", ".join(p.name for p in interface.ports_of("output")) or "(none)"
        if port is None:
            problems.append(Problem(source, key, f"'{ref}': {_what(interface)} has no variable "
                                    f"'{ref.variable}'; its outputs: {outputs}"))
            continue
        if port.type != "Real":
            problems.append(Problem(source, key, f"'{ref}' is {port.type}: an interlock "
                                    "watches Real variables only"))
            continue
        if port.causality != "output" and not (port.causality == "input" and all(
                (ci, vr) in driven for vr in port.vrs)):
            what = "an input no connection drives" if port.causality == "input" else (
                f"a {port.causality}")
            problems.append(Problem(source, key, f"'{ref}' is {what}: an interlock reads an "
                                    "output, or an input driven by a connection, at every "
                                    f"communication point; {_what(interface)} outputs: "
                                    f"{outputs}"))
            continue
        result.setdefault(str(ref), Watched(
            ci, str(ref), _columns(components[ci].name, port), port.vrs, port.units,
            port.causality))
    return list(result.values())


def _hold_signals(scenario, components, by_name, problems) -> list:
    """(ref, key) of what ``on_trip = "hold"`` overrides: the [metrics] reference pose (an
    output of 6) and its ``[interlocks] hold_rates`` (outputs of 6 of the same component;
    the default ones only where that component has them)."""
    source = scenario.source_of("interlocks.on_trip")
    ref = scenario.metrics.reference_pose if scenario.metrics.enabled else None
    port = None if ref is None else components[by_name[ref.component]].interface.port(
        ref.variable)
    if port is None or port.causality != "output" or port.size != 6:
        problems.append(Problem(source, "interlocks.on_trip", "'hold' brings the [metrics] "
                                "reference_pose to rest: expected it to name an output of 6 "
                                f"(X Y Z Rx Ry Rz), got {str(ref) if ref else 'none'}"))
        return []
    spec = scenario.interlocks
    interface = components[by_name[ref.component]].interface
    wanted = [(ref, "interlocks.on_trip")]
    for index, rate in enumerate(spec.hold_rates):
        port = interface.port(rate.variable) if rate.component == ref.component else None
        if port is not None and port.causality == "output" and port.size == 6:
            wanted.append((rate, "interlocks.on_trip"))
        elif spec.hold_rates_given:
            key = f"interlocks.hold_rates[{index}]"
            problems.append(Problem(scenario.source_of(key), key, f"'{rate}': expected an "
                                    "output of 6 of the reference pose's component "
                                    f"'{ref.component}' ({_what(interface)})"))
    return wanted
