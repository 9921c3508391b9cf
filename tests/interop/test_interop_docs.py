"""Every shell command and Python snippet of docs/external-tools.md, run in order in a
scratch folder holding a copy of scenarios/ (``ehst`` is the interop entry point until
ehst.cli carries the interop subcommands)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from interop_helpers import ROOT

DOC = ROOT / "docs" / "external-tools.md"
BLOCK = re.compile(r"^( *)```(sh|python)\n(.*?)^\1```", re.MULTILINE | re.DOTALL)


def blocks() -> list[tuple[str, str]]:
    """(language, code) of every fenced sh/python block, in order, dedented."""
    found = []
    for indent, language, body in BLOCK.findall(DOC.read_text(encoding="utf-8")):
        lines = [line[len(indent):] for line in body.splitlines()]
        found.append((language, "\n".join(lines) + "\n"))
    return found


def ehst_prelude() -> str:
    from ehst.cli import build_parser

    if "export-ssp" in build_parser().format_help():
        return ""
    return f'ehst() {{ "{sys.executable}" -m ehst.cli "$@"; }}\n'


@pytest.fixture(scope="module")
def doc_runs(tmp_path_factory):
    """Run every block; return [(language, code, CompletedProcess)]."""
    work = tmp_path_factory.mktemp("docs")
    shutil.copytree(ROOT / "scenarios", work / "scenarios")
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}"
               f"{os.environ.get('PATH', '')}")
    prelude = ehst_prelude()
    runs = []
    for language, code in blocks():
        if language == "sh":
            command = ["bash", "-e", "-c", prelude + code]
        else:
            command = [sys.executable, "-c", code]
        done = subprocess.run(command, cwd=work, env=env, capture_output=True, text=True,
                              timeout=600)
        runs.append((language, code, done))
        if done.returncode != 0:
            break
    return work, runs


@pytest.mark.subprocess
@pytest.mark.libcosim
@pytest.mark.slow
def test_every_block_runs(doc_runs):
    _, runs = doc_runs
    assert len(runs) == len(blocks()) >= 8
    for _language, code, done in runs:
        assert done.returncode == 0, f"{code}\n--- stderr:\n{done.stderr[-3000:]}"


def output_of(runs, needle: str) -> subprocess.CompletedProcess:
    return next(done for _, code, done in runs if needle in code)


@pytest.mark.subprocess
@pytest.mark.libcosim
@pytest.mark.slow
def test_what_the_blocks_show(doc_runs):
    work, runs = doc_runs
    shown = output_of(runs, "ehst info").stdout  # ehst info, then ehst validate
    assert shown.startswith("Aismc: ") and "sample_time" in shown
    models = sorted(["Aismc", "Asmc", "DofMapping", "EhstPlant", "Ismc", "PressureStabilizer",
                     "Reference", "Sensor", "Smc", "ThreeState", "VelocityEstimator"])
    verdicts = shown.splitlines()[-len(models):]
    assert [line.split(": ")[0] for line in verdicts] == [f"build/fmus/{m}.fmu" for m in models]
    assert all(line.endswith(": OK") for line in verdicts)
    wrong = output_of(runs, "simulation.step_size=0.001")
    assert "exit code 1" in wrong.stdout
    assert "communication step 0.001 s differs from the controller's sample_time 0.0005 s" \
        in wrong.stderr
    snippet = output_of(runs, "CosimExecution.from_ssp_file").stdout.strip().splitlines()
    assert snippet[-1].startswith("pose X at 0.05 s:") and snippet[-1].endswith(" m")
    assert (work / "out" / "libcosim.csv").stat().st_size > 0
    assert (work / "out" / "paper_ssp" / "results.csv").is_file()
    assert len(list((work / "build" / "cross-check").rglob("*_ref.opt"))) == len(models)


def test_the_ecos_blocks(doc_runs):
    work, runs = doc_runs
    snippet = output_of(runs, "from ecospy import EcosSimulation").stdout.strip().splitlines()
    assert snippet[-1].startswith("pose X at 0.05 s:") and snippet[-1].endswith(" m")
    from ehst.ssp.host_process import read_csv

    columns, rows = read_csv(work / "out" / "ecos.csv")
    assert "plant.pose_true[1]" in columns and rows.shape[0] == 101  # t0 and 100 steps


def test_the_container_blocks(doc_runs):
    work, runs = doc_runs
    shown = output_of(runs, "ehst export-fmu").stdout.splitlines()
    assert shown[0] == "order: reference, plant, mapping, stabilizer, controller, mapping_2"
    assert "one-step delay: mapping.u_act -> plant.i_valve" in shown
    assert shown[-1] == "out/paper.fmu: OK"  # ehst validate
    printed = [line for line in output_of(runs, "fmpy.simulate_fmu").stdout.splitlines()
               if not line.startswith("[")]  # the container's own log lines: '[WARNING] ...'
    assert printed[0].startswith("pose X at 0.05 s:")
    assert printed[-1] == "exposed controller.c1: set"


def test_the_documented_names_are_the_code_s():
    from ehst.ssp.export import PARAMETER_SET

    text = DOC.read_text(encoding="utf-8")
    assert f"`{PARAMETER_SET}`" in text and f'init(parameter_set="{PARAMETER_SET}")' in text
    section = text[text.index("## Which loop delay each host adds"):]
    table = section[section.index("| host"):section.index("\n\n", section.index("| host"))]
    hosts = [line.split("|")[1].strip() for line in table.splitlines()
             if line.startswith("| ") and not line.startswith("| host") and "---" not in line]
    assert len(hosts) == 13
    for name in ("ehst (default)", "libcosim", "Ecos", "sequential", "--parallel",
                 "OMSimulator", "Simulink", "Dymola", "Ecos's CLI", "ehst's C host",
                 "libcosim's C library", "FMU Compliance Checker"):
        assert any(name in host for host in hosts), name
