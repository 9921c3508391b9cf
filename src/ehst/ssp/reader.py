"""Read a ``SystemStructure.ssd`` (SSP 1.0) into plain objects, collecting every problem.

What is read: the system's components (name, source, connectors with kind, type and unit,
parameter bindings, inline or from ``.ssv`` files, applied in order so a later binding
overrides an earlier one), its connections, the ``Units``, the ``DefaultExperiment`` (start,
stop, and the step of libcosim's ``osp:FixedStepAlgorithm`` annotation) and ehst's own
``org.ehst.scenario`` annotation. What ehst cannot run is refused by name: nested systems,
connectors of the system itself, signal dictionaries, parameter mappings, connection
transformations, enumeration and binary parameter values.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree

from .. import limits
from ..fmi.units import UnitDefinition
from ..scenario.errors import Problem
from .xmlns import EHST_ANNOTATION, OSP_ANNOTATION, local, q

_CONNECTOR_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")
_VALUE_TYPES = ("Real", "Integer", "Boolean", "String")


@dataclass(frozen=True)
class SsdConnector:
    """A component's connector as the SSD declares it."""

    name: str
    kind: str  # input, output, parameter, calculatedParameter, inout
    type: str | None  # Real, Integer, Boolean, String, Enumeration, Binary; None: not given
    unit: str | None


@dataclass(frozen=True)
class SsdParameter:
    """One parameter value of a binding: connector name, SSP type, value."""

    name: str
    type: str
    value: bool | int | float | str
    unit: str | None = None


@dataclass(frozen=True)
class SsdComponent:
    """A ``ssd:Component``: its FMU source and what the SSD says about it."""

    name: str
    source: str
    connectors: dict[str, SsdConnector]
    parameters: tuple[SsdParameter, ...]

    @property
    def label(self) -> str:
        return f"Component '{self.name}'"


@dataclass(frozen=True)
class SsdConnection:
    """A ``ssd:Connection`` between two component connectors (1-based ``number``)."""

    number: int
    start_element: str
    start_connector: str
    end_element: str
    end_connector: str
    suppress_unit_conversion: bool

    @property
    def label(self) -> str:
        return (f"Connection {self.number} ({self.start_element}.{self.start_connector} -> "
                f"{self.end_element}.{self.end_connector})")


@dataclass
class SsdSystem:
    """What ehst reads from one SSD file."""

    name: str
    components: list[SsdComponent] = field(default_factory=list)
    connections: list[SsdConnection] = field(default_factory=list)
    units: dict[str, UnitDefinition] = field(default_factory=dict)
    start_time: float | None = None
    stop_time: float | None = None
    osp_step_size: float | None = None
    ehst: ElementTree.Element | None = None  # the ehst:Scenario element, if any


def read_ssd(path: Path, source: str, problems: list[Problem],
             root: Path | None = None) -> SsdSystem | None:
    """Parse ``path``; append a :class:`Problem` (``source``, element, message) for each
    problem found; return None if the file cannot be read as an SSD at all. With ``root``
    (an extracted archive), parameter files outside ``root`` are refused."""
    try:
        element = parse_xml(path)
    except (OSError, ValueError, ElementTree.ParseError) as error:
        problems.append(Problem(source, path.name, f"not a readable XML file: {error}"))
        return None
    if element.tag != q("ssd", "SystemStructureDescription"):
        problems.append(Problem(source, path.name, "expected an ssd:SystemStructureDescription "
                                f"(SSP 1.0) root element, found <{local(element.tag)}>"))
        return None
    reader = _Reader(path, source, problems, root)
    return reader.system(element)


def parse_xml(path: Path) -> ElementTree.Element:
    """The root element of the XML file ``path``; ValueError naming the limit if it holds
    more than ``EHST_MAX_XML_BYTES`` bytes (expat refuses entity-expansion bombs itself)."""
    too_big = limits.XML_BYTES.exceeded(path.stat().st_size, "it holds")
    if too_big:
        raise ValueError(too_big)
    return ElementTree.parse(path).getroot()


