"""Zip archives from untrusted sources (FMUs, SSP): crafted archives built here are refused
before anything is extracted or loaded, each with one line naming the file."""

from __future__ import annotations

import stat
import struct
import zipfile

import pytest

from ehst.archive import ArchiveError, check_archive, read_member, safe_extract
from ehst.cosim.interface import FmuInterface, FmuLoadError
from ehst.scenario.errors import ScenarioError
from ehst.ssp import load_ssp_scenario

SSD = "SystemStructure.ssd"


def make_zip(path, members):
    """Write ``members`` (name -> bytes, or ZipInfo -> bytes) into the zip ``path``."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return path


def symlink_info(name: str) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name)
    info.external_attr = (stat.S_IFLNK | 0o777) << 16  # what `zip --symlinks` writes
    return info


UNSAFE = {
    "parent": ("../escaped.txt", "leaves the archive's folder"),
    "deep-parent": ("resources/../../escaped.txt", "leaves the archive's folder"),
    "absolute": ("/srv/escaped.txt", "an absolute name"),
    "backslash": ("..\\escaped.txt", "NUL, backslash or colon"),
    "drive": ("C:escaped.txt", "NUL, backslash or colon"),
}


@pytest.mark.parametrize("name,message", UNSAFE.values(), ids=UNSAFE.keys())
def test_unsafe_member_names_are_refused_and_nothing_is_written(tmp_path, name, message):
    archive = make_zip(tmp_path / "evil.zip", {"ok.txt": b"fine", name: b"bad"})
    target = tmp_path / "deep" / "target"
    with pytest.raises(ArchiveError, match=message) as caught:
        safe_extract(archive, target)
    assert str(caught.value).startswith(f"'{archive}': member ")
    assert "\n" not in str(caught.value)
    assert not target.exists()  # refused before the first member is written
    assert not list(tmp_path.rglob("escaped.txt"))


def test_a_symlink_member_is_refused(tmp_path):
    archive = make_zip(tmp_path / "link.zip", {symlink_info("binaries/lib.so"): b"/etc/passwd"})
    with pytest.raises(ArchiveError, match=r"'binaries/lib.so': a symbolic link: refused"):
        check_archive(archive)


def test_a_duplicated_member_is_refused(tmp_path):
    path = tmp_path / "dup.zip"
    with zipfile.ZipFile(path, "w") as archive, pytest.warns(UserWarning, match="Duplicate"):
        archive.writestr("modelDescription.xml", b"<a/>")
        archive.writestr("modelDescription.xml", b"<b/>")
    with pytest.raises(ArchiveError, match="a second member of the same name"):
        check_archive(path)


def test_member_count_and_total_size_are_bounded(tmp_path, monkeypatch):
    many = make_zip(tmp_path / "many.zip", {f"f{i}.txt": b"x" for i in range(6)})
    monkeypatch.setenv("EHST_MAX_ARCHIVE_MEMBERS", "5")
    with pytest.raises(ArchiveError, match=r"it has 6 archive members: more than the limit of "
                       r"5 \(set EHST_MAX_ARCHIVE_MEMBERS to allow more\)"):
        check_archive(many)
    # a zip bomb in small: 4 MiB of zeros deflate to a few kB
    bomb = make_zip(tmp_path / "bomb.zip", {"zeros.bin": bytes(4 << 20)})
    assert bomb.stat().st_size < 64 << 10
    monkeypatch.setenv("EHST_MAX_ARCHIVE_BYTES", str(1 << 20))
    with pytest.raises(ArchiveError, match=r"its members hold 4194304 uncompressed bytes: more "
                       r"than the limit of 1048576 \(set EHST_MAX_ARCHIVE_BYTES"):
        safe_extract(bomb, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_a_bad_limit_variable_is_one_clear_line(tmp_path, monkeypatch):
    monkeypatch.setenv("EHST_MAX_ARCHIVE_MEMBERS", "lots")
    with pytest.raises(ArchiveError, match=r"environment variable EHST_MAX_ARCHIVE_MEMBERS="
                       r"'lots': expected a positive integer"):
        check_archive(make_zip(tmp_path / "a.zip", {"a": b"a"}))


def lie_about_size(path, name: bytes, declared: int) -> None:
    """Patch the local and central headers of member ``name`` to declare ``declared`` bytes."""
    data = bytearray(path.read_bytes())
    local = data.index(b"PK\x03\x04")
    while data[local + 30:local + 30 + len(name)] != name:
        local = data.index(b"PK\x03\x04", local + 4)
    struct.pack_into("<I", data, local + 22, declared)
    central = data.index(b"PK\x01\x02")
    struct.pack_into("<I", data, central + 24, declared)
    path.write_bytes(bytes(data))


def test_a_member_that_inflates_past_its_declared_size_is_stopped(tmp_path):
    archive = make_zip(tmp_path / "liar.zip", {"big.bin": bytes(1 << 20)})
    lie_about_size(archive, b"big.bin", 100)
    assert check_archive(archive)[0].file_size == 100  # the declared size passes the checks
    with pytest.raises(ArchiveError, match=r"not a readable zip archive \(corrupt or "
                       r"truncated\)|inflates past"):
        safe_extract(archive, tmp_path / "out")
    written = tmp_path / "out" / "big.bin"
    assert not written.exists() or written.stat().st_size <= 100


def test_truncated_and_corrupt_archives_are_one_line(tmp_path):
    good = make_zip(tmp_path / "good.zip", {"a.txt": b"hello" * 1000, "b.txt": b"world"})
    truncated = tmp_path / "truncated.zip"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    garbage = tmp_path / "garbage.zip"
    garbage.write_bytes(b"PK\x03\x04" + bytes(range(256)) * 4)
    for path in (truncated, garbage):
        with pytest.raises(ArchiveError) as caught:
            safe_extract(path, tmp_path / "out")
        assert str(caught.value).startswith(f"'{path}': not a readable zip archive "
                                            "(corrupt or truncated): ")
        assert "\n" not in str(caught.value)
    flipped = bytearray(good.read_bytes())
    flipped[40] ^= 0xFF  # inside a.txt's deflated data: a CRC or inflate error on extraction
    (tmp_path / "flipped.zip").write_bytes(bytes(flipped))
    with pytest.raises(ArchiveError, match="corrupt or truncated"):
        safe_extract(tmp_path / "flipped.zip", tmp_path / "out2")


def test_a_good_archive_is_extracted_exactly(tmp_path):
    members = {"modelDescription.xml": b"<fmiModelDescription/>",
               "resources/data/table.csv": b"1,2\n3,4\n", "binaries/linux64/x.so": b"\x7fELF"}
    archive = make_zip(tmp_path / "good.zip", members)
    target = safe_extract(archive, tmp_path / "out")
    found = {p.relative_to(target).as_posix(): p.read_bytes()
             for p in target.rglob("*") if p.is_file()}
    assert found == members
    assert read_member(archive, "resources/data/table.csv") == b"1,2\n3,4\n"


def test_fmu_interface_refuses_a_hostile_fmu(tmp_path, test_fmus):
    original = zipfile.ZipFile(test_fmus["CosimGain"])
    members = {i.filename: original.read(i) for i in original.infolist()}
    members["../../evil.py"] = b"import os"
    evil = make_zip(tmp_path / "Evil.fmu", members)
    with pytest.raises(FmuLoadError, match=r"Evil.fmu' is not a readable FMU: member "
                       r"'../../evil.py': a name that "
                       r"leaves the archive's folder \('..'\): refused"):
        FmuInterface.read(evil)


def test_ehst_run_refuses_a_hostile_fmu_in_one_line(tmp_path, test_fmus, scenario_file,
                                                     ehst_cli):
    members = {"modelDescription.xml": zipfile.ZipFile(test_fmus["CosimGain"]).read(
        "modelDescription.xml"), "/etc/evil": b"x"}
    make_zip(tmp_path / "Evil.fmu", members)
    path = scenario_file('[simulation]\nstop_time = 0.01\nstep_size = 0.001\n'
                         '[components.g]\nfmu = "Evil.fmu"\n')
    ran = ehst_cli("run", path, "--out", tmp_path / "out")
    code, err = ran.code, ran.lines
    assert code == 2
    assert err == [f"ehst: error: {path}: components.g.fmu: '{tmp_path / 'Evil.fmu'}' is not a "
                   "readable FMU: member '/etc/evil': an absolute name: refused"]
    assert not (tmp_path / "out").exists()  # refused before anything is written


def test_ssp_import_refuses_hostile_archives_in_one_line(tmp_path, ehst_cli):
    cases = {
        "traversal": {SSD: b"<x/>", "../../escaped.ssd": b"x"},
        "symlink": {SSD: b"<x/>", symlink_info("resources/a.fmu"): b"/usr/lib/x.fmu"},
    }
    for label, members in cases.items():
        archive = make_zip(tmp_path / f"{label}.ssp", members)
        with pytest.raises(ScenarioError) as caught:
            load_ssp_scenario(archive, extract_dir=tmp_path / f"x_{label}")
        assert len(caught.value.problems) == 1
        assert str(caught.value).startswith(f"{archive}: (file): member ")
        assert not (tmp_path / f"x_{label}").exists()
    truncated = tmp_path / "truncated.ssp"
    truncated.write_bytes(make_zip(tmp_path / "t.zip", {SSD: b"<x/>" * 1000}).read_bytes()[:-30])
    ran = ehst_cli("run", truncated, "--out", tmp_path / "out")
    code, err = ran.code, ran.lines
    assert code == 2 and len(err) == 1
    assert err[0].startswith(f"ehst: error: {truncated}: (file): not ")
    assert not list(tmp_path.rglob("escaped.ssd"))


def test_an_ssp_component_outside_the_archive_is_refused(tmp_path, test_fmus):
    ssd = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
  version="1.0" name="s"><ssd:System name="s"><ssd:Elements>
  <ssd:Component name="g" source="{test_fmus['CosimGain'].as_posix()}"/>
</ssd:Elements></ssd:System></ssd:SystemStructureDescription>"""
    archive = make_zip(tmp_path / "outside.ssp", {SSD: ssd.encode()})
    with pytest.raises(ScenarioError, match=r"Component 'g': source '.*CosimGain.fmu': outside "
                       r"the archive: refused"):
        load_ssp_scenario(archive, extract_dir=tmp_path / "x")


def test_an_xml_entity_bomb_is_refused(tmp_path):
    lol = "".join(f'<!ENTITY l{i} "{f"&l{i - 1};" * 10}">' for i in range(1, 10))
    bomb = (f'<?xml version="1.0"?><!DOCTYPE r [<!ENTITY l0 "lol">{lol}]>'
            '<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/'
            'SystemStructureDescription">&l9;</ssd:SystemStructureDescription>')
    archive = make_zip(tmp_path / "bomb.ssp", {SSD: bomb.encode()})
    with pytest.raises(ScenarioError, match=r"SystemStructure.ssd: not a readable XML file"):
        load_ssp_scenario(archive, extract_dir=tmp_path / "x")
