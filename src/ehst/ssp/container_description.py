"""The model description of an FMU container, completed with what the toolbox leaves out:
the embedded FMUs' units (with their UnitDefinitions) and the outputs' dependencies."""

from __future__ import annotations

import zipfile
from pathlib import Path

from ..cosim.system import System


def unit_of(system: System, component: int, vr: int) -> str | None:
    """The unit of the scalar ``vr`` of component number ``component`` (None if unitless)."""
    comp = system.components[component]
    return next(p.scalars[0].unit for p in comp.interface.ports.values()
                if not p.vector and p.scalars[0].vr == vr)


def complete_model_description(fmu: Path, system: System, units: dict) -> None:
    """Give the container's variables the embedded FMUs' units (with their UnitDefinitions)
    and its outputs an empty dependency list (they depend on no container input: the
    container has parameters only), which the toolbox leaves out."""
    from xml.etree import ElementTree

    from fmpy import read_model_description

    from ..fmi.units import fmu_unit_definitions, unit_definition

    with zipfile.ZipFile(fmu) as archive:
        members = {info.filename: archive.read(info) for info in archive.infolist()}
    root = ElementTree.fromstring(members["modelDescription.xml"])
    used = {u for u in units.values() if u}
    definitions = {}
    for comp in system.components:
        md = read_model_description(str(comp.interface.path), validate=False)
        for name, definition in fmu_unit_definitions(md).items():
            if name in used:
                definitions.setdefault(name, definition)
    for name in used - set(definitions):
        parsed = unit_definition(name)
        if parsed is not None:
            definitions[name] = parsed
    if definitions:
        element = ElementTree.Element("UnitDefinitions")
        for name in sorted(definitions):
            unit = ElementTree.SubElement(element, "Unit", {"name": name})
            ElementTree.SubElement(unit, "BaseUnit", definitions[name].base_attributes())
        root.insert(list(root).index(root.find("CoSimulation")) + 1, element)  # FMI order
    for variable in root.iter("ScalarVariable"):
        unit = units.get(variable.get("name"))
        real = variable.find("Real")
        if unit and real is not None and variable.get("causality") in ("output", "parameter"):
            real.set("unit", unit)
    for unknown in root.iter("Unknown"):
        unknown.set("dependencies", "")
    members["modelDescription.xml"] = (b'<?xml version="1.0" encoding="UTF-8"?>\n'
                                       + ElementTree.tostring(root, encoding="utf-8"))
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