class _Reader:
    def __init__(self, path: Path, source: str, problems: list[Problem],
                 root: Path | None = None):
        self.path, self.source, self.problems = path, source, problems
        self.root = None if root is None else root.resolve()

    def problem(self, key: str, message: str) -> None:
        self.problems.append(Problem(self.source, key, message))

    def number(self, element, attribute: str, key: str) -> float | None:
        text = element.get(attribute)
        if text is None:
            return None
        try:
            return float(text)
        except ValueError:
            self.problem(key, f"{attribute}: expected a number, got {text!r}")
            return None

    def system(self, root) -> SsdSystem:
        system_el = root.find(q("ssd", "System"))
        if system_el is None:
            self.problem("System", "missing: expected one ssd:System")
            return SsdSystem(name=root.get("name", ""))
        system = SsdSystem(name=system_el.get("name", root.get("name", "")))
        key = f"System '{system.name}'"
        for tag in ("Connectors", "SignalDictionaries", "ParameterBindings"):
            if system_el.find(q("ssd", tag)) is not None:
                self.problem(f"{key}: {tag}", "system-level connectors, parameter bindings "
                             "and signal dictionaries are not supported: connect and "
                             "parameterize the components directly")
        elements = system_el.find(q("ssd", "Elements"))
        for element in [] if elements is None else list(elements):
            kind = local(element.tag)
            if kind == "Component":
                component = self.component(element)
                if component is not None:
                    system.components.append(component)
            else:
                self.problem(f"{kind} '{element.get('name', '?')}'", f"nested {kind} "
                             "elements are not supported: expected a flat system of "
                             "FMU components")
        connections = system_el.find(q("ssd", "Connections"))
        for number, element in enumerate([] if connections is None else list(connections), 1):
            connection = self.connection(element, number)
            if connection is not None:
                system.connections.append(connection)
        self.units(root, system)
        self.experiment(root, system)
        self.annotation(root, system)
        return system

    def component(self, element) -> SsdComponent | None:
        name, source = element.get("name"), element.get("source")
        key = f"Component '{name}'"
        if not name or not source:
            self.problem(key, "expected 'name' and 'source' attributes")
            return None
        kind = element.get("type", "application/x-fmu-sharedlibrary")
        if kind != "application/x-fmu-sharedlibrary":
            self.problem(key, f"type '{kind}' is not supported: expected an FMU "
                         "(application/x-fmu-sharedlibrary)")
            return None
        if element.get("implementation", "any") == "ModelExchange":
            self.problem(key, "implementation 'ModelExchange' is not supported: ehst runs "
                         "co-simulation FMUs")
        connectors: dict[str, SsdConnector] = {}
        connectors_el = element.find(q("ssd", "Connectors"))
        for connector in [] if connectors_el is None else connectors_el.findall(
                q("ssd", "Connector")):
            parsed = self.connector(connector, key)
            if parsed is not None:
                connectors[parsed.name] = parsed
        parameters: list[SsdParameter] = []
        bindings = element.find(q("ssd", "ParameterBindings"))
        for index, binding in enumerate([] if bindings is None else list(bindings), 1):
            parameters += self.binding(binding, f"{key}: ParameterBinding {index}")
        return SsdComponent(name, source, connectors, tuple(parameters))

    def connector(self, element, key: str) -> SsdConnector | None:
        name, kind = element.get("name"), element.get("kind")
        if not name:
            self.problem(key, "a Connector without a name")
            return None
        types = [local(child.tag) for child in element if local(child.tag) in _CONNECTOR_TYPES]
        unit = None
        for child in element:
            if local(child.tag) == "Real":
                unit = child.get("unit")
        return SsdConnector(name, kind or "", types[0] if types else None, unit)

    def binding(self, element, key: str) -> list[SsdParameter]:
        if element.find(q("ssd", "ParameterMapping")) is not None:
            self.problem(key, "parameter mappings (ssm) are not supported: expected "
                         "parameter values named as the component's connectors")
        prefix = element.get("prefix", "")
        sets = []
        href = element.get("source")
        if href is not None:
            path = (self.path.parent / href).resolve()
            if self.root is not None and not path.is_relative_to(self.root):
                self.problem(key, f"source '{href}': outside the archive: refused")
                return []
            try:
                parameter_set = parse_xml(path)
            except (OSError, ValueError, ElementTree.ParseError) as error:
                self.problem(key, f"source '{href}': cannot read the parameter values "
                             f"file: {error}")
                return []
            sets.append(parameter_set)
        values = element.find(q("ssd", "ParameterValues"))
        if values is not None:
            sets += list(values)
        result = []
        for parameter_set in sets:
            if parameter_set.tag != q("ssv", "ParameterSet"):
                self.problem(key, f"expected an ssv:ParameterSet, found "
                             f"<{local(parameter_set.tag)}>")
                continue
            parameters = parameter_set.find(q("ssv", "Parameters"))
            for parameter in [] if parameters is None else list(parameters):
                parsed = self.parameter(parameter, key, prefix)
                if parsed is not None:
                    result.append(parsed)
        return result

    def parameter(self, element, key: str, prefix: str) -> SsdParameter | None:
        name = prefix + element.get("name", "")
        value_el = next((child for child in element if local(child.tag) in _VALUE_TYPES
                         + ("Enumeration", "Binary")), None)
        if value_el is None:
            self.problem(f"{key}: Parameter '{name}'", "expected a Real, Integer, Boolean or "
                         "String value")
            return None
        kind, text = local(value_el.tag), value_el.get("value")
        if kind not in _VALUE_TYPES:
            self.problem(f"{key}: Parameter '{name}'", f"{kind} values are not supported: "
                         "expected Real, Integer, Boolean or String")
            return None
        try:
            value = _parse_value(kind, text)
        except ValueError:
            self.problem(f"{key}: Parameter '{name}'", f"expected a {kind} value, got {text!r}")
            return None
        return SsdParameter(name, kind, value, value_el.get("unit") or None)

    def connection(self, element, number: int) -> SsdConnection | None:
        attributes = {a: element.get(a) for a in ("startElement", "startConnector",
                                                  "endElement", "endConnector")}
        connection = SsdConnection(number, attributes["startElement"] or "",
                                   attributes["startConnector"] or "",
                                   attributes["endElement"] or "",
                                   attributes["endConnector"] or "",
                                   element.get("suppressUnitConversion") in ("true", "1"))
        missing = [a for a, v in attributes.items() if not v]
        if missing:
            self.problem(connection.label, f"missing {', '.join(missing)}: connections to "
                         "the system's own connectors are not supported, expected "
                         "component-to-component connections")
            return None
        transformation = [local(child.tag) for child in element
                          if local(child.tag).endswith("Transformation")]
        if transformation:
            self.problem(connection.label, f"{transformation[0]} is not supported: expected "
                         "a plain connection")
            return None
        return connection

    def units(self, root, system: SsdSystem) -> None:
        units = root.find(q("ssd", "Units"))
        for unit in [] if units is None else units.findall(q("ssc", "Unit")):
            name = unit.get("name", "")
            base = unit.find(q("ssc", "BaseUnit"))
            try:
                system.units[name] = UnitDefinition.from_attributes(
                    name, {} if base is None else base.attrib)
            except ValueError:
                self.problem(f"Unit '{name}'", "expected integer exponents and numeric "
                             "factor/offset in its BaseUnit")

    def experiment(self, root, system: SsdSystem) -> None:
        experiment = root.find(q("ssd", "DefaultExperiment"))
        if experiment is None:
            return
        system.start_time = self.number(experiment, "startTime", "DefaultExperiment")
        system.stop_time = self.number(experiment, "stopTime", "DefaultExperiment")
        for annotation in experiment.iter(q("ssc", "Annotation")):
            if annotation.get("type") != OSP_ANNOTATION:
                continue
            for step in annotation.iter(q("osp", "FixedStepAlgorithm")):
                system.osp_step_size = self.number(step, "baseStepSize",
                                                   "DefaultExperiment: osp:FixedStepAlgorithm")

    def annotation(self, root, system: SsdSystem) -> None:
        annotations = root.find(q("ssd", "Annotations"))
        for annotation in [] if annotations is None else annotations:
            if annotation.get("type") == EHST_ANNOTATION:
                system.ehst = annotation.find(q("ehst", "Scenario"))


def _parse_value(kind: str, text: str | None):
    if text is None:
        raise ValueError("no value")
    if kind == "Real":
        return float(text)
    if kind == "Integer":
        return int(text)
    if kind == "Boolean":
        if text in ("true", "1"):
            return True
        if text in ("false", "0"):
            return False
        raise ValueError(text)
    return text
