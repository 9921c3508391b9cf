"""``load_ssp_scenario``: an SSD written as another tool would (no ehst annotation) runs here, and
bad systems are refused with a message naming the element."""

from __future__ import annotations

import subprocess
import sys
import zipfile

import numpy as np
import pytest
from interop_helpers import (
    edit_model_description,
    make_folder,
    ssd_text,
    without_unit_definitions,
    zip_folder,
)
from numpy.testing import assert_array_equal

from ehst.cosim import resolve_system, simulate
from ehst.scenario import ScenarioError
from ehst.ssp import load_ssp_scenario


def test_a_foreign_ssd_runs_with_bindings_applied_in_order(tmp_path, test_fmus):
    ssd = make_folder(tmp_path / "sys", test_fmus, ssd_text())
    scenario = load_ssp_scenario(ssd)
    sim = scenario.simulation
    assert (sim.start_time, sim.stop_time, sim.step_size) == (0.0, 0.005, 0.001)
    # the later binding overrides scale; offset_steps stays from the first; k from gain.ssv
    assert dict(scenario.component("src").parameters) == {"scale": 3.0, "offset_steps": 1}
    assert dict(scenario.component("g").parameters) == {"k": 10.0}
    result = simulate(resolve_system(scenario))
    assert result.ok
    # without an ehst annotation every output of every component is recorded
    assert {"src.y", "src.speed", "src.y6[6]", "g.y", "g.y6[1]"} <= set(result.columns)
    k = np.round(result.time / 0.001)
    assert_array_equal(result.column("src.y"), 3.0 * (k + 1))  # scale * (k + offset_steps)
    assert_array_equal(result.column("g.y"), 10.0 * 3.0 * (k + 1))  # gain, no delay


def test_the_same_folder_zipped_is_an_ssp_archive(tmp_path, test_fmus):
    folder = tmp_path / "sys"
    make_folder(folder, test_fmus, ssd_text())
    archive = zip_folder(folder, tmp_path / "foreign.ssp")
    extract = tmp_path / "unpacked"
    scenario = load_ssp_scenario(archive, extract_dir=extract)
    assert (extract / "resources" / "CosimGain.fmu").is_file()
    assert scenario.component("g").path == (extract / "resources" / "CosimGain.fmu").resolve()
    assert dict(scenario.component("src").parameters)["scale"] == 3.0


def test_the_default_experiment_gives_the_start_and_stop_times(tmp_path, test_fmus):
    text = ssd_text().replace('startTime="0" stopTime="0.005"',
                              'startTime="0.25" stopTime="0.3"')
    sim = load_ssp_scenario(make_folder(tmp_path / "sys", test_fmus, text)).simulation
    assert (sim.start_time, sim.stop_time, sim.step_size) == (0.25, 0.3, 0.001)


def _gain_of(ssd):
    result = simulate(resolve_system(load_ssp_scenario(ssd)))
    assert result.ok
    k = np.round(result.time / 0.001)
    assert_array_equal(result.column("g.y"), 10.0 * 3.0 * (k + 1))  # connected src.y -> g.u


def test_equal_units_under_other_names_connect(tmp_path, test_fmus):
    # g.u declared in "meter", defined in the SSD as the metre: the same unit as src.y's "m"
    text = ssd_text(u_unit='unit="meter"').replace(
        '<ssc:Unit name="mm">', '<ssc:Unit name="meter"><ssc:BaseUnit m="1"/></ssc:Unit>\n'
        '    <ssc:Unit name="mm">')
    _gain_of(make_folder(tmp_path / "sys", test_fmus, text))


def test_an_fmu_without_unit_definitions_has_the_standard_units(tmp_path, test_fmus):
    # a third-party FMU may name its units without defining them: "m" is then the metre
    ssd = make_folder(tmp_path / "sys", test_fmus, ssd_text(u_unit='unit="m"'))
    edit_model_description(ssd.parent / "resources" / "CosimGain.fmu",
                           without_unit_definitions)
    _gain_of(ssd)


def _gain_input_in_mm(ssd) -> None:
    def in_mm(text):
        text = text.replace("<UnitDefinitions>", '<UnitDefinitions><Unit name="mm"><BaseUnit '
                            'm="1" factor="0.001"/></Unit>', 1)
        head, rest = text.split('name="u" valueReference="1"', 1)
        return head + 'name="u" valueReference="1"' + rest.replace('unit="m"', 'unit="mm"', 1)

    edit_model_description(ssd.parent / "resources" / "CosimGain.fmu", in_mm)


