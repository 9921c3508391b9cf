"""Load an SSP archive (``.ssp``) or a bare ``.ssd`` into a :class:`~ehst.scenario.model.Scenario`.

``load_ssp_scenario(path, overrides, swaps)`` returns the same object as
:func:`ehst.cosim.load_scenario`, so everything that runs a TOML scenario runs an SSP: the
system is first checked against its FMUs here, with messages that name the SSD element
(``Component 'plant'``, ``Connection 12 (plant.x_act[1] -> mapping.x_act[1])``), then turned
into the TOML model and checked again by the scenario loader (``--set`` and ``--swap`` apply
as for a TOML file).

Mapping SSP -> scenario:

* every ``Component`` is a component whose ``fmu`` is the archive's FMU file (an ``.ssp`` is
  extracted once into the build cache, keyed by its content);
* connections join scalars; those that join whole vectors element by element in order
  (``x_act[1..8]`` to ``x_act[1..8]``) become one vector connection, as a TOML file writes it;
* parameter bindings are applied in order (a later value overrides an earlier one); the
  elements ``p[1]..p[n]`` of a vector parameter become one array;
* units: a connection needs equal units on both ends (ehst converts nothing); different
  dimensions are refused as incompatible, equal dimensions with a different scale as needing
  a conversion; ``suppressUnitConversion="true"`` turns the check off (``check_units = false``);
* step size: ehst's annotation, else libcosim's ``osp:FixedStepAlgorithm baseStepSize``,
  else the FMUs' common default step; stop time from the ``DefaultExperiment``;
* record: ehst's annotation, else every output of every component; metrics only from
  ehst's annotation.
"""

from __future__ import annotations

from pathlib import Path
from urllib.parse import unquote, urlparse

from fmpy import read_model_description

from ..cosim.interface import FmuInterface, FmuLoadError
from ..fmi.ports import VECTOR_ELEMENT
from ..fmi.units import UnitDefinition, fmu_unit_definitions, unit_definition
from ..scenario.errors import Problem, ScenarioError
from ..scenario.loader import scenario_from_dict
from ..scenario.model import Scenario
from .reader import SsdComponent, SsdSystem, read_ssd
from .unpack import unpack_ssp
from .xmlns import q

SSP_SUFFIXES = (".ssp", ".ssd")
_CAUSALITY = {"input": "input", "output": "output", "parameter": "parameter",
              "calculatedParameter": "calculatedParameter"}


def is_ssp_path(path) -> bool:
    """True if ``path`` names an SSP archive or an SSD file (by its suffix)."""
    return Path(path).suffix.lower() in SSP_SUFFIXES


def load_ssp_scenario(path, overrides=(), swaps=(), extract_dir=None) -> Scenario:
    """Read and check an ``.ssp`` archive or ``.ssd`` file.

    Parameters
    ----------
    path : str or Path
        The archive, or an SSD whose component sources are relative to its folder.
    overrides, swaps
        As for :func:`ehst.cosim.load_scenario` (``--set`` and ``--swap``).
    extract_dir : Path, optional
        Where to unpack an archive (default: ``<build cache>/ssp/<content hash>``).

    Raises
    ------
    ScenarioError
        With every problem found, each naming the SSD element.
    """
    path = Path(path)
    source = str(path)
    suffix = path.suffix.lower()
    if suffix == ".ssp":
        ssd_path = unpack_ssp(path, source, extract_dir)
    elif suffix == ".ssd":
        if not path.is_file():
            raise ScenarioError([Problem(source, "(file)", "no such SSD file")])
        ssd_path = path
    else:
        raise ScenarioError([Problem(source, "(file)", "expected an .ssp archive or an .ssd "
                                     "file")])
    problems: list[Problem] = []
    system = read_ssd(ssd_path, source, problems,
                      root=ssd_path.parent if suffix == ".ssp" else None)
    if system is None:
        raise ScenarioError(problems)
    raw = _Translator(system, ssd_path.parent, source, problems, suffix == ".ssp").raw()
    if problems:
        raise ScenarioError(problems)
    return scenario_from_dict(raw, source=source, base_dir=ssd_path.parent,
                              overrides=overrides, swaps=swaps, path=path)


