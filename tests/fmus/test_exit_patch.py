"""The build's repair of pythonfmu 0.7's Linux export library (ehst.fmi.exit_patch)."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from importlib.metadata import distribution
from pathlib import Path

import pytest

from ehst.fmi import build
from ehst.fmi.exit_patch import (
    ORIGINAL_ENTRY,
    PATCHED_ENTRY,
    SYMBOL,
    ExitPatchError,
    is_patched,
    patch_exit_reset,
    symbol_file_offset,
    symbol_value,
)


@pytest.fixture(scope="module")
def export_library() -> bytes:
    """pythonfmu's Linux export library as installed (the unrepaired original)."""
    root = Path(str(distribution("pythonfmu").locate_file("pythonfmu")))
    return (root / "resources" / "binaries" / "linux64" / "libpythonfmu-export.so").read_bytes()


def _pythonfmu_member(fmu: Path) -> str:
    """The archive member of pythonfmu's Linux library (behind the native loader, if any)."""
    with zipfile.ZipFile(fmu) as archive:
        names = [n for n in archive.namelist() if n.startswith("binaries/linux64/")
                 and SYMBOL in archive.read(n)]
    assert len(names) == 1, names
    return names[0]


def _linux_library(fmu: Path) -> bytes:
    with zipfile.ZipFile(fmu) as archive:
        return archive.read(_pythonfmu_member(fmu))


def test_the_installed_library_is_unrepaired_and_the_repair_changes_one_byte(export_library):
    assert not is_patched(export_library)
    repaired = patch_exit_reset(export_library)
    assert is_patched(repaired)
    assert len(repaired) == len(export_library)
    changed = [k for k, (a, b) in enumerate(zip(export_library, repaired, strict=True)) if a != b]
    assert len(changed) == 1
    # the byte after endbr64 (push %rbp) became ret
    assert (export_library[changed[0]], repaired[changed[0]]) == (0x55, 0xC3)
    assert patch_exit_reset(repaired) == repaired  # idempotent


def test_the_repaired_function_disassembles_to_an_immediate_return(export_library, tmp_path):
    objdump = shutil.which("objdump")
    if objdump is None:  # binutils is part of every toolchain that builds these FMUs
        pytest.fail("objdump (binutils) is needed to check the repaired code")
    library = tmp_path / "repaired.so"
    library.write_bytes(patch_exit_reset(export_library))
    text = subprocess.run([objdump, "-d", f"--disassemble={SYMBOL.decode()}", str(library)],
                          capture_output=True, text=True, check=True).stdout
    rows = [line.split("\t") for line in text.splitlines()]
    instructions = [row[2].strip() for row in rows if len(row) == 3 and row[0].endswith(":")]
    assert instructions[:2] == ["endbr64", "ret"]


def test_a_library_with_other_code_there_is_refused(export_library):
    offset = symbol_file_offset(export_library, SYMBOL)
    assert export_library[offset:offset + len(ORIGINAL_ENTRY)] == ORIGINAL_ENTRY
    other = export_library[:offset] + b"\x90" * len(ORIGINAL_ENTRY) + \
        export_library[offset + len(ORIGINAL_ENTRY):]
    with pytest.raises(ExitPatchError, match="not the pythonfmu 0.7.0 code"):
        patch_exit_reset(other)
    with pytest.raises(ExitPatchError, match="not a little-endian 64-bit ELF"):
        patch_exit_reset(b"MZ" + bytes(100))


def test_every_built_fmu_carries_the_repaired_library(built_fmus):
    for path in built_fmus.values():
        library = _linux_library(path)
        offset = symbol_file_offset(library, SYMBOL)
        assert library[offset:offset + len(PATCHED_ENTRY)] == PATCHED_ENTRY, path.name
        assert is_patched(library)


