"""The model description of an ehst FMU slave: pythonfmu's ``modelDescription.xml`` completed
with units and their UnitDefinitions, ``min``/``max`` of the Real and Integer parameters whose
range the slave enforces (:attr:`ehst.fmi.ports.Port.low`/``high``), ModelStructure outputs
with their true ``dependencies``, and InitialUnknowns."""

from __future__ import annotations

from xml.etree.ElementTree import Element, SubElement

from .units import BASE, base_exponents


def complete_model_description(root: Element, ports: dict, output_ports: list) -> Element:
    """Add to pythonfmu's ``root`` the units of every port (``ports``: name -> Port) and the
    ModelStructure of ``output_ports`` (Ports with a dependency ``pattern``); return ``root``."""
    unit_by_scalar: dict[str, str] = {}
    for port in ports.values():
        for scalar, unit in zip(port.scalar_names(), port.units, strict=True):
            unit_by_scalar[scalar] = unit
    variables = root.find("ModelVariables")
    index_by_name: dict[str, int] = {}
    used_units: list[str] = []
    for index, scalar_variable in enumerate(variables, start=1):
        name = scalar_variable.get("name")
        index_by_name[name] = index
        real = scalar_variable.find("Real")
        if real is not None and name in unit_by_scalar:
            real.set("unit", unit_by_scalar[name])
            if unit_by_scalar[name] not in used_units:
                used_units.append(unit_by_scalar[name])
    _insert_unit_definitions(root, used_units)
    _set_ranges(variables, ports)
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    outputs = SubElement(structure, "Outputs")
    initial = SubElement(structure, "InitialUnknowns")
    for port in output_ports:
        for k, scalar in enumerate(port.scalar_names()):
            deps = []
            for dep, matrix in port.pattern.items():
                names = ports[dep].scalar_names()
                deps += [index_by_name[n] for j, n in enumerate(names)
                         if matrix is None or matrix[k, j]]
            attrib = {"dependencies": " ".join(map(str, sorted(deps)))}
            if deps:
                attrib["dependenciesKind"] = " ".join(["dependent"] * len(deps))
            for parent in (outputs, initial):
                SubElement(parent, "Unknown", {"index": str(index_by_name[scalar]), **attrib})
    if not len(outputs):
        structure.remove(outputs)
        structure.remove(initial)
    return root


def _set_ranges(variables: Element, ports: dict) -> None:
    """``min``/``max`` on the Real and Integer parameters whose port declares a range."""
    ranges = {}
    for port in ports.values():
        if port.causality == "parameter" and (port.low is not None or port.high is not None):
            ranges.update({name: (port.low, port.high) for name in port.scalar_names()})
    for scalar_variable in variables:
        bounds = ranges.get(scalar_variable.get("name"))
        for kind in ("Real", "Integer"):
            typed = scalar_variable.find(kind)
            if bounds is None or typed is None:
                continue
            for attribute, bound in zip(("min", "max"), bounds, strict=True):
                if bound is not None:
                    typed.set(attribute, repr(int(bound)) if kind == "Integer" else
                              repr(float(bound)))


def _insert_unit_definitions(root: Element, units: list[str]) -> None:
    """Insert <UnitDefinitions> right after <CoSimulation>, as the FMI 2.0 schema orders it."""
    if not units:
        return
    definitions = Element("UnitDefinitions")
    for unit in units:
        node = SubElement(definitions, "Unit", {"name": unit})
        exponents = base_exponents(unit)
        SubElement(node, "BaseUnit", {k: str(exponents[k]) for k in BASE if k in exponents})
    position = list(root).index(root.find("CoSimulation")) + 1
    root.insert(position, definitions)
