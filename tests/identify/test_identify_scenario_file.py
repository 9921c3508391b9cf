"""The identified scenario written back: estimates in, file names absolute, the rest kept."""

from __future__ import annotations

from pathlib import Path

from ehst.identify.scenario_file import identified_scenario_text, plant_component
from ehst.scenario import load_scenario

REPO = Path(__file__).resolve().parents[2]


def test_a_record_scenario_written_elsewhere_still_finds_its_records(tmp_path):
    source = REPO / "scenarios" / "elcentro.toml"
    original = load_scenario(source)
    plant = plant_component(original)
    text = identified_scenario_text(source, plant, {"dead_zone": 0.008, "rated_flow": 0.006},
                                    "identified\nfrom a test")
    assert text.startswith("# identified\n# from a test\n")
    (tmp_path / "scenario.toml").write_text(text)
    written = load_scenario(tmp_path / "scenario.toml")
    assert written.component(plant).parameters == {"dead_zone": 0.008, "rated_flow": 0.006}
    reference = written.component("reference").parameters
    for axis in "xyz":
        path = Path(reference[f"record_{axis}"])
        assert path.is_absolute() and path.is_file()
    assert reference["scale"] == original.component("reference").parameters["scale"]
    assert written.connections == original.connections
    assert written.metrics == original.metrics and written.interlocks == original.interlocks