def test_a_cached_fmu_without_the_repair_is_built_again(built_fmus, tmp_path, monkeypatch,
                                                        export_library):
    monkeypatch.setenv("EHST_FMU_CACHE", str(tmp_path))
    fresh = build.builtin_fmu("DofMapping")
    # an older cache entry: the same FMU with pythonfmu's library as it writes it
    with zipfile.ZipFile(fresh) as archive:
        entries = {n: archive.read(n) for n in archive.namelist()}
    entries[_pythonfmu_member(fresh)] = export_library
    with zipfile.ZipFile(fresh, "w") as archive:
        for entry, data in entries.items():
            archive.writestr(entry, data)
    assert not is_patched(_linux_library(fresh))
    again = build.builtin_fmu("DofMapping")
    assert again == fresh and is_patched(_linux_library(again))


# A child process instantiates one FMU through fmpy, then does by hand what glibc does at
# exit, in glibc's order: first the static destructor of the library's ``pyState`` (run
# from the exit handlers), then ``finalizePythonInterpreter`` (run by _dl_fini through the
# library destructor). It prints the use count word of the control block, freed by the
# first call, before and after the second: pythonfmu's library decrements it (a write into
# freed memory), the repaired one must not touch it. The probe then leaves with os._exit,
# its library's statics being destroyed by hand.
_PROBE = '''\
import ctypes, os, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

fmu, member = sys.argv[1], sys.argv[4]
finalize_value, pystate_value = int(sys.argv[2]), int(sys.argv[3])
md = read_model_description(fmu)
folder = extract(fmu)
slave = FMU2Slave(guid=md.guid, unzipDirectory=folder, instanceName="probe",
                  modelIdentifier=md.coSimulation.modelIdentifier)
slave.instantiate()
# pythonfmu's library, loaded by the FMU's own binary (itself, or the native loader)
library = ctypes.CDLL(os.path.join(folder, member), mode=os.RTLD_NOLOAD)
finalize = library.finalizePythonInterpreter
base = ctypes.cast(finalize, ctypes.c_void_p).value - finalize_value
pystate = base + pystate_value
block = ctypes.c_void_p.from_address(pystate + 8).value
count = ctypes.c_uint32.from_address(block + 8)
assert count.value == 1, count.value  # one owner: the static pyState
destructor = getattr(library, "_ZNSt10shared_ptrIN9pythonfmu7PyStateEED1Ev")
destructor.argtypes = [ctypes.c_void_p]
destructor(pystate)  # what exit() runs first: frees the block, leaves the pointer
before = count.value
finalize()  # what _dl_fini runs next
after = count.value
print(before, after, flush=True)
os._exit(0)
'''


def _exit_order_probe(fmu: Path, tmp_path: Path) -> tuple[int, int]:
    library = _linux_library(fmu)
    script = tmp_path / "probe.py"
    script.write_text(_PROBE)
    done = subprocess.run(
        [sys.executable, str(script), str(fmu), str(symbol_value(library, SYMBOL)),
         str(symbol_value(library, b"_ZN12_GLOBAL__N_17pyStateE")), _pythonfmu_member(fmu)],
        capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    before, after = map(int, done.stdout.split()[-2:])
    return before, after


@pytest.mark.subprocess
def test_at_exit_the_repaired_library_writes_nothing_into_the_freed_block(built_fmus,
                                                                          tmp_path):
    before, after = _exit_order_probe(built_fmus["DofMapping"], tmp_path)
    assert after == before


@pytest.mark.subprocess
def test_at_exit_pythonfmus_library_decrements_a_count_in_the_freed_block(built_fmus,
                                                                         tmp_path,
                                                                         export_library):
    # the probe's power: the same FMU with the library as pythonfmu writes it
    unrepaired = tmp_path / "DofMapping.fmu"
    with zipfile.ZipFile(built_fmus["DofMapping"]) as source, \
            zipfile.ZipFile(unrepaired, "w") as target:
        for name in source.namelist():
            data = source.read(name)
            target.writestr(name, export_library if name == _pythonfmu_member(
                built_fmus["DofMapping"]) else data)
    before, after = _exit_order_probe(unrepaired, tmp_path)
    assert after == (before - 1) % 2**32
