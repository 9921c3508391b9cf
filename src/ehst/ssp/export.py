"""Export a scenario as an SSP 1.0 archive: ``SystemStructure.ssd`` plus the FMUs.

What the archive holds (``ehst export-ssp SCENARIO -o system.ssp``):

* ``resources/<Model>.fmu``: every FMU the scenario uses, once each (built-in FMUs from the
  build cache, files as they are);
* ``SystemStructure.ssd``: one ``Component`` per scenario component with a ``Connector`` for
  every input, output and parameter of its FMU (kind, type, unit), the scenario's parameter
  values as *one* inline ``ParameterBinding`` per component, in a set named ``default``
  for every component (Ecos applies sets by name), one ``Connection`` per scalar
  (vectors element by element: SSP has no vectors), ``Units`` for every unit used, and a
  ``DefaultExperiment`` with start and stop time.

Where the scenario leaves a controller's ``loop_delay_steps`` unset, the value ehst computes
for the scenario's algorithm (:mod:`ehst.cosim.loop_delay`) is among the written values.

Designed to run as intended in libcosim and Ecos too, which read less of SSP than the
standard says:

* libcosim applies only the *first* parameter set of a component (``ssp_loader.cpp``): the
  export writes exactly one, holding every scenario value;
* libcosim takes its fixed step from an OSP annotation of the ``DefaultExperiment``
  (``osp:FixedStepAlgorithm baseStepSize``), not from SSP itself: the export writes it with
  the scenario's step, which the controller FMUs require (they refuse any other step);
* libcosim ignores units and never converts: every ehst connection joins equal SI units, so
  there is nothing to convert;
* libcosim matches element names literally, so the usual prefixes (``ssd:``, ``ssc:``,
  ``ssv:``, ``osp:``) are kept.

What only ehst reads is in an ``org.ehst.scenario`` annotation (algorithm, step size, what to
record, metrics), so that ``ehst run system.ssp`` gives the same results as the TOML.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement, indent, tostring

from fmpy import read_model_description

from .. import __version__
from ..cosim.system import System, resolve_system
from ..errors import EhstError
from ..files import write_reproducible_zip
from ..fmi.units import UnitDefinition, fmu_unit_definitions, unit_definition
from ..scenario.model import Scenario
from .unpack import SSD_NAME
from .xmlns import EHST_ANNOTATION, OSP_ANNOTATION, fmt, q

#: the name of every component's parameter set: one name for the whole system, so that a
#: host applying sets by name (Ecos: ``init(parameter_set="default")``) applies them all
PARAMETER_SET = "default"
_KINDS = {"input": "input", "output": "output", "parameter": "parameter",
          "calculatedParameter": "calculatedParameter"}
_TYPES = {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean", "String": "String",
          "Enumeration": "Integer"}


class SspExportError(ValueError, EhstError):
    """A scenario that cannot be written as SSP (the message says why)."""


def export_ssp(scenario: Scenario, out_path, system: System | None = None) -> Path:
    """Write ``scenario`` as an SSP archive at ``out_path``; return the path.

    Parameters
    ----------
    scenario : Scenario
        As loaded by :func:`ehst.cosim.load_scenario` (overrides and swaps applied).
    out_path : str or Path
        The ``.ssp`` file to write (its folder is created); replaced atomically.
    system : System, optional
        ``resolve_system(scenario)``, if the caller has it already.

    Raises
    ------
    ScenarioError
        If the scenario does not check against its FMUs.
    """
    system = system if system is not None else resolve_system(scenario)
    out_path = Path(out_path)
    sources = resource_names(system)
    root = system_structure(system, sources)
    indent(root, space="  ")
    ssd = b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8") + b"\n"
    out_path.parent.mkdir(parents=True, exist_ok=True)
    entries = [(SSD_NAME, ssd, zipfile.ZIP_DEFLATED)]
    for fmu, name in sorted(sources.items(), key=lambda item: item[1]):
        # FMUs are zip files already: stored, not compressed again
        entries.append((name, Path(fmu).read_bytes(), zipfile.ZIP_STORED))
    return write_reproducible_zip(out_path, entries)


def resource_names(system: System) -> dict[Path, str]:
    """FMU file -> its name in the archive, ``resources/<Model>.fmu`` (``_2`` etc. appended
    when two different files share a model name)."""
    names: dict[Path, str] = {}
    taken: set[str] = set()
    for comp in system.components:
        path = Path(comp.interface.path)
        if path in names:
            continue
        stem, k = comp.interface.model_name, 1
        name = f"resources/{stem}.fmu"
        while name in taken:
            k += 1
            name = f"resources/{stem}_{k}.fmu"
        taken.add(name)
        names[path] = name
    return names


def system_structure(system: System, sources: dict[Path, str]) -> Element:
    """The ``ssd:SystemStructureDescription`` element of ``system``."""
    scenario = system.scenario
    name = Path(scenario.source).stem if scenario.path is not None else "ehst_system"
    root = Element(q("ssd", "SystemStructureDescription"),
                   {"version": "1.0", "name": name, "generationTool": f"ehst {__version__}"})
    sys_el = SubElement(root, q("ssd", "System"),
                        {"name": name, "description": f"exported by ehst from {scenario.source}"})
    elements = SubElement(sys_el, q("ssd", "Elements"))
    units: dict[str, UnitDefinition] = {}
    for comp in system.components:
        elements.append(_component(comp, sources[Path(comp.interface.path)], units))
    if scenario.connections:
        connections = SubElement(sys_el, q("ssd", "Connections"))
        for conn in scenario.connections:
            _connections(connections, system, conn)
    if units:
        units_el = SubElement(root, q("ssd", "Units"))
        for unit in sorted(units.values(), key=lambda u: u.name):
            unit_el = SubElement(units_el, q("ssc", "Unit"), {"name": unit.name})
            SubElement(unit_el, q("ssc", "BaseUnit"), unit.base_attributes())
    root.append(_default_experiment(scenario))
    root.append(_ehst_annotations(scenario))
    return root


def _component(comp, source: str, units: dict[str, UnitDefinition]) -> Element:
    interface = comp.interface
    element = Element(q("ssd", "Component"), {"name": comp.name, "source": source,
                                              "implementation": "CoSimulation"})
    defined = fmu_unit_definitions(read_model_description(str(interface.path), validate=False))
    connectors = SubElement(element, q("ssd", "Connectors"))
    scalars = sorted((p.scalars[0] for p in interface.ports.values() if not p.vector),
                     key=lambda s: s.vr)
    for scalar in scalars:
        kind = _KINDS.get(scalar.causality)
        if kind is None:
            continue  # locals and the independent variable are no connectors
        connector = SubElement(connectors, q("ssd", "Connector"),
                               {"name": scalar.name, "kind": kind})
        attributes = {}
        if scalar.type == "Real" and scalar.unit:
            unit = defined.get(scalar.unit) or unit_definition(scalar.unit)
            if unit is not None:
                attributes["unit"] = scalar.unit
                units.setdefault(scalar.unit, unit)
        SubElement(connector, q("ssc", _TYPES.get(scalar.type, "Real")), attributes)
    if comp.parameters:
        element.append(_parameter_binding(comp))
    return element


def _parameter_binding(comp) -> Element:
    """One inline ParameterBinding holding every value the scenario sets, in a set named
    :data:`PARAMETER_SET` (libcosim applies only a component's first parameter set, so there
    is exactly one; Ecos applies the sets of the name given to its ``init``)."""
    bindings = Element(q("ssd", "ParameterBindings"))
    binding = SubElement(bindings, q("ssd", "ParameterBinding"))
    values = SubElement(binding, q("ssd", "ParameterValues"))
    parameter_set = SubElement(values, q("ssv", "ParameterSet"),
                               {"version": "1.0", "name": PARAMETER_SET})
    parameters = SubElement(parameter_set, q("ssv", "Parameters"))
    for assignment in comp.parameters:
        port = comp.interface.port(assignment.name)
        for scalar, value in zip(port.scalars, assignment.values, strict=True):
            parameter = SubElement(parameters, q("ssv", "Parameter"), {"name": scalar.name})
            SubElement(parameter, q("ssv", _TYPES[assignment.type]),
                       {"value": _value_text(value, assignment.type)})
    return bindings


def _value_text(value, kind: str) -> str:
    if kind == "Boolean":
        return "true" if value else "false"
    if kind == "Real":
        return fmt(value)
    return str(value)


def _connections(parent: Element, system: System, conn) -> None:
    source = system.components[system.index(conn.source.component)].interface.port(
        conn.source.variable)
    target = system.components[system.index(conn.target.component)].interface.port(
        conn.target.variable)
    for a, b in zip(source.scalars, target.scalars, strict=True):
        attributes = {"startElement": conn.source.component, "startConnector": a.name,
                      "endElement": conn.target.component, "endConnector": b.name}
        if not conn.check_units:
            attributes["suppressUnitConversion"] = "true"
        SubElement(parent, q("ssd", "Connection"), attributes)


def _default_experiment(scenario: Scenario) -> Element:
    sim = scenario.simulation
    experiment = Element(q("ssd", "DefaultExperiment"),
                         {"startTime": fmt(sim.start_time), "stopTime": fmt(sim.stop_time)})
    annotations = SubElement(experiment, q("ssd", "Annotations"))
    annotation = SubElement(annotations, q("ssc", "Annotation"), {"type": OSP_ANNOTATION})
    algorithm = SubElement(annotation, q("osp", "Algorithm"))
    SubElement(algorithm, q("osp", "FixedStepAlgorithm"), {"baseStepSize": fmt(sim.step_size)})
    return experiment


def _ehst_annotations(scenario: Scenario) -> Element:
    """Settings only ehst reads: algorithm, step, recorded variables, metrics."""
    sim, record, metrics = scenario.simulation, scenario.record, scenario.metrics
    annotations = Element(q("ssd", "Annotations"))
    annotation = SubElement(annotations, q("ssc", "Annotation"), {"type": EHST_ANNOTATION})
    body = SubElement(annotation, q("ehst", "Scenario"),
                      {"algorithm": sim.algorithm, "stepSize": fmt(sim.step_size)})
    record_el = SubElement(body, q("ehst", "Record"))
    if record.interval is not None:
        record_el.set("interval", fmt(record.interval))
    for ref in record.variables:
        SubElement(record_el, q("ehst", "Variable"), {"name": str(ref)})
    if metrics.enabled:
        SubElement(body, q("ehst", "Metrics"), {
            "referencePose": str(metrics.reference_pose), "pose": str(metrics.pose),
            "referenceAcc": str(metrics.reference_acc), "acc": str(metrics.acc),
            "bandLow": fmt(metrics.band_hz[0]), "bandHigh": fmt(metrics.band_hz[1]),
            "startTime": fmt(metrics.start_time)})
    return annotations
