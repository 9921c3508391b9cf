"""The native loader the build puts in front of pythonfmu's Linux library (ehst.fmi.native).

What it does in a host without Python is tested there (tests/interop/test_interop_native_hosts.py);
here: how the build packs it, what the probe reports, the fallback without a compiler.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import sysconfig
import zipfile

import fmpy
import pytest

from ehst.fmi import build, native
from ehst.fmi.exit_patch import SYMBOL, is_patched

LINUX = "binaries/linux64/"


def linux_members(fmu) -> dict[str, bytes]:
    with zipfile.ZipFile(fmu) as archive:
        return {n[len(LINUX):]: archive.read(n) for n in archive.namelist()
                if n.startswith(LINUX) and n.endswith(".so")}


def dynamic_symbols(library: bytes, tmp_path) -> set[str]:
    path = tmp_path / "library.so"
    path.write_bytes(library)
    done = subprocess.run(["nm", "-D", "--defined-only", str(path)], capture_output=True,
                          text=True, check=True)
    return {line.split()[-1] for line in done.stdout.splitlines()}


def test_each_fmu_has_the_loader_in_front_of_the_repaired_pythonfmu_library(built_fmus,
                                                                           tmp_path):
    if not build.has_native_loader():
        pytest.skip("no C compiler here: the build keeps pythonfmu's library alone")
    if shutil.which("nm") is None:
        pytest.skip("no nm (binutils) to read the libraries' symbols")
    for model, fmu in built_fmus.items():
        members = linux_members(fmu)
        assert set(members) == {f"{model}.so", f"{model}{native.INNER_SUFFIX}"}, model
        loader, inner = members[f"{model}.so"], members[f"{model}{native.INNER_SUFFIX}"]
        assert SYMBOL not in loader and is_patched(inner)
        exported = dynamic_symbols(loader, tmp_path)
        # the loader exports exactly the FMI functions pythonfmu's library does
        assert exported == {s for s in dynamic_symbols(inner, tmp_path)
                            if s.startswith("fmi2")}, model


def test_without_a_compiler_the_fmu_keeps_pythonfmus_library_alone(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    build._native_loader.cache_clear()
    try:
        assert not build.has_native_loader()
        fmu = build.build_fmu(build.fmu_scripts()["Reference"], tmp_path)
    finally:
        build._native_loader.cache_clear()
    members = linux_members(fmu)
    assert list(members) == ["Reference.so"] and is_patched(members["Reference.so"])
    result = fmpy.simulate_fmu(str(fmu), stop_time=0.01, output=["pose_ref[1]"])
    assert len(result) == 21  # it still runs in a Python host


def test_the_compiler_is_part_of_the_source_hash(monkeypatch, tmp_path):
    script = build.fmu_scripts()["Reference"]
    with_cc = build.source_hash(script)
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    # a cached FMU built with the loader is not taken for one built without (and back)
    assert build.source_hash(script) != with_cc


def probe(required) -> dict[str, str]:
    done = subprocess.run([sys.executable, "-c", native.probe_script(required)],
                          capture_output=True, text=True, check=True)
    return dict(line.split("=", 1) for line in done.stdout.splitlines())


def test_the_probe_names_this_interpreter_its_libpython_and_what_it_lacks():
    facts = probe(["numpy", "no_such_package_here", "json"])
    assert facts["executable"] == sys.executable
    assert facts["missing"] == "no_such_package_here"
    if sysconfig.get_config_var("Py_ENABLE_SHARED"):
        assert facts["libpython"].endswith(sysconfig.get_config_var("INSTSONAME"))
    else:
        assert facts["libpython"] == ""  # a static build: the loader says so


@pytest.mark.parametrize(("text", "literal"), [
    ("plain /usr/bin/python3", '"plain /usr/bin/python3"'),
    ('a "quoted" \\ path', r'"a \"quoted\" \\ path"'),
    ("line\nnext", r'"line\012next"'),
    ("é", r'"\303\251"'),
], ids=["plain", "quote-backslash", "newline", "utf8"])
def test_c_string_escapes_what_a_c_literal_cannot_hold(text, literal):
    assert native.c_string(text) == literal
