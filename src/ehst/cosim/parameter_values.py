"""A component's parameter values checked against its FMU's model description and typed for
the FMI setters: the name (a declared parameter), the size (a vector's array), the type, and
the declared ``min``/``max`` (:func:`.parameter_ranges.range_problem`)."""

from __future__ import annotations

from ..errors import closest_names
from ..scenario.errors import Problem
from .interface import FmuInterface, ParameterAssignment
from .parameter_ranges import range_problem

__all__ = ["parameter_assignments"]


def parameter_assignments(spec, interface: FmuInterface, problems: list,
                          scenario) -> list[ParameterAssignment]:
    """The typed assignments of component ``spec``'s parameters to its FMU ``interface``;
    each value that is no declared parameter, of the wrong size or type, or out of its
    declared range is a Problem appended to ``problems`` (and not assigned)."""
    result = []
    known = [p.name for p in interface.ports_of("parameter")]
    for name, value in spec.parameters.items():
        key = f"components.{spec.name}.parameters.{name}"
        source = scenario.source_of(key)
        port = interface.port(name)
        if port is None or port.causality != "parameter":
            actual = f"'{name}' is an {port.causality}" if port is not None else f"no '{name}'"
            what = f"{interface.model_name} ('{interface.path.name}')"
            problems.append(Problem(source, key, f"{what} has {actual}: expected a "
                                    f"parameter, one of {closest_names(name, known)}"))
            continue
        values = list(value) if isinstance(value, tuple) else [value]
        if port.vector != isinstance(value, tuple) or len(values) != port.size:
            expected = f"an array of {port.size}" if port.vector else "a single value"
            problems.append(Problem(source, key, f"expected {expected} ({port.type}), got "
                                    f"{value!r}"))
            continue
        converted = [_convert(v, port.type) for v in values]
        if any(c is None for c in converted):
            problems.append(Problem(source, key, f"expected {_TYPE_TEXT[port.type]} for "
                                    f"{port.type} parameter '{name}', got {value!r}"))
            continue
        out_of_range = range_problem(name, port, converted)
        if out_of_range:
            problems.append(Problem(source, key, out_of_range))
            continue
        result.append(ParameterAssignment(name, port.type, port.vrs, tuple(converted)))
    return result


_TYPE_TEXT = {"Real": "a number", "Integer": "an integer", "Enumeration": "an integer",
              "Boolean": "true or false", "String": "a string"}


def _convert(value, kind: str):
    if kind == "Real" and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if kind in ("Integer", "Enumeration") and isinstance(value, int) and not isinstance(
            value, bool):
        return value
    if kind == "Boolean" and isinstance(value, bool):
        return value
    if kind == "String" and isinstance(value, str):
        return value
    return None
