"""``load_system``: an SSD written as another tool would (no ehst annotation) runs here, and
bad systems are refused with a message naming the element."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from ehst.cosim import ScenarioError, resolve_system, simulate
from ehst.ssp import load_system

HEAD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription name="foreign" version="1.0"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">
"""
SRC = """
      <ssd:Component name="src" source="resources/CosimCounter.fmu">
        <ssd:Connectors>
          <ssd:Connector name="y" kind="output"><ssc:Real unit="m"/></ssd:Connector>
          <ssd:Connector name="speed" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding><ssd:ParameterValues>
            <ssv:ParameterSet version="1.0" name="first"><ssv:Parameters>
              <ssv:Parameter name="scale"><ssv:Real value="2"/></ssv:Parameter>
              <ssv:Parameter name="offset_steps"><ssv:Integer value="1"/></ssv:Parameter>
            </ssv:Parameters></ssv:ParameterSet>
          </ssd:ParameterValues></ssd:ParameterBinding>
          <ssd:ParameterBinding><ssd:ParameterValues>
            <ssv:ParameterSet version="1.0" name="second"><ssv:Parameters>
              <ssv:Parameter name="scale"><ssv:Real value="3"/></ssv:Parameter>
            </ssv:Parameters></ssv:ParameterSet>
          </ssd:ParameterValues></ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>"""
GAIN = """
      <ssd:Component name="g" source="GAIN_SOURCE">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real U_UNIT/></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="gain.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>"""
CONNECTION = """
      <ssd:Connection startElement="src" startConnector="START" endElement="g"
                      endConnector="END"/>"""
TAIL = """
  <ssd:Units>
    <ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit>
    <ssc:Unit name="mm"><ssc:BaseUnit m="1" factor="0.001"/></ssc:Unit>
  </ssd:Units>
  <ssd:DefaultExperiment startTime="0" stopTime="0.005">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.001"/></osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""
GAIN_SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet version="1.0" name="gain"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssv:Parameters>
    <ssv:Parameter name="k"><ssv:Real value="10"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"""


def ssd_text(start="y", end="u", u_unit="", gain_source="resources/CosimGain.fmu",
             extra_elements="", connection_body=""):
    connection = CONNECTION.replace("START", start).replace("END", end)
    if connection_body:
        connection = connection.replace("/>", f">{connection_body}</ssd:Connection>")
    gain = GAIN.replace("GAIN_SOURCE", gain_source).replace("U_UNIT", u_unit)
    return (HEAD + '  <ssd:System name="foreign">\n    <ssd:Elements>' + SRC + gain
            + extra_elements + "\n    </ssd:Elements>\n    <ssd:Connections>" + connection
            + "\n    </ssd:Connections>\n  </ssd:System>" + TAIL)


def make_folder(folder: Path, test_fmus, text: str) -> Path:
    """A folder as another tool leaves it: SystemStructure.ssd, gain.ssv, resources/."""
    (folder / "resources").mkdir(parents=True, exist_ok=True)
    for model in ("CosimCounter", "CosimGain"):
        shutil.copyfile(test_fmus[model], folder / "resources" / f"{model}.fmu")
    (folder / "gain.ssv").write_text(GAIN_SSV, encoding="utf-8")
    ssd = folder / "SystemStructure.ssd"
    ssd.write_text(text, encoding="utf-8")
    return ssd


def zip_folder(folder: Path, archive: Path) -> Path:
    with zipfile.ZipFile(archive, "w") as z:
        for path in sorted(folder.rglob("*")):
            if path.is_file():
                z.write(path, path.relative_to(folder).as_posix())
    return archive


def test_a_foreign_ssd_runs_with_bindings_applied_in_order(tmp_path, test_fmus):
    ssd = make_folder(tmp_path / "sys", test_fmus, ssd_text())
    scenario = load_system(ssd)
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
    scenario = load_system(archive, extract_dir=extract)
    assert (extract / "resources" / "CosimGain.fmu").is_file()
    assert scenario.component("g").path == (extract / "resources" / "CosimGain.fmu").resolve()
    assert dict(scenario.component("src").parameters)["scale"] == 3.0


def test_overrides_apply_to_an_ssp_as_to_a_toml_file(tmp_path, test_fmus):
    ssd = make_folder(tmp_path / "sys", test_fmus, ssd_text())
    scenario = load_system(ssd, overrides=["g.k=4", "simulation.stop_time=0.002"])
    assert dict(scenario.component("g").parameters) == {"k": 4}
    assert scenario.simulation.stop_time == 0.002


BAD = [
    ("missing-fmu", dict(gain_source="resources/Missing.fmu"),
     r"Component 'g': source 'resources/Missing.fmu': no FMU there"),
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
        load_system(ssd)
    assert all(p.source == str(ssd) for p in raised.value.problems)


def test_connector_the_fmu_lacks_is_named(tmp_path, test_fmus):
    text = ssd_text().replace('<ssd:Connector name="speed" kind="output"><ssc:Real/>',
                              '<ssd:Connector name="speeed" kind="output"><ssc:Real/>')
    ssd = make_folder(tmp_path / "sys", test_fmus, text)
    with pytest.raises(ScenarioError, match=r"Component 'src': Connector 'speeed': "
                       r"CosimCounter has no variable 'speeed'"):
        load_system(ssd)


def test_declared_kind_must_match_the_fmu(tmp_path, test_fmus):
    text = ssd_text().replace('<ssd:Connector name="u" kind="input">',
                              '<ssd:Connector name="u" kind="parameter">')
    ssd = make_folder(tmp_path / "sys", test_fmus, text)
    with pytest.raises(ScenarioError, match=r"Connector 'u': declared kind 'parameter', but "
                       r"the FMU's 'u' is an input"):
        load_system(ssd)


def test_not_a_zip_and_no_system_structure(tmp_path):
    fake = tmp_path / "fake.ssp"
    fake.write_text("not a zip", encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"fake.ssp: \(file\): not an SSP archive"):
        load_system(fake, extract_dir=tmp_path / "x")
    empty = tmp_path / "empty.ssp"
    with zipfile.ZipFile(empty, "w") as z:
        z.writestr("readme.txt", "nothing")
    with pytest.raises(ScenarioError, match=r"SystemStructure.ssd: missing"):
        load_system(empty, extract_dir=tmp_path / "y")


def test_cli_refuses_a_bad_system_in_lines_naming_it(tmp_path, test_fmus):
    folder = tmp_path / "sys"
    make_folder(folder, test_fmus, ssd_text(end="nope", gain_source="resources/CosimGain.fmu"))
    archive = zip_folder(folder, tmp_path / "bad.ssp")
    done = subprocess.run([sys.executable, "-m", "ehst.interop_cli", "run", str(archive),
                           "--out", str(tmp_path / "out")], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert lines == [f"ehst: error: {archive}: Connection 1 (src.y -> g.nope): unknown "
                     "connector 'nope': Component 'g' declares no such connector"]
    assert not (tmp_path / "out").exists()
