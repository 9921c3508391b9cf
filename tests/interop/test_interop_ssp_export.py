"""``export_ssp``: a schema-valid SSP 1.0 archive with every component, connector, connection,
parameter value, unit and the default experiment; and the round trip back to a Scenario that
runs exactly as the TOML does."""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from interop_helpers import PAPER, edit_model_description, without_unit_definitions, write_text
from lxml import etree
from numpy.testing import assert_array_equal

from ehst.cosim import resolve_system, simulate
from ehst.scenario import load_scenario
from ehst.ssp import export_ssp, load_ssp_scenario

SCHEMAS = Path(os.path.dirname(fmpy.__file__)) / "ssp" / "schema"
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}

SMALL = """
[simulation]
stop_time = 0.01
step_size = 0.001

[components.src]
fmu = "{CosimCounter}"
parameters = { scale = 0.5, offset_steps = 2, negate = true, label = "x y", axes = 3 }

[components.g]
fmu = "{CosimGain}"
parameters = { k = 3.0 }

[[connections]]
from = "src.y"
to = "g.u"
[[connections]]
from = "src.y6"
to = "g.u6"

[record]
variables = ["g.y", "g.y6", "src.y"]
interval = 0.002
"""


def write(folder: Path, text: str, fmus: dict) -> Path:
    return write_text(folder, "small.toml", text, fmus)


@pytest.fixture
def small(tmp_path, test_fmus):
    """(scenario, exported archive, the archive's parsed SSD) of the small scenario."""
    scenario = load_scenario(write(tmp_path, SMALL, test_fmus))
    archive = export_ssp(scenario, tmp_path / "out" / "small.ssp")
    with zipfile.ZipFile(archive) as z:
        ssd = etree.fromstring(z.read("SystemStructure.ssd"))
    return scenario, archive, ssd


def schema(name: str) -> etree.XMLSchema:
    return etree.XMLSchema(file=str(SCHEMAS / name))


def test_the_system_structure_is_valid_ssp_1_0(small):
    _, _, ssd = small
    description = schema("SystemStructureDescription.xsd")
    assert description.validate(etree.ElementTree(ssd)), description.error_log
    values = schema("SystemStructureParameterValues.xsd")
    sets = ssd.findall(".//ssv:ParameterSet", NS)
    assert len(sets) == 2
    for parameter_set in sets:
        assert values.validate(etree.ElementTree(parameter_set)), values.error_log


def test_the_system_is_named_after_the_scenario_file(small):
    _, _, ssd = small  # from small.toml
    assert ssd.get("name") == "small"
    assert ssd.find("ssd:System", NS).get("name") == "small"


def test_the_archive_holds_each_fmu_byte_for_byte(small, test_fmus):
    _, archive, ssd = small
    with zipfile.ZipFile(archive) as z:
        assert sorted(z.namelist()) == ["SystemStructure.ssd", "resources/CosimCounter.fmu",
                                        "resources/CosimGain.fmu"]
        for model in ("CosimCounter", "CosimGain"):
            assert z.read(f"resources/{model}.fmu") == test_fmus[model].read_bytes()
    sources = {c.get("name"): c.get("source") for c in ssd.iterfind(".//ssd:Component", NS)}
    assert sources == {"src": "resources/CosimCounter.fmu", "g": "resources/CosimGain.fmu"}


def connectors(ssd, component: str) -> dict:
    element = ssd.find(f".//ssd:Component[@name='{component}']", NS)
    result = {}
    for connector in element.iterfind("ssd:Connectors/ssd:Connector", NS):
        kind = connector[0]
        result[connector.get("name")] = (connector.get("kind"), etree.QName(kind).localname,
                                         kind.get("unit"))
    return result


def test_every_port_is_a_connector_with_kind_type_and_unit(small):
    _, _, ssd = small
    g = connectors(ssd, "g")
    # CosimGain declares k, u, u6[6], y, y6[6] (tests/cosim/fmus/cosim_test_gain.py)
    assert g["k"] == ("parameter", "Real", "1")
    assert g["u"] == ("input", "Real", "m")
    assert g["y"] == ("output", "Real", "m")
    assert [g[f"u6[{i}]"] for i in range(1, 7)] == [("input", "Real", u) for u in
                                                     ("m", "m", "m", "rad", "rad", "rad")]
    assert len(g) == 1 + 1 + 6 + 1 + 6
    src = connectors(ssd, "src")
    assert src["offset_steps"] == ("parameter", "Integer", None)
    assert src["negate"] == ("parameter", "Boolean", None)
    assert src["label"] == ("parameter", "String", None)
    assert src["speed"] == ("output", "Real", "m/s")


