"""What ehst ships beside its code, found the same way from a clone and from an installed
package (:mod:`ehst.shipped`), and the shipped scenarios by name
(:mod:`ehst.scenario.shipped`, ``ehst scenarios``, ``ehst run NAME``); ``ehst --version``.
The wheel itself is built and installed in test_wheel_install.py."""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import pytest
from cli_kit import REPO

import ehst
from ehst import shipped
from ehst.cli.version import version_line
from ehst.fmi.build import fmu_scripts, source_hash
from ehst.scenario import load_scenario
from ehst.scenario.shipped import (
    CopyError,
    copy_scenario,
    describe,
    find_shipped,
    scenario_file,
    shipped_root,
    shipped_scenarios,
)
from ehst.shipped import MissingShippedFiles, shipped_folder

ELCENTRO_RECORDS = sorted(p.relative_to(REPO / "scenarios")
                          for p in (REPO / "scenarios/records/elcentro-1940").glob("*.AT2"))


@pytest.fixture
def installed_layout(tmp_path, monkeypatch):
    """``tmp/site/ehst`` as the package: its data folder ``tmp/site/ehst/data`` and the
    source-tree place ``tmp/<name>`` start empty."""
    package = tmp_path / "site" / "ehst"
    package.mkdir(parents=True)
    monkeypatch.setattr(shipped, "PACKAGE_ROOT", package)
    return package


def test_the_clone_finds_its_top_level_folders():
    # the clone's editable install has no ehst/data: the top-level folders are read in place
    assert shipped_folder("fmus", "FMU scripts") == REPO / "fmus"
    assert shipped_root() == REPO / "scenarios"
    assert set(fmu_scripts().values()) == {p for p in (REPO / "fmus").glob("*.py")
                                           if p.name.startswith("ehst_")}


def test_the_package_copy_comes_first(installed_layout):
    (installed_layout / "data" / "fmus").mkdir(parents=True)
    (installed_layout.parents[1] / "fmus").mkdir()
    assert shipped_folder("fmus", "x") == installed_layout / "data" / "fmus"
    shutil.rmtree(installed_layout / "data")
    assert shipped_folder("fmus", "x") == installed_layout.parents[1] / "fmus"


def test_missing_folders_are_one_line_naming_both_places_and_the_fix(installed_layout):
    with pytest.raises(MissingShippedFiles) as caught:
        shipped_folder("fmus", "FMU scripts")
    message = str(caught.value)
    assert "\n" not in message and message.startswith("no FMU scripts: ")
    assert str(installed_layout / "data" / "fmus") in message
    assert str(installed_layout.parents[1] / "fmus") in message
    assert "pip install" in message


def test_a_built_package_tells_its_commit(installed_layout):
    assert shipped.built_from_commit() is None  # a clone: git tells
    (installed_layout / "data").mkdir()
    (installed_layout / "data" / "COMMIT").write_text("\n")  # a build that knew none
    assert shipped.built_from_commit() is None
    (installed_layout / "data" / "COMMIT").write_text("9f6c1f8+dirty\n")
    assert shipped.built_from_commit() == "9f6c1f8+dirty"


def test_a_folder_without_scripts_is_no_empty_list(installed_layout):
    (installed_layout / "data" / "fmus").mkdir(parents=True)
    (installed_layout / "data" / "fmus" / "helper.py").write_text("x = 1\n")
    with pytest.raises(MissingShippedFiles, match="no FMU scripts .* in '.*data/fmus'"):
        fmu_scripts()


@pytest.mark.parametrize("command", [["build", "--out", "{tmp}/fm"], ["validate"],
                                     ["info", "Sensor"],
                                     ["run", str(REPO / "scenarios/paper_random.toml"),
                                      "--out", "{tmp}/run"]])
def test_commands_without_fmu_scripts_say_why_in_one_line(command, installed_layout, tmp_path,
                                                          ehst_cli):
    done = ehst_cli(*[part.format(tmp=tmp_path) for part in command])
    assert done.code == 2
    assert len(done.lines) == 1 and done.lines[0].startswith("ehst: error: no FMU scripts: ")
    assert "expected one of" not in done.err and "pip install" in done.err
    assert not (tmp_path / "fm").exists() and not (tmp_path / "run").exists()


def test_the_source_hash_depends_on_the_script_bytes_not_its_folder(tmp_path):
    script = fmu_scripts()["Reference"]
    copy = tmp_path / "elsewhere" / script.name
    copy.parent.mkdir()
    shutil.copyfile(script, copy)
    assert source_hash(copy) == source_hash(script)  # the cache key of an installed copy
    copy.write_bytes(script.read_bytes() + b"\n")
    assert source_hash(copy) != source_hash(script)


def test_every_scenario_file_is_listed_by_name():
    names = shipped_scenarios()
    on_disk = sorted((REPO / "scenarios").glob("*.toml")) + sorted(
        (REPO / "scenarios").glob("faults/*.toml"))
    assert list(names.values()) == on_disk
    assert names["paper_random"] == REPO / "scenarios/paper_random.toml"
    assert names["faults/stuck_valve"] == REPO / "scenarios/faults/stuck_valve.toml"