def test_fmu_units_equal_under_other_names_connect_unchecked_by_name(tmp_path, test_fmus):
    # the gain's u in "meter", defined as the metre: src.y's "m" connects, and the scenario
    # does not compare the two names again (check_units off for that connection)
    ssd = make_folder(tmp_path / "sys", test_fmus, ssd_text())

    def in_meter(text):
        text = text.replace("<UnitDefinitions>", '<UnitDefinitions><Unit name="meter"><BaseUnit '
                            'm="1"/></Unit>', 1)
        head, rest = text.split('name="u" valueReference="1"', 1)
        return head + 'name="u" valueReference="1"' + rest.replace('unit="m"', 'unit="meter"',
                                                                   1)

    edit_model_description(ssd.parent / "resources" / "CosimGain.fmu", in_meter)
    scenario = load_ssp_scenario(ssd)
    assert [c.check_units for c in scenario.connections] == [False]
    _gain_of(ssd)


def test_fmu_units_that_need_a_conversion_are_refused_unless_suppressed(tmp_path, test_fmus):
    # src.y in m into the gain's u in mm (both FMU units): compatible, but not converted
    ssd = make_folder(tmp_path / "sys", test_fmus, ssd_text())
    _gain_input_in_mm(ssd)
    with pytest.raises(ScenarioError, match=r"Connection 1 \(src.y -> g.u\): 'src.y' is in m, "
                       r"'g.u' in mm: this needs a unit conversion, which ehst does not do "
                       r"\(or set suppressUnitConversion=\"true\"\)"):
        load_ssp_scenario(ssd)
    suppressed = make_folder(tmp_path / "suppressed", test_fmus, ssd_text().replace(
        'endConnector="u"/>', 'endConnector="u" suppressUnitConversion="true"/>'))
    _gain_input_in_mm(suppressed)
    scenario = load_ssp_scenario(suppressed)
    assert [c.check_units for c in scenario.connections] == [False]
    assert simulate(resolve_system(scenario)).ok


def test_a_partly_connected_vector_stays_element_by_element(tmp_path, test_fmus):
    # src.y6[1] -> g.u6[1] alone: one element, not the whole vector
    text = ssd_text().replace(
        '<ssd:Connector name="speed" kind="output"><ssc:Real/></ssd:Connector>',
        '<ssd:Connector name="speed" kind="output"><ssc:Real/></ssd:Connector>\n'
        '          <ssd:Connector name="y6[1]" kind="output"><ssc:Real/></ssd:Connector>').replace(
        '<ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>',
        '<ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>\n'
        '          <ssd:Connector name="u6[1]" kind="input"><ssc:Real/></ssd:Connector>').replace(
        "\n    </ssd:Connections>", '\n      <ssd:Connection startElement="src" '
        'startConnector="y6[1]" endElement="g" endConnector="u6[1]"/>\n    </ssd:Connections>')
    scenario = load_ssp_scenario(make_folder(tmp_path / "sys", test_fmus, text))
    assert [(str(c.source), str(c.target), c.check_units) for c in scenario.connections] == [
        ("src.y", "g.u", True), ("src.y6[1]", "g.u6[1]", True)]


def test_without_a_step_size_the_fmus_shared_default_is_taken(tmp_path, test_fmus):
    # no OSP step in the SSD: the FMUs' DefaultExperiment stepSize if they all agree (the test
    # FMUs: 0.5 ms); if they differ, none: the scenario is refused for the missing step
    text = ssd_text()
    start = text.index("    <ssd:Annotations>")
    end = text.index("</ssd:Annotations>") + len("</ssd:Annotations>\n")
    text = text[:start] + text[end:]
    assert load_ssp_scenario(make_folder(tmp_path / "same", test_fmus, text)).simulation.step_size \
        == 0.0005
    differ = make_folder(tmp_path / "differ", test_fmus, text)
    edit_model_description(differ.parent / "resources" / "CosimGain.fmu",
                      lambda md: md.replace('stepSize="0.0005"', 'stepSize="0.001"'))
    with pytest.raises(ScenarioError, match="simulation.step_size"):
        load_ssp_scenario(differ)


def test_overrides_apply_to_an_ssp_as_to_a_toml_file(tmp_path, test_fmus):
    ssd = make_folder(tmp_path / "sys", test_fmus, ssd_text())
    scenario = load_ssp_scenario(ssd, overrides=["g.k=4", "simulation.stop_time=0.002"])
    assert dict(scenario.component("g").parameters) == {"k": 4}
    assert scenario.simulation.stop_time == 0.002