def test_units_are_defined_by_their_si_base_exponents(small):
    _, _, ssd = small
    units = {u.get("name"): dict(u.find("ssc:BaseUnit", NS).attrib)
             for u in ssd.iterfind("ssd:Units/ssc:Unit", NS)}
    assert units == {"1": {}, "m": {"m": "1"}, "m/s": {"m": "1", "s": "-1"},
                     "rad": {"rad": "1"}}


def test_vectors_are_connected_element_by_element(small):
    _, _, ssd = small
    pairs = [(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
              c.get("endConnector")) for c in ssd.iterfind(".//ssd:Connection", NS)]
    expected = [("src", "y", "g", "u")] + [("src", f"y6[{i}]", "g", f"u6[{i}]")
                                          for i in range(1, 7)]
    assert pairs == expected


def test_scenario_values_are_one_inline_parameter_set(small):
    _, _, ssd = small
    src = ssd.find(".//ssd:Component[@name='src']", NS)
    bindings = src.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS)
    assert len(bindings) == 1  # libcosim applies only the first parameter set
    values = {p.get("name"): (etree.QName(p[0]).localname, p[0].get("value"))
              for p in bindings[0].iterfind(".//ssv:Parameter", NS)}
    assert values == {"scale": ("Real", "0.5"), "offset_steps": ("Integer", "2"),
                      "negate": ("Boolean", "true"), "label": ("String", "x y"),
                      "axes": ("Integer", "3")}


def test_every_component_set_has_the_one_shared_name(small):
    """A host applying sets by name (Ecos) applies the whole system with one name."""
    _, _, ssd = small
    names = {s.get("name") for s in ssd.iterfind(".//ssv:ParameterSet", NS)}
    assert names == {"default"}


def test_default_experiment_and_libcosim_step(small):
    _, _, ssd = small
    experiment = ssd.find("ssd:DefaultExperiment", NS)
    assert (float(experiment.get("startTime")), float(experiment.get("stopTime"))) == (0, 0.01)
    step = experiment.find(".//osp:FixedStepAlgorithm", NS)
    assert float(step.get("baseStepSize")) == 0.001


def test_round_trip_gives_the_same_scenario_and_the_same_rows(small):
    scenario, archive, _ = small
    again = load_ssp_scenario(archive)
    assert again.simulation == scenario.simulation
    assert again.record == scenario.record
    assert [(c.source, c.target, c.check_units) for c in again.connections] == [
        (c.source, c.target, c.check_units) for c in scenario.connections]
    assert {c.name: dict(c.parameters) for c in again.components} == {
        c.name: dict(c.parameters) for c in scenario.components}
    first = simulate(resolve_system(scenario))
    second = simulate(resolve_system(again))
    assert first.ok and second.ok
    assert second.columns == first.columns
    assert_array_equal(second.rows, first.rows)
    # closed form: y(t_k) = -0.5 (k + 2) (negate), through the gain k = 3 with no delay
    k = np.round(first.time / 0.001)
    assert_array_equal(first.column("g.y"), 3.0 * -0.5 * (k + 2))


def test_metrics_of_other_signals_make_the_round_trip(tmp_path, test_fmus):
    text = SMALL + """
[metrics]
reference_pose = "src.y6"
pose = "g.y6"
reference_acc = "src.y6"
acc = "g.y6"
band_hz = [0.5, 5.0]
start_time = 0.002
"""
    scenario = load_scenario(write(tmp_path, text, test_fmus))
    assert scenario.metrics.enabled and str(scenario.metrics.pose) == "g.y6"
    again = load_ssp_scenario(export_ssp(scenario, tmp_path / "metrics.ssp"))
    assert again.metrics == scenario.metrics


def test_check_units_false_becomes_suppress_unit_conversion(tmp_path, test_fmus):
    text = SMALL.replace('from = "src.y"\nto = "g.u"',
                         'from = "src.speed"\nto = "g.u"\ncheck_units = false')
    scenario = load_scenario(write(tmp_path, text, test_fmus))
    archive = export_ssp(scenario, tmp_path / "a" / "b" / "speed.ssp")  # folders made
    with zipfile.ZipFile(archive) as z:
        ssd = etree.fromstring(z.read("SystemStructure.ssd"))
    first = ssd.find(".//ssd:Connection", NS)
    assert (first.get("startConnector"), first.get("suppressUnitConversion")) == ("speed",
                                                                                   "true")
    assert load_ssp_scenario(archive).connections[0].check_units is False


