"""The identified scenario: the input scenario with the estimates in its plant component.

Written from the parsed TOML (comments are not kept; a header says where it came from),
everything else as the input has it; file names relative to the input scenario's folder
are made absolute, so the new file runs from wherever it is written.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

from ..files import tomllib
from ..scenario.model import Scenario
from ..scenario.paths import names_a_file, scenario_path

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def plant_component(scenario: Scenario) -> str:
    """Name of the scenario's EhstPlant component (DataError-free: ValueError if none)."""
    names = [c.name for c in scenario.components if c.fmu == "EhstPlant"]
    if len(names) != 1:
        raise ValueError(f"{scenario.source}: expected one EhstPlant component, found "
                         f"{len(names)}")
    return names[0]


def identified_scenario_text(source: Path, plant: str, estimates: dict[str, float],
                             note: str) -> str:
    """TOML text of scenario file ``source`` with ``estimates`` in component ``plant``."""
    raw = tomllib.loads(Path(source).read_text())
    base = Path(source).resolve().parent
    for body in raw.get("components", {}).values():
        _absolute_files(body, base)
    parameters = raw["components"][plant].setdefault("parameters", {})
    parameters.update({k: float(v) for k, v in estimates.items()})
    header = "".join(f"# {line}\n" for line in note.splitlines())
    return header + "\n" + _tables(raw, [])


def _absolute_files(body: dict, base: Path) -> None:
    if isinstance(body.get("fmu"), str) and names_a_file(body["fmu"]) or str(
            body.get("fmu", "")).lower().endswith(".fmu"):
        body["fmu"] = str(scenario_path(body["fmu"], base))
    for key, value in body.get("parameters", {}).items():
        if isinstance(value, str) and names_a_file(value):
            body["parameters"][key] = str(scenario_path(value, base))


def _key(key: str) -> str:
    return key if _BARE_KEY.match(key) else json.dumps(key)


def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("nan" if math.isnan(value) else
                                                          ("inf" if value > 0 else "-inf"))
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {type(value).__name__} as TOML")


def _is_table_array(value) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def _tables(table: dict, path: list[str]) -> str:
    """Key/values of ``table`` first, then its sub-tables and arrays of tables."""
    lines = [f"{_key(k)} = {_value(v)}" for k, v in table.items()
             if not isinstance(v, dict) and not _is_table_array(v)
             or (isinstance(v, dict) and path[:1] == ["components"] and k == "parameters")]
    text = "\n".join(lines) + ("\n" if lines else "")
    for k, v in table.items():
        if isinstance(v, dict) and not (path[:1] == ["components"] and k == "parameters"):
            name = ".".join(_key(p) for p in [*path, k])
            text += f"\n[{name}]\n" + _tables(v, [*path, k])
        elif _is_table_array(v):
            name = ".".join(_key(p) for p in [*path, k])
            for item in v:
                text += f"\n[[{name}]]\n" + _tables(item, [*path, k])
    return text
