"""What an FMU offers (``ehst info``) and whether it keeps its promises (``ehst validate``).

:func:`read_info` groups the model description into ports (vectors ``x_act[1..8]`` as one)
with type, unit(s), default, description and, for outputs, the inputs they feed through
from. :func:`validation_problems` runs fmpy's validation (schema, names, ModelStructure,
start values, units) and ehst's own checks:

* units: every Real input, output and parameter has a unit, declared in UnitDefinitions with
  the SI base exponents its name says (``m/s2`` is m s^-2);
* dependencies: every output is listed in ModelStructure/Outputs with its ``dependencies``
  given (an absent attribute means "every input": a master that trusts it sees false
  algebraic loops) and in InitialUnknowns;
* port contract (docs/architecture.md): the ports of the model's role (plant, mapping,
  reference, controller, stabilizer, sensor, estimator, specimen) with their sizes,
  causalities and units (a port that declares no unit is accepted, as the master connects
  it; the units check above reports it); a plant and a reference have no direct
  feedthrough.

Any file that is not an FMU gives :class:`NotAnFmuError`, with a one-line message.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from ..archive import ArchiveError, check_fmu
from ..errors import EhstError
from .model_ports import Port, group_ports, listed_ports, read_scalars
from .units import WRENCH_UNITS, fmu_unit_definitions, unit_definition
from .units import pose_units as _pose

_CONTROLLER_INPUTS = {"pose_ref": _pose(), "vel_ref": _pose("/s"), "acc_ref": _pose("/s2"),
                      "jerk_ref": _pose("/s3"), "pose": _pose(), "vel": _pose("/s"),
                      "acc": _pose("/s2")}
#: role -> causality -> port -> units (one per element); the port table of docs/architecture.md
CONTRACTS = {
    "plant": {"input": {"i_valve": ("A",) * 8, "i_offset": ("A",) * 8},
              "output": {"x_act": ("m",) * 8, "v_act": ("m/s",) * 8, "a_act": ("m/s2",) * 8,
                         "p_load": ("Pa",) * 8, "f_act": ("N",) * 8, "pose_true": _pose()}},
    "mapping": {"input": {"x_act": ("m",) * 8, "v_act": ("m/s",) * 8,
                          "a_act": ("m/s2",) * 8, "u_dof": ("A",) * 6},
                "output": {"pose": _pose(), "vel": _pose("/s"), "acc": _pose("/s2"),
                           "u_act": ("A",) * 8}},
    "reference": {"input": {},
                  "output": {"pose_ref": _pose(), "vel_ref": _pose("/s"),
                             "acc_ref": _pose("/s2"), "jerk_ref": _pose("/s3")}},
    "controller": {"input": _CONTROLLER_INPUTS, "output": {"u_dof": ("A",) * 6}},
    "stabilizer": {"input": {"f_act": ("N",) * 8}, "output": {"i_offset": ("A",) * 8}},
    "sensor": {"input": {"x_act": ("m",) * 8, "v_act": ("m/s",) * 8, "a_act": ("m/s2",) * 8},
               "output": {"x_meas": ("m",) * 8, "v_meas": ("m/s",) * 8,
                          "a_meas": ("m/s2",) * 8}},
    "estimator": {"input": {"x_meas": ("m",) * 8, "a_meas": ("m/s2",) * 8},
                  "output": {"x_est": ("m",) * 8, "v_est": ("m/s",) * 8}},
    # what takes the built-in Specimen's place: the table's motion in, the wrench on it out
    # (to EhstPlant.f_ext); the floors' responses are the built-in's own diagnostics
    "specimen": {"input": {"pose": _pose(), "vel": _pose("/s")},
                 "output": {"wrench": WRENCH_UNITS}},
}
#: roles whose outputs must not depend directly on any input
NO_FEEDTHROUGH = ("plant", "reference")
#: built-in model name -> role
ROLES = {"EhstPlant": "plant", "DofMapping": "mapping", "Reference": "reference",
         "ThreeState": "controller", "Smc": "controller", "Asmc": "controller",
         "Ismc": "controller", "Aismc": "controller", "PressureStabilizer": "stabilizer",
         "Sensor": "sensor", "VelocityEstimator": "estimator", "Specimen": "specimen"}


class NotAnFmuError(ValueError, EhstError):
    """A file that is not an FMU (the one-line message says why)."""


@dataclass
class FmuInfo:
    """The model description of one FMU, grouped into ports."""

    path: Path
    model_name: str
    description: str
    fmi_version: str
    generation_tool: str
    guid: str
    step_size: float | None
    stop_time: float | None
    ports: list[Port] = field(default_factory=list)  # top-level ports, in vr order
    model_description: object = None
    #: output port name -> the input ports it feeds through from (None: undeclared, every one)
    depends_on: dict = field(default_factory=dict)

    def ports_of(self, causality: str) -> list[Port]:
        return [p for p in self.ports if p.causality == causality]


def unit_text(port: Port) -> str:
    """The port's unit, or its elements' units if they differ ('-': none)."""
    units = [u or "-" for u in port.units]
    return units[0] if len(set(units)) == 1 else " ".join(units)


def start_text(port: Port) -> str:
    """The port's start value, or its elements' if they differ."""
    starts = ["" if s is None else _text(s) for s in port.starts]
    return starts[0] if len(set(starts)) == 1 else " ".join(starts)


def _text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return repr(value) if value == "" or " " in value else value
    return f"{value:g}" if isinstance(value, float) else str(value)


def read_model(path):
    """fmpy's model description of ``path``; NotAnFmuError if it is no FMU."""
    from fmpy import read_model_description

    path = Path(path)
    if not path.exists():
        raise NotAnFmuError(f"'{path}': no such file")
    if path.is_dir() or not zipfile.is_zipfile(path):
        raise NotAnFmuError(f"'{path}' is not an FMU: not a zip archive")
    try:
        check_fmu(path)  # safe member names, bounded sizes, a modelDescription.xml
    except ArchiveError as error:
        raise NotAnFmuError(str(error)) from None
    try:
        return read_model_description(str(path), validate=False)
    except Exception as error:  # fmpy raises bare Exception, lxml its own
        first = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise NotAnFmuError(f"'{path}' is not an FMU: unreadable modelDescription.xml "
                            f"({first})") from None


