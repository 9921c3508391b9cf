"""``--set NAME.KEY=VALUE`` and ``--swap COMPONENT=FMU``: parsing, and applying them to the
raw scenario dict before it is checked (so their values get the same checks as the file's,
and problems name the option they came from)."""

from __future__ import annotations

from pathlib import Path

from ..errors import closest_names
from ..files import tomllib
from .errors import Problem, ScenarioError
from .paths import is_fmu_path


def parse_override(text: str) -> tuple[str, object]:
    """``"plant.mass=3000"`` -> ``("plant.mass", 3000)``; the value is read as a TOML value
    (number, boolean, quoted string, array), else taken as a bare string."""
    key, eq, value = text.partition("=")
    key = key.strip()
    if not eq or not key or "." not in key:
        raise ScenarioError([Problem("--set", text, "expected NAME.KEY=VALUE, e.g. "
                                     "plant.mass=3000 or simulation.stop_time=20")])
    try:
        parsed = tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value.strip()
    return key, parsed


def parse_swap(text: str) -> tuple[str, str]:
    """``"controller=Smc"`` -> ``("controller", "Smc")`` (a built-in name or an .fmu path)."""
    name, eq, fmu = text.partition("=")
    if not eq or not name.strip() or not fmu.strip():
        raise ScenarioError([Problem("--swap", text, "expected NAME=FMU, e.g. controller=Smc "
                                     "or controller=path/Other.fmu")])
    return name.strip(), fmu.strip()


def apply_overrides(raw: dict, overrides, swaps, problems: list, provenance: dict) -> None:
    """Write ``overrides`` and ``swaps`` into ``raw`` (in place); record in ``provenance``
    the scenario key -> option each value came from, and append to ``problems`` options that
    name no component."""
    components = raw.get("components") if isinstance(raw.get("components"), dict) else {}
    for item in overrides:
        key, value = parse_override(item) if isinstance(item, str) else item
        head, _, rest = key.partition(".")
        option = f"--set {key}"
        if head in ("simulation", "record", "metrics", "interlocks"):
            table = raw.setdefault(head, {})
            if not isinstance(table, dict):
                continue  # the file's own problem is reported by the checks
            table[rest] = value
            provenance[f"{head}.{rest}"] = option
        elif head in components and isinstance(components[head], dict):
            parameters = components[head].setdefault("parameters", {})
            if isinstance(parameters, dict):
                parameters[rest] = value
                provenance[f"components.{head}.parameters.{rest}"] = option
        else:
            problems.append(Problem(option, head, no_component(head, components)))
    for item in swaps:
        name, fmu = parse_swap(item) if isinstance(item, str) else item
        if name not in components or not isinstance(components[name], dict):
            problems.append(Problem(f"--swap {name}={fmu}", name, no_component(name, components)))
            continue
        components[name]["fmu"] = str(Path(fmu).resolve()) if is_fmu_path(fmu) else fmu
        provenance[f"components.{name}.fmu"] = f"--swap {name}={fmu}"


def no_component(name: str, components) -> str:
    """The message for a name that is no component of ``components``."""
    known = closest_names(name, components)
    return f"no component '{name}' in the scenario (components: {known})"
