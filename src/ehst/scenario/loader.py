"""Load a scenario TOML file into frozen :mod:`ehst.scenario.model` objects.

Every problem (unknown key, wrong type, missing component, malformed variable name, ...) is
collected and raised together as one :class:`~ehst.scenario.errors.ScenarioError` naming the file
(or the ``--set``/``--swap`` option a value came from), the key and what was expected.

This module checks what the file alone can tell; :func:`ehst.cosim.system.resolve_system`
checks the rest against the FMUs' model descriptions (parameter names and types, ports, units,
sizes).
"""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path
from types import MappingProxyType

from ..errors import closest_names
from ..files import tomllib
from .errors import Problem, ScenarioError
from .model import (
    ALGORITHMS,
    RESERVED_NAMES,
    ComponentSpec,
    ConnectionSpec,
    RecordSpec,
    Scenario,
    SimulationSettings,
    VariableRef,
)
from .overrides import apply_overrides, no_component, parse_override, parse_swap
from .paths import is_fmu_path, names_a_file, scenario_path
from .sections import SectionChecks, kind_of, whole_steps
from .size_limits import raw_problems, read_scenario_text, steps_problem

__all__ = ["load_scenario", "parse_override", "parse_swap",
           "scenario_from_dict"]

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_TOP_KEYS = ("simulation", "components", "connections", "record", "metrics", "interlocks")
_SIMULATION_KEYS = ("start_time", "stop_time", "step_size", "algorithm")
_COMPONENT_KEYS = ("fmu", "parameters")
_CONNECTION_KEYS = ("from", "to", "check_units")
_RECORD_KEYS = ("variables", "interval")


def load_scenario(path, overrides=(), swaps=()) -> Scenario:
    """Read and check a scenario file.

    Parameters
    ----------
    path : str or Path
        The TOML file (relative .fmu paths in it are relative to its folder); SSP archives
        and system descriptions are read by :func:`ehst.runs.loading.load_any`.
    overrides : iterable of str or (str, value)
        ``"NAME.KEY=VALUE"`` (as ``--set``): ``simulation.KEY``, ``record.KEY``,
        ``metrics.KEY``, or ``COMPONENT.PARAMETER``.
    swaps : iterable of str or (str, str)
        ``"COMPONENT=FMU"`` (as ``--swap``): replace a component's FMU by a built-in name or an
        .fmu path (relative to the current folder).

    Raises
    ------
    ScenarioError
        With every problem found.
    """
    path = Path(path)
    source = str(path)
    text = read_scenario_text(path, source)  # bounded size, UTF-8
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError([Problem(source, "(file)", f"not valid TOML: {error}")]) from None
    except RecursionError:
        raise ScenarioError([Problem(source, "(file)", "arrays or inline tables nested too "
                                     "deeply")]) from None
    return scenario_from_dict(raw, source=source, base_dir=path.resolve().parent,
                              overrides=overrides, swaps=swaps, path=path)


def scenario_from_dict(raw: dict, source: str = "<scenario>", base_dir: Path | None = None,
                       overrides=(), swaps=(), path: Path | None = None) -> Scenario:
    """Check a parsed scenario (as from ``tomllib``) and build the :class:`Scenario`."""
    checker = _Checker(source)
    too_big = raw_problems(raw)  # before anything walks the dict recursively
    if too_big:
        raise ScenarioError([Problem(source, key, message) for key, message in too_big])
    raw = copy.deepcopy(raw)
    apply_overrides(raw, overrides, swaps, checker.problems, checker.provenance)
    scenario = checker.scenario(raw, base_dir or Path.cwd(), path)
    if checker.problems:
        raise ScenarioError(checker.problems)
    return scenario