def read_info(path) -> FmuInfo:
    """Ports, parameters, units, defaults and descriptions of the FMU at ``path``."""
    md = read_model(path)
    experiment = md.defaultExperiment
    info = FmuInfo(Path(path), md.modelName, md.description or "", str(md.fmiVersion),
                   md.generationTool or "", md.guid,
                   None if experiment is None or experiment.stepSize is None
                   else float(experiment.stepSize),
                   None if experiment is None or experiment.stopTime is None
                   else float(experiment.stopTime), model_description=md)
    info.ports = listed_ports(group_ports(read_scalars(md)))
    owner = {s.name: port.name for port in info.ports for s in port.scalars}
    declared = {u.variable.name: u.dependencies for u in md.outputs}
    for port in info.ports_of("output"):
        deps = [declared.get(s.name) for s in port.scalars]
        info.depends_on[port.name] = None if any(d is None for d in deps) else tuple(sorted(
            {owner.get(d.name, d.name) for ds in deps for d in ds if d.causality == "input"}))
    return info


_SECTIONS = (("input", "inputs"), ("output", "outputs"), ("parameter", "parameters"),
             ("calculatedParameter", "calculated parameters"))


def format_info(info: FmuInfo) -> str:
    """``ehst info`` text: a header, then a table per causality."""
    lines = [f"{info.model_name}: {info.description}".rstrip(": "),
             f"  file: {info.path}",
             f"  FMI {info.fmi_version} co-simulation, generated by "
             f"{info.generation_tool or 'an unknown tool'}",
             "  default experiment: step "
             + ("-" if info.step_size is None else f"{info.step_size:g} s")
             + ", stop " + ("-" if info.stop_time is None else f"{info.stop_time:g} s")]
    for causality, title in _SECTIONS:
        ports = info.ports_of(causality)
        if not ports:
            continue
        lines.append(f"{title} ({len(ports)}):")
        rows = []
        for p in ports:
            extra = ""
            if causality == "output":
                depends = info.depends_on.get(p.name)
                extra = ("  [feedthrough from: every input (undeclared)]" if depends is None
                         else f"  [feedthrough from: {', '.join(depends) or 'none'}]")
            start = f"= {start_text(p)}" if causality != "output" and start_text(p) else ""
            rows.append((p.label, p.type, unit_text(p), start, p.description + extra))
        widths = [max(len(r[i]) for r in rows) for i in range(4)]
        for row in rows:
            cells = [c.ljust(w) for c, w in zip(row[:4], widths, strict=True)] + [row[4]]
            lines.append("  " + "  ".join(cells).rstrip())
    return "\n".join(lines)