BAD = [
    ("missing-fmu", dict(gain_source="resources/Missing.fmu"),
     r"Component 'g': source 'resources/Missing.fmu': no FMU there"),
    ("other-scheme", dict(gain_source="zip:resources/CosimGain.fmu"),
     r"Component 'g': source 'zip:resources/CosimGain.fmu': only relative paths and file: "
     "URIs are supported"),
    ("other-host", dict(gain_source="file://elsewhere/resources/CosimGain.fmu"),
     r"Component 'g': source 'file://elsewhere/resources/CosimGain.fmu': only relative "
     "paths and file: URIs are supported"),
    ("unknown-connector", dict(end="nope"),
     r"Connection 1 \(src.y -> g.nope\): unknown connector 'nope': Component 'g' declares "
     "no such connector"),
    ("kinds-output-to-output", dict(end="y"),
     r"Connection 1 \(src.y -> g.y\): incompatible kinds: 'g.y' is an output, the end of a "
     "connection must be an input"),
    ("units-incompatible", dict(start="speed"),
     r"Connection 1 \(src.speed -> g.u\): incompatible units: 'src.speed' is in m/s, 'g.u' "
     "in m"),
    ("unit-needs-conversion", dict(u_unit='unit="mm"'),
     r"Component 'g': Connector 'u': in 'mm', but the FMU's 'u' is in 'm': ehst does not "
     "convert units"),
    ("undeclared-unit", dict(u_unit='unit="furlong"'),
     r"Connector 'u': unit 'furlong' is not defined in the SSD's Units"),
    ("transformation", dict(connection_body='<ssc:LinearTransformation factor="2"/>'),
     r"Connection 1 \(src.y -> g.u\): LinearTransformation is not supported"),
    ("nested-system", dict(extra_elements='<ssd:System name="inner"/>'),
     r"System 'inner': nested System elements are not supported"),
]