class _Translator:
    """Checks an SsdSystem against its FMUs and builds the scenario's raw TOML dict."""

    def __init__(self, system: SsdSystem, base: Path, source: str, problems: list,
                 archive: bool):
        self.system, self.base, self.source, self.problems = system, base, source, problems
        self.archive = archive
        self.where = "in the archive" if archive else f"in '{base}'"
        self.interfaces: dict[str, FmuInterface] = {}
        self.units: dict[str, dict[str, UnitDefinition]] = {}
        self.components: dict[str, SsdComponent] = {}

    def problem(self, key: str, message: str) -> None:
        self.problems.append(Problem(self.source, key, message))

    def raw(self) -> dict:
        components = {}
        for comp in self.system.components:
            if comp.name in self.components:
                self.problem(comp.label, "a second component of this name: expected unique "
                             "names")
                continue
            self.components[comp.name] = comp
            path = self.fmu_path(comp)
            if path is None:
                continue
            self.check_connectors(comp)
            body = {"fmu": str(path)}
            parameters = self.parameters(comp)
            if parameters:
                body["parameters"] = parameters
            components[comp.name] = body
        raw = {"simulation": self.simulation(), "components": components,
               "connections": self.connections()}
        self.annotation(raw)
        return raw

    # ------------------------------------------------------------------ components
    def fmu_path(self, comp: SsdComponent) -> Path | None:
        uri = urlparse(comp.source)
        if uri.scheme not in ("", "file") or uri.netloc not in ("", "localhost"):
            self.problem(comp.label, f"source '{comp.source}': only relative paths and file: "
                         "URIs are supported")
            return None
        path = (self.base / unquote(uri.path)).resolve()
        if self.archive and not path.is_relative_to(self.base.resolve()):
            self.problem(comp.label, f"source '{comp.source}': outside the archive: refused "
                         "(an .ssp runs only the FMUs it holds)")
            return None
        if not path.is_file():
            self.problem(comp.label, f"source '{comp.source}': no FMU there {self.where}")
            return None
        try:
            interface = FmuInterface.read(path)
            defined = fmu_unit_definitions(read_model_description(str(path), validate=False))
        except FmuLoadError as error:
            self.problem(comp.label, f"source '{comp.source}': {error}")
            return None
        self.interfaces[comp.name] = interface
        self.units[comp.name] = defined
        return path

    def fmu_unit(self, component: str, unit: str | None) -> UnitDefinition | None:
        if not unit:
            return None
        return self.units[component].get(unit) or unit_definition(unit)

    def ssd_unit(self, unit: str) -> UnitDefinition | None:
        return self.system.units.get(unit) or unit_definition(unit)

    def check_connectors(self, comp: SsdComponent) -> None:
        interface = self.interfaces[comp.name]
        for connector in comp.connectors.values():
            key = f"{comp.label}: Connector '{connector.name}'"
            port = interface.port(connector.name)
            if port is None or port.vector:
                self.problem(key, f"{interface.model_name} has no variable "
                             f"'{connector.name}'")
                continue
            scalar = port.scalars[0]
            if _CAUSALITY.get(connector.kind) != scalar.causality:
                self.problem(key, f"declared kind '{connector.kind}', but the FMU's "
                             f"'{scalar.name}' is an {scalar.causality}")
            kind = "Enumeration" if scalar.type == "Enumeration" else scalar.type
            if connector.type is not None and connector.type != kind:
                self.problem(key, f"declared {connector.type}, but the FMU's '{scalar.name}' "
                             f"is {scalar.type}")
            if connector.unit:
                if connector.unit not in self.system.units:
                    self.problem(key, f"unit '{connector.unit}' is not defined in the SSD's "
                                 "Units")
                    continue
                declared = self.system.units[connector.unit]
                fmu = self.fmu_unit(comp.name, scalar.unit)
                if fmu is None or not declared.equal(fmu):
                    self.problem(key, f"in '{connector.unit}', but the FMU's '{scalar.name}' "
                                 f"is in '{scalar.unit or '(no unit)'}': ehst does not "
                                 "convert units")

    def parameters(self, comp: SsdComponent) -> dict:
        interface = self.interfaces[comp.name]
        values: dict[str, object] = {}
        for parameter in comp.parameters:
            if parameter.unit:
                port = interface.port(parameter.name)
                fmu = None if port is None else self.fmu_unit(comp.name, port.scalars[0].unit)
                given = self.ssd_unit(parameter.unit)
                if fmu is None or given is None or not given.equal(fmu):
                    self.problem(f"{comp.label}: Parameter '{parameter.name}'", f"a value in "
                                 f"'{parameter.unit}' needs a unit conversion, which ehst "
                                 "does not do: give it in the FMU's own unit")
                    continue
            values[parameter.name] = parameter.value
        return _group_vectors(values, interface)

    # ------------------------------------------------------------------ connections
    def connections(self) -> list[dict]:
        pairs = []  # (label, source, target, check_units)
        driven: dict[tuple[str, str], str] = {}
        for conn in self.system.connections:
            ends = self.connection_ends(conn)
            if ends is None:
                continue
            check_units = self.connection_units(conn, *ends)
            if check_units is None:
                continue
            target = (conn.end_element, conn.end_connector)
            if target in driven:
                self.problem(conn.label, f"'{conn.end_element}.{conn.end_connector}' is "
                             f"already driven by {driven[target]}: an input takes one "
                             "connection")
                continue
            driven[target] = conn.label
            pairs.append((conn, check_units))
        return self.group_connections(pairs)

    def connection_ends(self, conn):
        ends = []
        for element, name, expected in ((conn.start_element, conn.start_connector, "output"),
                                        (conn.end_element, conn.end_connector, "input")):
            comp = self.components.get(element)
            if comp is not None and element not in self.interfaces:
                return None  # its FMU is missing or unreadable: reported with the component
            if comp is None:
                known = ", ".join(self.components) or "none"
                self.problem(conn.label, f"no component '{element}' (components: {known})")
                return None
            connector = comp.connectors.get(name)
            if connector is None:
                self.problem(conn.label, f"unknown connector '{name}': {comp.label} declares "
                             "no such connector")
                return None
            if connector.kind != expected:
                side = "start" if expected == "output" else "end"
                self.problem(conn.label, f"incompatible kinds: '{element}.{name}' is an "
                             f"{connector.kind or '(no kind)'}, the {side} of a connection "
                             f"must be an {expected}")
                return None
            scalar = self.interfaces[element].port(name).scalars[0]
            if scalar.type != "Real":
                self.problem(conn.label, f"'{element}.{name}' is {scalar.type}: ehst connects "
                             "Real variables only")
                return None
            ends.append((connector, scalar))
        return ends

    def connection_units(self, conn, start, end) -> bool | None:
        """check_units for the scenario (None: refused). Equal definitions under different
        names pass here and are not compared by name again."""
        if conn.suppress_unit_conversion:
            return False
        names, definitions = [], []
        for element, (connector, scalar) in ((conn.start_element, start),
                                             (conn.end_element, end)):
            name = connector.unit or scalar.unit
            names.append(name)
            definitions.append(self.ssd_unit(name) if connector.unit
                               else self.fmu_unit(element, name))
        a, b = definitions
        if names[0] == names[1] or (a is not None and b is not None and a.equal(b)):
            return names[0] == names[1]
        left = f"'{conn.start_element}.{conn.start_connector}' is in {names[0] or '(no unit)'}"
        right = f"'{conn.end_element}.{conn.end_connector}' in {names[1] or '(no unit)'}"
        if a is not None and b is not None and a.compatible(b):
            self.problem(conn.label, f"{left}, {right}: this needs a unit conversion, which "
                         "ehst does not do (or set suppressUnitConversion=\"true\")")
        else:
            self.problem(conn.label, f"incompatible units: {left}, {right}")
        return None

    def group_connections(self, pairs) -> list[dict]:
        groups: dict[tuple, list] = {}
        for conn, check_units in pairs:
            a = VECTOR_ELEMENT.match(conn.start_connector)
            b = VECTOR_ELEMENT.match(conn.end_connector)
            if a and b and a.group(2) == b.group(2):
                key = (conn.start_element, a.group(1), conn.end_element, b.group(1),
                       check_units)
                groups.setdefault(key, []).append(int(a.group(2)))
        whole = set()
        for key, indices in groups.items():
            source = self.interfaces[key[0]].port(key[1])
            target = self.interfaces[key[2]].port(key[3])
            if (source is not None and target is not None and source.vector and target.vector
                    and sorted(indices) == list(range(1, source.size + 1))
                    and source.size == target.size):
                whole.add(key)
        result, emitted = [], set()
        for conn, check_units in pairs:
            a = VECTOR_ELEMENT.match(conn.start_connector)
            b = VECTOR_ELEMENT.match(conn.end_connector)
            key = (conn.start_element, a.group(1), conn.end_element, b.group(1),
                   check_units) if a and b else None
            if key in whole:
                if key in emitted:
                    continue
                emitted.add(key)
                entry = {"from": f"{key[0]}.{key[1]}", "to": f"{key[2]}.{key[3]}"}
            else:
                entry = {"from": f"{conn.start_element}.{conn.start_connector}",
                         "to": f"{conn.end_element}.{conn.end_connector}"}
            if not check_units:
                entry["check_units"] = False
            result.append(entry)
        return result

    # ------------------------------------------------------------------ experiment
    def simulation(self) -> dict:
        system = self.system
        simulation = {}
        if system.start_time is not None:
            simulation["start_time"] = system.start_time
        if system.stop_time is not None:
            simulation["stop_time"] = system.stop_time
        step = _float(system.ehst.get("stepSize")) if system.ehst is not None else None
        if step is None:
            step = system.osp_step_size
        if step is None:
            steps = {i.default_step_size for i in self.interfaces.values()}
            if len(steps) == 1 and None not in steps:
                step = steps.pop()
        if step is not None:
            simulation["step_size"] = step
        if system.ehst is not None and system.ehst.get("algorithm"):
            simulation["algorithm"] = system.ehst.get("algorithm")
        return simulation

    def annotation(self, raw: dict) -> None:
        body = self.system.ehst
        record = None if body is None else body.find(q("ehst", "Record"))
        if record is None:
            raw["record"] = {"variables": [f"{name}.*" for name in raw["components"]]}
        else:
            raw["record"] = {"variables": [v.get("name", "") for v in
                                           record.findall(q("ehst", "Variable"))]}
            interval = _float(record.get("interval"))
            if interval is not None:
                raw["record"]["interval"] = interval
        metrics = None if body is None else body.find(q("ehst", "Metrics"))
        if metrics is not None:
            table = {"reference_pose": metrics.get("referencePose"),
                     "pose": metrics.get("pose"), "reference_acc": metrics.get("referenceAcc"),
                     "acc": metrics.get("acc"),
                     "band_hz": [_float(metrics.get("bandLow")),
                                 _float(metrics.get("bandHigh"))],
                     "start_time": _float(metrics.get("startTime"))}
            raw["metrics"] = {k: v for k, v in table.items() if v is not None}


def _group_vectors(values: dict, interface: FmuInterface) -> dict:
    """Replace ``p[1]``..``p[n]`` of a vector parameter by ``p = [..]`` when all are set."""
    result, done = {}, set()
    for name, value in values.items():
        match = VECTOR_ELEMENT.match(name)
        port = interface.port(match.group(1)) if match else None
        if port is not None and port.vector and port.causality == "parameter":
            names = [s.name for s in port.scalars]
            if all(n in values for n in names):
                if port.name not in done:
                    done.add(port.name)
                    result[port.name] = [values[n] for n in names]
                continue
        result[name] = value
    return result


def _float(text) -> float | None:
    try:
        return None if text is None else float(text)
    except ValueError:
        return None