def test_two_fmu_files_of_one_model_get_two_resource_names(tmp_path, test_fmus):
    # the same model from two files: resources/CosimGain.fmu, then resources/CosimGain_2.fmu
    other = tmp_path / "other" / "CosimGain.fmu"
    other.parent.mkdir()
    other.write_bytes(test_fmus["CosimGain"].read_bytes())
    text = SMALL.replace('[[connections]]', f'[components.g2]\nfmu = "{other}"\n\n'
                         '[[connections]]', 1)
    archive = export_ssp(load_scenario(write(tmp_path, text, test_fmus)), tmp_path / "two.ssp")
    with zipfile.ZipFile(archive) as z:
        ssd = etree.fromstring(z.read("SystemStructure.ssd"))
    sources = {c.get("name"): c.get("source") for c in ssd.iterfind(".//ssd:Component", NS)}
    assert sources == {"src": "resources/CosimCounter.fmu", "g": "resources/CosimGain.fmu",
                       "g2": "resources/CosimGain_2.fmu"}


def test_units_an_fmu_names_without_defining_are_the_standard_ones(tmp_path, test_fmus):
    # the gain's model description without UnitDefinitions: its u, y in "m" still get the
    # unit, defined as the metre
    gain = tmp_path / "plain" / "CosimGain.fmu"
    gain.parent.mkdir()
    gain.write_bytes(test_fmus["CosimGain"].read_bytes())
    edit_model_description(gain, without_unit_definitions)
    fmus = dict(test_fmus, CosimGain=gain)
    archive = export_ssp(load_scenario(write(tmp_path, SMALL, fmus)), tmp_path / "plain.ssp")
    with zipfile.ZipFile(archive) as z:
        ssd = etree.fromstring(z.read("SystemStructure.ssd"))
    g = connectors(ssd, "g")
    assert (g["u"], g["y"], g["k"]) == (("input", "Real", "m"), ("output", "Real", "m"),
                                        ("parameter", "Real", "1"))
    units = {u.get("name"): dict(u.find("ssc:BaseUnit", NS).attrib)
             for u in ssd.iterfind("ssd:Units/ssc:Unit", NS)}
    assert units["m"] == {"m": "1"}


def test_paper_scenario_round_trip_is_exact(tmp_path):
    overrides = [("simulation.stop_time", 0.02)]
    scenario = load_scenario(PAPER, overrides)
    archive = export_ssp(scenario, tmp_path / "paper.ssp")
    with zipfile.ZipFile(archive) as z:
        ssd = etree.fromstring(z.read("SystemStructure.ssd"))
    # 4x6 reference->controller, 3x6 mapping->controller, 6 u_dof, 8 u_act, 3x8 strokes,
    # 8 forces, 8 offsets (scenarios/paper_random.toml)
    assert len(ssd.findall(".//ssd:Connection", NS)) == 24 + 18 + 6 + 8 + 24 + 8 + 8
    again = load_ssp_scenario(archive)
    assert again.metrics == scenario.metrics and again.record == scenario.record
    first = simulate(resolve_system(scenario))
    second = simulate(resolve_system(again))
    assert first.ok and second.ok
    assert second.columns == first.columns
    assert_array_equal(second.rows, first.rows)


def test_an_archive_with_per_component_set_names_still_runs(tmp_path):
    """The layout ehst wrote before: one set per component named '<component>_parameters'."""
    scenario = load_scenario(PAPER, [("simulation.stop_time", 0.02),
                                     ("reference.rms", 0.0005), ("controller.c1", 500.0)])
    archive = export_ssp(scenario, tmp_path / "paper.ssp")
    with zipfile.ZipFile(archive) as z:
        members = {name: z.read(name) for name in z.namelist()}
    ssd = etree.fromstring(members["SystemStructure.ssd"])
    for component in ssd.iterfind(".//ssd:Component", NS):
        for parameter_set in component.iterfind(".//ssv:ParameterSet", NS):
            parameter_set.set("name", f"{component.get('name')}_parameters")
    members["SystemStructure.ssd"] = etree.tostring(ssd, xml_declaration=True,
                                                    encoding="UTF-8")
    old = tmp_path / "old.ssp"
    with zipfile.ZipFile(old, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)
    assert b"controller_parameters" in zipfile.ZipFile(old).read("SystemStructure.ssd")
    loaded = load_ssp_scenario(old)
    assert dict(loaded.component("controller").parameters)["c1"] == 500.0
    assert_array_equal(simulate(resolve_system(loaded)).rows,
                       simulate(resolve_system(scenario)).rows)