def info_dict(info: FmuInfo) -> dict:
    """``ehst info --json``: the same content as data."""
    return {"model": info.model_name, "description": info.description,
            "fmi_version": info.fmi_version, "generation_tool": info.generation_tool,
            "guid": info.guid, "default_step_size": info.step_size,
            "default_stop_time": info.stop_time,
            "ports": [{"name": p.name, "causality": p.causality, "type": p.type,
                       "size": p.size if p.vector else None, "units": list(p.units),
                       "start": list(p.starts), "description": p.description,
                       "depends_on": _depends_json(info, p)}
                      for p in info.ports]}


def _depends_json(info: FmuInfo, port: Port) -> list | None:
    if port.causality != "output":
        return None
    depends = info.depends_on.get(port.name)
    return None if depends is None else list(depends)


def validation_problems(path, role: str | None = None) -> list[str]:
    """Every problem fmpy's validation and ehst's checks find in the FMU at ``path``.

    ``role`` (a key of :data:`CONTRACTS`) selects the port contract to check; default: the
    built-in model's own role, or none for a model ehst does not know.
    """
    from fmpy.validation import validate_fmu

    info = read_info(path)
    problems = [f"fmpy: {p}" for p in validate_fmu(str(path))]
    problems += _unit_problems(info)
    problems += _dependency_problems(info)
    role = role or ROLES.get(info.model_name)
    if role is not None:
        problems += contract_problems(info, role)
    return problems


def _unit_problems(info: FmuInfo) -> list[str]:
    problems = []
    defined = fmu_unit_definitions(info.model_description)
    for port in info.ports:
        if port.type != "Real" or port.causality not in ("input", "output", "parameter"):
            continue
        for unit in sorted({u for u in port.units if u}):
            parsed, declared = unit_definition(unit), defined.get(unit)
            if declared is None:
                problems.append(f"units: '{port.label}' is in '{unit}', which UnitDefinitions "
                                "does not declare")
            elif parsed is not None and not parsed.equal(declared):
                problems.append(f"units: UnitDefinitions gives '{unit}' the base exponents "
                                f"{declared.base_attributes()}, its name says "
                                f"{parsed.base_attributes()}")
        if None in port.units:
            problems.append(f"units: {port.causality} '{port.label}' has no unit (SI units "
                            "everywhere; use '1' for a dimensionless value)")
    return problems


def _dependency_problems(info: FmuInfo) -> list[str]:
    md = info.model_description
    listed = {u.variable.name: u for u in md.outputs}
    initial = {u.variable.name for u in md.initialUnknowns}
    problems = []
    for variable in md.modelVariables:
        if variable.causality != "output":
            continue
        if variable.name not in listed:
            problems.append(f"dependencies: output '{variable.name}' is missing from "
                            "ModelStructure/Outputs")
        elif listed[variable.name].dependencies is None:
            problems.append(f"dependencies: output '{variable.name}' does not declare its "
                            "dependencies (read as: depends on every input)")
        if variable.name not in initial:
            problems.append(f"dependencies: output '{variable.name}' is missing from "
                            "ModelStructure/InitialUnknowns")
    return problems


def contract_problems(info: FmuInfo, role: str) -> list[str]:
    """Ports of ``role`` (the table of docs/architecture.md) the FMU lacks or declares
    differently."""
    if role not in CONTRACTS:
        raise ValueError(f"unknown role '{role}': expected one of {', '.join(CONTRACTS)}")
    ports = {(p.name, p.causality): p for p in info.ports}
    problems = []
    for causality, expected in CONTRACTS[role].items():
        for name, units in expected.items():
            port = ports.get((name, causality))
            what = f"contract ({role}): {causality} '{name}[{len(units)}]'"
            if port is None:
                other = [p for p in info.ports if p.name == name]
                found = f"it is an {other[0].causality}" if other else "none"
                problems.append(f"{what} is missing ({found})")
                continue
            if port.type != "Real" or port.size != len(units):
                problems.append(f"{what}: found {port.type} {port.label}")
            elif any(found and found != unit for found, unit in zip(port.units, units,
                                                                    strict=True)):
                problems.append(f"{what}: units {' '.join(u or '-' for u in port.units)}, "
                                f"expected {' '.join(units)}")
    if role in NO_FEEDTHROUGH:
        for port in info.ports_of("output"):
            depends = info.depends_on.get(port.name)
            if depends != ():
                inputs = "every input" if depends is None else ", ".join(depends)
                problems.append(f"contract ({role}): output '{port.label}' must not depend "
                                f"directly on inputs, declares: {inputs}")
    return problems