class _Checker(SectionChecks):
    """Collects problems while reading the raw dict; each problem names its source and key."""

    def __init__(self, source: str):
        self.source = source
        self.problems: list[Problem] = []
        self.provenance: dict[str, str] = {}

    def problem(self, key: str, message: str) -> None:
        self.problems.append(Problem(self.provenance.get(key, self.source), key, message))

    # ------------------------------------------------------------------ generic checks
    def table(self, raw: dict, key: str, required: bool) -> dict | None:
        value = raw.get(key)
        if value is None:
            if required:
                self.problem(key, "missing: expected a table")
            return None
        if not isinstance(value, dict):
            self.problem(key, f"expected a table, got {kind_of(value)}")
            return None
        return value

    def unknown_keys(self, table: dict, prefix: str, allowed) -> None:
        for key in table:
            if key not in allowed:
                self.problem(f"{prefix}{key}" if prefix else key,
                             f"unknown key: expected one of {closest_names(key, allowed)}")

    def number(self, table: dict, prefix: str, key: str, default=None, required=True):
        full = f"{prefix}.{key}"
        if key not in table:
            if required and default is None:
                self.problem(full, "missing: expected a number (s)")
            return default
        value = table[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.problem(full, f"expected a number, got {kind_of(value)} {value!r}")
            return None
        if not math.isfinite(value):
            self.problem(full, f"expected a finite number, got {value!r}")
            return None
        return float(value)

    def ref(self, value, key: str, components: dict, allow_star: bool = False):
        if not isinstance(value, str):
            self.problem(key, f"expected a string 'component.variable', got {kind_of(value)}")
            return None
        try:
            ref = VariableRef.parse(value)
        except ValueError as error:
            self.problem(key, str(error))
            return None
        if ref.component not in components:
            self.problem(key, no_component(ref.component, components))
            return None
        if ref.variable == "*" and not allow_star:
            self.problem(key, "'*' (every output) is only allowed in record.variables")
            return None
        return ref

    # ------------------------------------------------------------------ sections
    def scenario(self, raw: dict, base_dir: Path, path: Path | None) -> Scenario | None:
        self.unknown_keys(raw, "", _TOP_KEYS)
        simulation = self.simulation(self.table(raw, "simulation", required=True))
        table = self.table(raw, "components", required=True) or {}
        components = self.components(table, base_dir)
        names = dict.fromkeys(table)  # every declared name, also those with a problem
        connections = self.connections(raw.get("connections", []), names)
        record = self.record(self.table(raw, "record", required=False) or {}, names, simulation)
        metrics = self.metrics(raw.get("metrics"), names, simulation)
        interlocks = self.interlocks(raw.get("interlocks"), names, metrics)
        if self.problems or simulation is None:
            return None
        if metrics.enabled:  # the metric signals are always recorded
            extra = tuple(v for v in metrics.variables() if v not in record.variables)
            record = RecordSpec(record.variables + extra, record.interval)
        return Scenario(simulation, tuple(components), tuple(connections), record, metrics,
                        path, MappingProxyType(dict(self.provenance)), interlocks)

    def simulation(self, table: dict | None) -> SimulationSettings | None:
        if table is None:
            return None
        self.unknown_keys(table, "simulation.", _SIMULATION_KEYS)
        start = self.number(table, "simulation", "start_time", default=0.0)
        stop = self.number(table, "simulation", "stop_time")
        step = self.number(table, "simulation", "step_size")
        algorithm = table.get("algorithm", "gauss-seidel")
        if algorithm not in ALGORITHMS:
            self.problem("simulation.algorithm",
                         f"expected one of {', '.join(ALGORITHMS)}, got {algorithm!r}")
            algorithm = None
        if None in (start, stop, step, algorithm):
            return None
        ok = True
        if step <= 0:
            self.problem("simulation.step_size", f"expected a positive number (s), got {step!r}")
            ok = False
        if stop <= start:
            self.problem("simulation.stop_time",
                         f"expected a time after start_time = {start!r} s, got {stop!r}")
            ok = False
        too_many = steps_problem(start, stop, step) if ok else None
        if too_many:
            self.problem("simulation.step_size", too_many)
            ok = False
        if ok and not whole_steps(stop - start, step):
            self.problem("simulation.stop_time", f"expected stop_time - start_time to be a whole "
                         f"number of step_size = {step!r} s, got {stop - start!r} s")
            ok = False
        return SimulationSettings(stop, step, start, algorithm) if ok else None

    def components(self, table: dict, base_dir: Path) -> list[ComponentSpec]:
        if not table:
            self.problem("components", "expected at least one component")
        specs = []
        for name, body in table.items():
            prefix = f"components.{name}"
            if not _NAME.match(name) or name in RESERVED_NAMES:
                self.problem(prefix, "expected a name of letters, digits and '_' (not "
                             f"starting with a digit, none of {', '.join(RESERVED_NAMES)})")
                continue
            if not isinstance(body, dict):
                self.problem(prefix, f"expected a table with 'fmu', got {kind_of(body)}")
                continue
            self.unknown_keys(body, prefix + ".", _COMPONENT_KEYS)
            spec = self.component(name, body, prefix, base_dir)
            if spec is not None:
                specs.append(spec)
        return specs

    def component(self, name: str, body: dict, prefix: str, base_dir: Path):
        fmu = body.get("fmu")
        if not isinstance(fmu, str) or not fmu.strip():
            got = "nothing" if fmu is None else f"{kind_of(fmu)} {fmu!r}"
            self.problem(prefix + ".fmu", "expected a built-in FMU name (e.g. 'EhstPlant') or "
                         f"a path to an .fmu file, got {got}")
            return None
        builtin, path = fmu, None
        if is_fmu_path(fmu):
            builtin, path = None, scenario_path(fmu, base_dir)
            if not path.is_file():
                self.problem(prefix + ".fmu", f"expected an FMU file, found none at '{path}'")
                return None
        parameters = body.get("parameters", {})
        if not isinstance(parameters, dict):
            self.problem(prefix + ".parameters",
                         f"expected a table of name = value, got {kind_of(parameters)}")
            parameters = {}
        values = {}
        for key, value in parameters.items():
            checked = self.parameter_value(value, f"{prefix}.parameters.{key}")
            if checked is not None:
                values[key] = (str(scenario_path(checked, base_dir)) if isinstance(
                    checked, str) and names_a_file(checked) else checked)
        return ComponentSpec(name, fmu, builtin, path, MappingProxyType(values))

    def parameter_value(self, value, key: str):
        scalar = (bool, int, float, str)
        if isinstance(value, scalar):
            return value
        if isinstance(value, list) and value and all(isinstance(v, scalar) for v in value):
            kinds = {bool if isinstance(v, bool) else (float if isinstance(v, (int, float))
                                                       else str) for v in value}
            if len(kinds) == 1:
                return tuple(value)
        self.problem(key, "expected a number, boolean, string, or a non-empty array of one of "
                     f"them, got {kind_of(value)} {value!r}")
        return None

    def connections(self, items, components: dict) -> list[ConnectionSpec]:
        if not isinstance(items, list):
            self.problem("connections", "expected an array of tables [[connections]] with "
                         f"'from' and 'to', got {kind_of(items)}")
            return []
        result = []
        for index, item in enumerate(items):
            prefix = f"connections[{index}]"
            if not isinstance(item, dict):
                self.problem(prefix, f"expected a table with 'from' and 'to', got {kind_of(item)}")
                continue
            self.unknown_keys(item, prefix + ".", _CONNECTION_KEYS)
            ends = []
            for end in ("from", "to"):
                if end not in item:
                    self.problem(f"{prefix}.{end}", "missing: expected 'component.port'")
                    ends.append(None)
                else:
                    ends.append(self.ref(item[end], f"{prefix}.{end}", components))
            check_units = item.get("check_units", True)
            if not isinstance(check_units, bool):
                self.problem(f"{prefix}.check_units", f"expected true or false, got "
                             f"{kind_of(check_units)}")
                continue
            if None not in ends:
                result.append(ConnectionSpec(ends[0], ends[1], check_units))
        return result

    def record(self, table: dict, components: dict, simulation) -> RecordSpec:
        self.unknown_keys(table, "record.", _RECORD_KEYS)
        items = table.get("variables", [])
        refs: list[VariableRef] = []
        if not isinstance(items, list):
            self.problem("record.variables", "expected an array of 'component.variable' "
                         f"strings, got {kind_of(items)}")
            items = []
        for index, item in enumerate(items):
            ref = self.ref(item, f"record.variables[{index}]", components, allow_star=True)
            if ref is not None and ref not in refs:
                refs.append(ref)
        interval = self.number(table, "record", "interval", required=False)
        if interval is not None and simulation is not None:
            if interval <= 0 or not whole_steps(interval, simulation.step_size):
                self.problem("record.interval", "expected a positive whole multiple of "
                             f"simulation.step_size = {simulation.step_size!r} s, "
                             f"got {interval!r}")
                interval = None
        return RecordSpec(tuple(refs), interval)
