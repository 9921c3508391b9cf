"""Paths and small helpers shared by the interop tests (a module name unique in tests/)."""

from __future__ import annotations

import shutil
import textwrap
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper_random.toml"


def write_text(folder: Path, name: str, text: str, fmus: dict) -> Path:
    """Write ``text`` (dedented) to ``folder/name``; ``{CosimGain}`` etc. become the built
    test FMUs' paths."""
    body = textwrap.dedent(text)
    for model, path in fmus.items():
        body = body.replace("{" + model + "}", path.as_posix())
    path = Path(folder) / name
    path.write_text(body, encoding="utf-8")
    return path


# ---------------------------------------------------------------- an SSD as another tool writes
# src = CosimCounter with two parameter bindings (scale 2, then 3), g = CosimGain whose k = 10
# comes from gain.ssv, one connection src.START -> g.END, libcosim's fixed-step annotation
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




def edit_model_description(fmu: Path, edit) -> None:
    """Rewrite the modelDescription.xml of the FMU file ``fmu`` with ``edit(text)`` (as a
    third-party FMU might have it)."""
    with zipfile.ZipFile(fmu) as z:
        members = {name: z.read(name) for name in z.namelist()}
    text = edit(members["modelDescription.xml"].decode("utf-8"))
    members["modelDescription.xml"] = text.encode("utf-8")
    with zipfile.ZipFile(fmu, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)


def without_unit_definitions(text: str) -> str:
    """A model description without its UnitDefinitions (units named, not defined)."""
    start, end = text.index("<UnitDefinitions>"), text.index("</UnitDefinitions>")
    return text[:start] + text[end + len("</UnitDefinitions>"):]
