"""The identified scenario: the input scenario with the estimates in its plant component.

Written from the parsed TOML (comments are not kept; a header says where it came from),
everything else as the input has it; file names relative to the input scenario's folder
are made absolute, so the new file runs from wherever it is written.
"""

from __future__ import annotations

from pathlib import Path

from ..files import tomllib
from ..scenario.model import Scenario
from ..scenario.paths import names_a_file, scenario_path
from ..scenario.toml_text import toml_text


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
    return header + "\n" + toml_text(raw)


def _absolute_files(body: dict, base: Path) -> None:
    if isinstance(body.get("fmu"), str) and names_a_file(body["fmu"]) or str(
            body.get("fmu", "")).lower().endswith(".fmu"):
        body["fmu"] = str(scenario_path(body["fmu"], base))
    for key, value in body.get("parameters", {}).items():
        if isinstance(value, str) and names_a_file(value):
            body["parameters"][key] = str(scenario_path(value, base))
