"""``ehst info`` and ``ehst validate``: through the handlers (a tiny argparse parser, as
ehst.cli will wire them) and as a child process for exit codes and one-line errors."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import zipfile

import pytest
from interop_helpers import edit_model_description

from ehst.cli.interop import register
from ehst.fmi.build import builtin_fmu, fmu_scripts
from ehst.fmi.fmu_info import CONTRACTS, ROLES, contract_problems, read_info


def run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="ehst")
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.handler(args)


def child(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ehst.cli", *argv],
                          capture_output=True, text=True, timeout=120)


def test_info_lists_ports_units_defaults_and_descriptions(capsys):
    assert run(["info", str(builtin_fmu("DofMapping"))]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0].startswith("DofMapping: ")
    assert "default experiment: step 0.0005 s, stop 10 s" in out
    row = next(line for line in lines if line.strip().startswith("x_act[1..8]"))
    assert row.split()[:4] == ["x_act[1..8]", "Real", "m", "="]
    pose = next(line for line in lines if line.strip().startswith("pose[1..6]"))
    assert "m m m rad rad rad" in pose and "[feedthrough from: x_act]" in pose
    hinge = next(line for line in lines if line.strip().startswith("hinge_spacing"))
    assert hinge.split()[:5] == ["hinge_spacing", "Real", "m", "=", "0.64"]
    assert "rotation lever arm" in hinge  # the parameter's description


def test_info_json_has_every_port(capsys):
    assert run(["info", "--json", str(builtin_fmu("EhstPlant"))]) == 0
    data = json.loads(capsys.readouterr().out)
    ports = {p["name"]: p for p in data["ports"]}
    assert ports["i_valve"]["causality"] == "input" and ports["i_valve"]["size"] == 8
    assert ports["i_valve"]["units"] == ["A"] * 8
    assert ports["x_act"]["depends_on"] == []  # the plant has no direct feedthrough
    assert ports["pose_true"]["units"] == ["m", "m", "m", "rad", "rad", "rad"]
    assert ports["substeps"]["type"] == "Integer" and ports["substeps"]["start"] == [0]


@pytest.mark.slow
def test_validate_every_builtin_fmu_is_clean(capsys):
    assert run(["validate"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == len(fmu_scripts())
    assert all(line.endswith(": OK") for line in lines)


def test_validate_flags_a_plain_pythonfmu_fmu(plain_fmu, capsys):
    assert run(["validate", str(plain_fmu)]) == 1
    out = capsys.readouterr().out
    assert "problem(s)" in out.splitlines()[0]
    assert "units: input 'u' has no unit" in out
    assert "units: output 'y' has no unit" in out
    assert "does not declare its dependencies" in out or "missing from ModelStructure" in out


def test_validate_role_checks_a_port_contract(capsys):
    plant = builtin_fmu("EhstPlant")
    assert run(["validate", "--role", "controller", str(plant)]) == 1
    out = capsys.readouterr().out
    assert "contract (controller): input 'pose_ref[6]' is missing (none)" in out
    assert "contract (controller): output 'u_dof[6]' is missing (none)" in out


@pytest.mark.parametrize("model", sorted(ROLES), ids=sorted(ROLES))
def test_every_builtin_fmu_keeps_its_contract(model):
    assert contract_problems(read_info(builtin_fmu(model)), ROLES[model]) == []


def test_contract_names_a_wrong_unit(test_fmus):
    # CosimGain's u6 (m m m rad rad rad) stands in for a controller's pose input
    info = read_info(test_fmus["CosimGain"])
    problems = contract_problems(info, "controller")
    assert "contract (controller): input 'pose[6]' is missing (none)" in problems
    assert set(CONTRACTS) == {"plant", "mapping", "reference", "controller", "stabilizer",
                              "sensor", "estimator", "specimen"}


def test_validate_role_specimen_passes_the_builtin_specimen(capsys):
    path = builtin_fmu("Specimen")
    assert run(["validate", "--role", "specimen", str(path)]) == 0
    assert capsys.readouterr().out.splitlines() == [f"{path}: OK"]
    # the contract's units are the ones the built-in declares (read by the same reader)
    ports = {p.name: p for p in read_info(path).ports}
    for causality, expected in CONTRACTS["specimen"].items():
        for name, units in expected.items():
            assert (ports[name].causality, ports[name].units) == (causality, units)


def _unit_of_wrench_4_in_newton(text: str) -> str:
    start = text.index('name="wrench[4]"')
    end = text.index("</ScalarVariable>", start)
    assert text[start:end].count('unit="N.m"') == 1
    return text[:start] + text[start:end].replace('unit="N.m"', 'unit="N"') + text[end:]


@pytest.mark.parametrize("edit, message", [
    (lambda text: text.replace('name="wrench[', 'name="reaction['),
     "contract (specimen): output 'wrench[6]' is missing (none)"),
    (_unit_of_wrench_4_in_newton,
     "contract (specimen): output 'wrench[6]': units N N N N N.m N.m, "
     "expected N N N N.m N.m N.m"),
], ids=["no-wrench", "moment-in-newton"])
def test_validate_role_specimen_names_the_port_a_specimen_gets_wrong(tmp_path, capsys, edit,
                                                                      message):
    path = tmp_path / "OtherSpecimen.fmu"
    path.write_bytes(builtin_fmu("Specimen").read_bytes())
    edit_model_description(path, edit)
    assert run(["validate", "--role", "specimen", str(path)]) == 1
    out = capsys.readouterr().out
    assert f"  {message}" in out.splitlines(), out


@pytest.mark.parametrize("command", ["info", "validate"], ids=["info", "validate"])
@pytest.mark.subprocess
def test_a_non_fmu_file_is_one_line(tmp_path, command):
    text = tmp_path / "notes.txt"
    text.write_text("hello", encoding="utf-8")
    done = child(command, str(text))
    assert done.returncode == 2
    assert done.stderr.splitlines() == [f"ehst: error: '{text}' is not an FMU: not a zip "
                                        "archive"]
    assert done.stdout == ""


@pytest.mark.subprocess
def test_a_zip_without_model_description_is_one_line(tmp_path):
    fake = tmp_path / "fake.fmu"
    with zipfile.ZipFile(fake, "w") as z:
        z.writestr("readme.txt", "no model here")
    done = child("info", str(fake))
    assert (done.returncode, done.stderr.splitlines()) == (2, [
        f"ehst: error: '{fake}' is not an FMU: no modelDescription.xml in the archive"])


@pytest.mark.subprocess
def test_a_missing_file_is_one_line(tmp_path):
    done = child("validate", str(tmp_path / "none.fmu"))
    assert (done.returncode, done.stderr.splitlines()) == (2, [
        f"ehst: error: '{tmp_path / 'none.fmu'}': no such file"])


def test_export_ssp_handler_and_a_bad_scenario(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[simulation]\nstop_time = 1\n", encoding="utf-8")
    assert run(["export-ssp", str(bad), "-o", str(tmp_path / "x.ssp")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith(f"ehst: error: {bad}: ")
    assert not (tmp_path / "x.ssp").exists()


def test_info_takes_a_builtin_name_as_a_scenario_does(capsys):
    # `fmu = "Sensor"` in a scenario names the built-in FMU: so does `ehst info Sensor` (and
    # any case of it, as the scenario's lookup); the answer is the file's own
    assert run(["info", "--json", str(builtin_fmu("Sensor"))]) == 0
    by_file = json.loads(capsys.readouterr().out)
    assert run(["info", "--json", "sensor"]) == 0
    by_name = json.loads(capsys.readouterr().out)
    assert by_name == by_file and by_name["model"] == "Sensor"
    assert {"x_meas", "a_meas"} <= {p["name"] for p in by_name["ports"]}


@pytest.mark.subprocess
def test_an_unknown_builtin_name_is_one_line():
    done = child("info", "Sensr")
    assert done.returncode == 2 and done.stdout == ""
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("ehst: error: unknown built-in FMU 'Sensr'")
    assert "Sensor" in lines[0]  # the names it knows