@pytest.mark.parametrize(("changes", "message"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_systems_are_refused_naming_the_element(tmp_path, test_fmus, changes, message):
    ssd = make_folder(tmp_path / "sys", test_fmus, ssd_text(**changes))
    with pytest.raises(ScenarioError, match=message) as raised:
        load_ssp_scenario(ssd)
    assert all(p.source == str(ssd) for p in raised.value.problems)


def test_connector_the_fmu_lacks_is_named(tmp_path, test_fmus):
    text = ssd_text().replace('<ssd:Connector name="speed" kind="output"><ssc:Real/>',
                              '<ssd:Connector name="speeed" kind="output"><ssc:Real/>')
    ssd = make_folder(tmp_path / "sys", test_fmus, text)
    with pytest.raises(ScenarioError, match=r"Component 'src': Connector 'speeed': "
                       r"CosimCounter has no variable 'speeed'"):
        load_ssp_scenario(ssd)


def test_declared_kind_must_match_the_fmu(tmp_path, test_fmus):
    text = ssd_text().replace('<ssd:Connector name="u" kind="input">',
                              '<ssd:Connector name="u" kind="parameter">')
    ssd = make_folder(tmp_path / "sys", test_fmus, text)
    with pytest.raises(ScenarioError, match=r"Connector 'u': declared kind 'parameter', but "
                       r"the FMU's 'u' is an input"):
        load_ssp_scenario(ssd)


def test_declared_type_must_match_the_fmu(tmp_path, test_fmus):
    text = ssd_text().replace('<ssd:Connector name="u" kind="input"><ssc:Real />',
                              '<ssd:Connector name="u" kind="input"><ssc:Integer />')
    assert "<ssc:Integer />" in text
    ssd = make_folder(tmp_path / "sys", test_fmus, text)
    with pytest.raises(ScenarioError, match=r"Component 'g': Connector 'u': declared Integer, "
                       r"but the FMU's 'u' is Real"):
        load_ssp_scenario(ssd)


def test_a_connection_to_an_unknown_component_names_the_known_ones(tmp_path, test_fmus):
    text = ssd_text().replace('endElement="g"', 'endElement="h"')
    ssd = make_folder(tmp_path / "sys", test_fmus, text)
    with pytest.raises(ScenarioError, match=r"Connection 1 \(src.y -> h.u\): no component 'h' "
                       r"\(components: src, g\)"):
        load_ssp_scenario(ssd)


def _gain_value_in(tmp_path, test_fmus, unit):
    ssd = make_folder(tmp_path / unit, test_fmus, ssd_text())
    (ssd.parent / "gain.ssv").write_text(
        (ssd.parent / "gain.ssv").read_text(encoding="utf-8").replace(
            '<ssv:Real value="10"/>', f'<ssv:Real value="10" unit="{unit}"/>'), encoding="utf-8")
    return ssd


def test_a_parameter_value_in_another_unit_is_refused(tmp_path, test_fmus):
    # the gain's k is in "1": a value given in "1" is taken, one in mm would need a conversion
    same = load_ssp_scenario(_gain_value_in(tmp_path, test_fmus, "1"))
    assert dict(same.component("g").parameters) == {"k": 10.0}
    with pytest.raises(ScenarioError, match=r"Component 'g': Parameter 'k': a value in 'mm' "
                       "needs a unit conversion"):
        load_ssp_scenario(_gain_value_in(tmp_path, test_fmus, "mm"))


def test_a_vector_element_into_a_scalar_is_one_connection(tmp_path, test_fmus):
    text = ssd_text(start="y6[1]").replace(
        '<ssd:Connector name="speed" kind="output"><ssc:Real/></ssd:Connector>',
        '<ssd:Connector name="speed" kind="output"><ssc:Real/></ssd:Connector>\n'
        '          <ssd:Connector name="y6[1]" kind="output"><ssc:Real/></ssd:Connector>')
    scenario = load_ssp_scenario(make_folder(tmp_path / "sys", test_fmus, text))
    assert [(str(c.source), str(c.target)) for c in scenario.connections] == [
        ("src.y6[1]", "g.u")]


def test_only_an_archive_refuses_a_source_outside_it(tmp_path, test_fmus):
    # a folder may take its FMUs from anywhere; an .ssp runs only the FMUs it holds
    outside = tmp_path / "elsewhere" / "CosimGain.fmu"
    outside.parent.mkdir()
    outside.write_bytes(test_fmus["CosimGain"].read_bytes())
    folder = tmp_path / "sys"
    ssd = make_folder(folder, test_fmus, ssd_text(gain_source="../elsewhere/CosimGain.fmu"))
    assert load_ssp_scenario(ssd).component("g").path == outside.resolve()
    archive = zip_folder(folder, tmp_path / "sys.ssp")  # extracted beside the elsewhere folder
    with pytest.raises(ScenarioError, match=r"Component 'g': source '../elsewhere/CosimGain"
                       r".fmu': outside the archive: refused"):
        load_ssp_scenario(archive, extract_dir=tmp_path / "x")


def test_only_an_archive_refuses_a_parameter_file_outside_it(tmp_path, test_fmus):
    folder = tmp_path / "sys"
    ssd = make_folder(folder, test_fmus, ssd_text().replace(
        '<ssd:ParameterBinding source="gain.ssv"/>',
        '<ssd:ParameterBinding source="../gain.ssv"/>'))
    (folder / "gain.ssv").replace(tmp_path / "gain.ssv")
    assert dict(load_ssp_scenario(ssd).component("g").parameters) == {"k": 10.0}
    archive = zip_folder(folder, tmp_path / "sys.ssp")  # extracted beside that gain.ssv
    with pytest.raises(ScenarioError, match=r"source '../gain.ssv': outside the archive: "
                       "refused"):
        load_ssp_scenario(archive, extract_dir=tmp_path / "x")


def test_not_a_zip_and_no_system_structure(tmp_path):
    fake = tmp_path / "fake.ssp"
    fake.write_text("not a zip", encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"fake.ssp: \(file\): not an SSP archive"):
        load_ssp_scenario(fake, extract_dir=tmp_path / "x")
    empty = tmp_path / "empty.ssp"
    with zipfile.ZipFile(empty, "w") as z:
        z.writestr("readme.txt", "nothing")
    with pytest.raises(ScenarioError, match=r"SystemStructure.ssd: missing"):
        load_ssp_scenario(empty, extract_dir=tmp_path / "y")


@pytest.mark.subprocess
def test_cli_refuses_a_bad_system_in_lines_naming_it(tmp_path, test_fmus):
    folder = tmp_path / "sys"
    make_folder(folder, test_fmus, ssd_text(end="nope", gain_source="resources/CosimGain.fmu"))
    archive = zip_folder(folder, tmp_path / "bad.ssp")
    done = subprocess.run([sys.executable, "-m", "ehst.cli", "run", str(archive),
                           "--out", str(tmp_path / "out")], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert lines == [f"ehst: error: {archive}: Connection 1 (src.y -> g.nope): unknown "
                     "connector 'nope': Component 'g' declares no such connector"]
    assert not (tmp_path / "out").exists()