def test_a_description_is_the_first_sentence_on_one_line(tmp_path):
    scenario = tmp_path / "s.toml"
    scenario.write_text("# A short test. More\n# words here.\n#\n# Not this.\n[simulation]\n")
    assert describe(scenario) == "A short test."
    scenario.write_text("# " + "word " * 40 + "\n[simulation]\n")
    line = describe(scenario)
    assert line.endswith("...") and len(line) <= 72 and line.startswith("word word")
    assert describe(REPO / "scenarios/sine.toml").startswith("A 5 Hz sine of 1 mm on X, Y")


def test_a_name_means_a_file_first_then_a_shipped_scenario(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert scenario_file("paper_random") == REPO / "scenarios/paper_random.toml"
    assert scenario_file("paper_random.toml") == REPO / "scenarios/paper_random.toml"
    assert scenario_file("faults/stuck_valve") == REPO / "scenarios/faults/stuck_valve.toml"
    Path("paper_random").mkdir()  # a run's output folder (--out paper_random) is no scenario
    assert scenario_file("paper_random") == REPO / "scenarios/paper_random.toml"
    Path("paper_random.toml").write_text("# mine\n")
    assert scenario_file("paper_random.toml") == Path("paper_random.toml")  # the file wins
    assert scenario_file("missing.toml") == Path("missing.toml")  # the loader reports it
    with pytest.raises(argparse.ArgumentTypeError, match="'ehst scenarios' lists them"):
        scenario_file("paper_randm")


def test_an_unknown_name_is_one_line(ehst_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    done = ehst_cli("run", "paper_randm")
    assert done.code == 2 and len(done.lines) == 1
    assert "no shipped scenario" in done.err and "'ehst scenarios'" in done.err


def test_a_shipped_scenario_reads_its_records_where_it_is_shipped():
    reference = load_scenario(find_shipped("elcentro")).component("reference")
    assert Path(reference.parameters["record_x"]) == (
        shipped_root() / "records/elcentro-1940/RSN6_IMPVALL.I_I-ELC180-hor1.AT2")


def test_a_copy_takes_the_records_along_and_still_loads(tmp_path):
    done = copy_scenario("elcentro", tmp_path / "mine")
    written = sorted(path.relative_to(tmp_path / "mine") for path, fresh in done if fresh)
    assert written == sorted([Path("elcentro.toml"), *ELCENTRO_RECORDS])
    for relative in written:
        assert (tmp_path / "mine" / relative).read_bytes() == (
            REPO / "scenarios" / relative).read_bytes()
    reference = load_scenario(tmp_path / "mine" / "elcentro.toml").component("reference")
    assert Path(reference.parameters["record_z"]) == (
        tmp_path / "mine/records/elcentro-1940/RSN6_IMPVALL.I_I-ELC-UP.AT2")
    again = copy_scenario("elcentro", tmp_path / "mine")
    assert [fresh for _, fresh in again] == [False] * len(written)


def test_a_copy_overwrites_nothing(tmp_path):
    edited = tmp_path / "records/elcentro-1940/RSN6_IMPVALL.I_I-ELC-UP.AT2"
    edited.parent.mkdir(parents=True)
    edited.write_text("my own record\n")
    with pytest.raises(CopyError, match="exists and is not the shipped file"):
        copy_scenario("elcentro", tmp_path)
    assert edited.read_text() == "my own record\n"
    assert sorted(p.name for p in tmp_path.rglob("*") if p.is_file()) == [edited.name]
    with pytest.raises(CopyError, match="no shipped scenario 'nope'"):
        copy_scenario("nope", tmp_path)


def test_the_scenarios_command_lists_and_copies(ehst_cli, tmp_path):
    listed = ehst_cli("scenarios")
    assert listed.code == 0
    rows = listed.out.splitlines()
    assert [row.split()[0] for row in rows] == list(shipped_scenarios())
    assert any(row.startswith("faults/stuck_valve ") and "servo valve" in row for row in rows)
    copied = ehst_cli("scenarios", "copy", "faults/stuck_valve", tmp_path)
    assert copied.code == 0 and copied.out.split() == [str(tmp_path / "faults/stuck_valve.toml")]
    refused = ehst_cli("scenarios", "copy", "nope", tmp_path)
    assert refused.code == 2 and len(refused.lines) == 1
    nameless = ehst_cli("scenarios", "copy")
    assert nameless.code == 2 and "(see 'ehst scenarios copy --help')" in nameless.err


def test_version_line(monkeypatch):
    line = version_line()
    assert line.startswith(f"ehst {ehst.__version__} ")
    assert f"from {Path(ehst.__file__).parent} (Python " in line
    monkeypatch.setattr("ehst.provenance.ehst_release",
                        lambda: {"ehst_version": "9.9", "ehst_commit": None})
    assert version_line().startswith("ehst 9.9 from ")
    monkeypatch.setattr("ehst.provenance.ehst_release",
                        lambda: {"ehst_version": "9.9", "ehst_commit": "abc+dirty"})
    assert version_line().startswith("ehst 9.9 (commit abc+dirty) from ")


def test_version_option(ehst_cli):
    done = ehst_cli("--version")
    assert done.code == 0 and done.out.startswith(f"ehst {ehst.__version__}")
