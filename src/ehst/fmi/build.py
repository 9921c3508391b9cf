"""Build the FMUs of ``fmus/`` with pythonfmu, self-contained and reproducible.

Each FMU carries, in its ``resources/``:

* its slave script, renamed ``<stem>_<hash>.py`` so that module names stay unique across all
  FMUs (and across ehst versions) loaded in one process;
* the parts of ehst it needs (``errors``, ``physics``, ``control``, and of ``fmi`` the slave
  modules ``slave``, ``ports``, ``description``, ``feedthrough``, ``units``,
  ``controller_slave``) vendored
  as the package ``ehst_<hash>_<script>`` (one per FMU); the script's ``from ehst.`` imports
  are rewritten to it;
* ``requirements.txt`` (numpy, scipy, numba) for ``pythonfmu deploy``;
* the bytecode of every Python file for the building interpreter, as unchecked hash-based
  ``__pycache__/*.pyc`` files (PEP 552): an FMU is extracted into a fresh folder for every
  run, and without them each run compiled every imported source again (0.1-0.3 s of a run;
  another Python version ignores them and compiles as before).

The Linux shared library pythonfmu writes is repaired (:mod:`ehst.fmi.exit_patch`): as
written, it corrupts the host's heap at process exit. Where a C compiler exists, it moves to
``<model>_pythonfmu.so`` behind the native loader of :mod:`ehst.fmi.native`, so that the FMU
also runs in hosts that hold no Python.

``<hash>`` is derived from the sources, and the GUID from the whole FMU content, so rebuilding
the same source gives the same GUID. The archive itself is written with fixed timestamps.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import py_compile
import re
import shutil
import sys
import tempfile
import uuid
import zipfile
from functools import lru_cache
from pathlib import Path

from ..errors import EhstError
from ..files import write_reproducible_zip
from ..shipped import MissingShippedFiles, reinstall_hint, shipped_folder
from . import native
from .exit_patch import SYMBOL, ExitPatchError, is_patched, patch_exit_reset

SOURCE_ROOT = Path(__file__).resolve().parents[1]  # src/ehst
VENDORED = ("errors.py", "physics", "control", "fmi/__init__.py", "fmi/slave.py", "fmi/ports.py",
            "fmi/description.py", "fmi/feedthrough.py", "fmi/units.py",
            "fmi/controller_slave.py")
REQUIREMENTS = "numpy\nscipy\nnumba\n"
REQUIRED_PACKAGES = REQUIREMENTS.split()
GUID_NAMESPACE = uuid.UUID("6f1c1d2e-5b0a-4c39-9a53-0e55b1a1e457")
_IMPORT = re.compile(r"^(\s*from\s+)ehst(\.)", re.MULTILINE)
_CLASS = re.compile(r"^class\s+(\w+)\s*\(\s*\w*Slave\s*\)", re.MULTILINE)


class BuildError(ValueError, EhstError):
    """An FMU that cannot be built (unknown name, missing script, broken slave)."""


def _vendored_files() -> list[tuple[str, Path]]:
    """(relative path, file) of every vendored source file, sorted."""
    files = []
    for entry in VENDORED:
        path = SOURCE_ROOT / entry
        if path.is_dir():
            files += [(p.relative_to(SOURCE_ROOT).as_posix(), p) for p in path.rglob("*.py")]
        elif path.exists():
            files.append((entry, path))
    return sorted(files)


def source_hash(script: Path | None = None) -> str:
    """Short sha256 of the vendored sources (and ``script``, if given), of this module and of
    the library repair (how an FMU is packaged is part of what it is)."""
    packaging = (Path(__file__), Path(__file__).with_name("exit_patch.py"),
                 Path(native.__file__))
    digest = hashlib.sha256(b"".join(path.read_bytes() + b"\0" for path in packaging))
    digest.update(native.loader_identity(REQUIRED_PACKAGES))
    extra = [(script.name, script)] if script is not None else []
    for rel, path in _vendored_files() + extra:
        digest.update(rel.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:12]


def fmu_scripts() -> dict[str, Path]:
    """Model name (the EhstSlave subclass in the script) -> script path, for the ``*.py`` of
    ``fmus/`` (:func:`ehst.shipped.shipped_folder`: the installed package's copy or the
    clone's); never empty: MissingShippedFiles saying where it looked and what to do."""
    folder = shipped_folder("fmus", "FMU scripts")
    scripts = {}
    for path in sorted(folder.glob("*.py")):
        match = _CLASS.search(path.read_text())
        if match:
            scripts[match.group(1)] = path
    if not scripts:
        raise MissingShippedFiles(f"no FMU scripts (a *.py with an EhstSlave subclass) in "
                                  f"'{folder}': {reinstall_hint()}")
    return scripts


def _stage(script: Path, stage: Path) -> tuple[Path, Path, Path]:
    """Write the renamed script, the vendored package and requirements.txt into ``stage``."""
    # one package name per FMU: an FMU must never import from another FMU's resources,
    # which the host may free and delete while this process keeps running
    package = f"ehst_{source_hash()}_{script.stem}"
    vendor = stage / package
    for rel, path in _vendored_files():
        target = vendor / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, target)
    (vendor / "__init__.py").write_text('"""ehst sources vendored into an FMU."""\n')
    staged_script = stage / f"{script.stem}_{source_hash(script)}.py"
    staged_script.write_text(_IMPORT.sub(rf"\g<1>{package}\g<2>", script.read_text()))
    requirements = stage / "requirements.txt"
    requirements.write_text(REQUIREMENTS)
    return staged_script, vendor, requirements


def pythonfmu_builder():
    """pythonfmu's FmuBuilder, reading the export binaries from the installed pythonfmu.

    Every PythonFMU carries a copy of pythonfmu's Python files (without the binaries) and puts
    its resources folder first on sys.path when it is instantiated. A process that loaded an
    FMU before building one may therefore import that copy, whose ``HERE`` has no binaries:
    the builder then silently wrote FMUs without a shared library (measured). Point it at the
    installed distribution, and refuse to build if that has no binaries either.
    """
    from importlib.metadata import PackageNotFoundError, distribution

    from pythonfmu import builder

    try:
        installed = Path(str(distribution("pythonfmu").locate_file("pythonfmu")))
    except PackageNotFoundError as error:
        raise BuildError("pythonfmu is not installed: pip install pythonfmu") from error
    if not (installed / "resources" / "binaries").is_dir():
        raise BuildError(f"pythonfmu at '{installed}' has no export binaries")
    builder.HERE = installed
    return builder.FmuBuilder


def build_fmu(script: Path, out_dir: Path) -> Path:
    """Build one slave script into ``out_dir/<ModelName>.fmu`` and return its path."""
    FmuBuilder = pythonfmu_builder()

    script, out_dir = Path(script), Path(out_dir)
    if not script.is_file():
        raise BuildError(f"no FMU script at '{script}'")
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="ehst_build_") as tmp:
        stage = Path(tmp) / "stage"
        stage.mkdir()
        staged_script, vendor, requirements = _stage(script, stage)
        try:
            raw = FmuBuilder.build_FMU(
                staged_script,
                dest=Path(tmp),
                project_files=[vendor, requirements],
                needsExecutionTool=False,
                canHandleVariableCommunicationStepSize=False,
                canGetAndSetFMUstate=True,
                canSerializeFMUstate=True,
            )
        except Exception as error:  # pythonfmu raises bare exceptions for broken slaves
            raise BuildError(f"building '{script.name}' failed: {error}") from error
        finally:
            _forget_staged_modules(stage, vendor.name, staged_script.stem)
        final = out_dir / Path(raw).name
        _check_binaries(Path(raw))
        partial = final.with_name(f"{final.name}.{os.getpid()}.part")  # unique per process
        _make_reproducible(Path(raw), partial)
        os.replace(partial, final)
    return final


def _is_linux_library(name: str) -> bool:
    return name.startswith("binaries/linux64/") and name.endswith(".so")


def _check_binaries(fmu: Path, patched: bool = False) -> None:
    """BuildError unless the archive holds the Linux shared library of its model (and, with
    ``patched``, pythonfmu's library has the exit repair of :mod:`ehst.fmi.exit_patch`)."""
    with zipfile.ZipFile(fmu) as archive:
        libraries = [n for n in archive.namelist() if _is_linux_library(n)]
        if not libraries:
            raise BuildError(f"built '{fmu.name}' without binaries/linux64: pythonfmu's "
                             "export library was not found")
        pythonfmu = [data for data in map(archive.read, libraries) if SYMBOL in data]
        if patched and not (pythonfmu and all(map(is_patched, pythonfmu))):
            raise BuildError(f"'{fmu.name}' has pythonfmu's unrepaired Linux library")


@lru_cache(maxsize=1)
def _native_loader() -> bytes | None:
    """The native loader's library for this interpreter (compiled once), or None."""
    try:
        return native.compile_loader(REQUIRED_PACKAGES)
    except native.NativeLoaderError as error:
        raise BuildError(str(error)) from error


def has_native_loader() -> bool:
    """True if this machine's builds put the native loader in front of pythonfmu's library."""
    return _native_loader() is not None


def _linux_libraries(name: str, library: bytes) -> dict[str, bytes]:
    """``{member: bytes}`` for pythonfmu's library ``name``: repaired, behind the loader
    where one can be compiled."""
    try:
        repaired = patch_exit_reset(library)
    except ExitPatchError as error:
        raise BuildError(f"{name}: {error}") from error
    loader = _native_loader()
    if loader is None:
        return {name: repaired}
    return {name: loader, name[:-len(".so")] + native.INNER_SUFFIX: repaired}


def _forget_staged_modules(stage: Path, package: str, module: str) -> None:
    """Drop what pythonfmu imported from the staging folder, which is about to be deleted."""
    for name in list(sys.modules):
        if name == module or name == package or name.startswith(package + "."):
            del sys.modules[name]
    while str(stage) in sys.path:
        sys.path.remove(str(stage))


def _make_reproducible(raw: Path, out: Path) -> None:
    """Rewrite the archive: repaired Linux library, content-derived GUID, no date, sorted
    entries, fixed timestamps."""
    with zipfile.ZipFile(raw) as archive:
        entries = {n: archive.read(n) for n in archive.namelist() if "__pycache__" not in n}
    for name in [n for n in entries if _is_linux_library(n)]:
        try:
            entries.update(_linux_libraries(name, entries.pop(name)))
        except BuildError as error:
            raise BuildError(f"{raw.name}: {error}") from error
    description = entries.pop("modelDescription.xml").decode("utf-8")
    description = re.sub(r'\s+generationDateAndTime="[^"]*"', "", description)
    description = re.sub(r'guid="[^"]*"', 'guid="{GUID}"', description, count=1)
    digest = hashlib.sha256(description.encode())
    for name in sorted(entries):
        digest.update(name.encode() + b"\0" + entries[name])
    guid = "{" + str(uuid.uuid5(GUID_NAMESPACE, digest.hexdigest())) + "}"
    description = description.replace('guid="{GUID}"', f'guid="{guid}"')
    entries["modelDescription.xml"] = description.encode()
    entries.update(_bytecode(entries))  # after the GUID: derived from the sources alone
    write_reproducible_zip(out, [(name, entries[name], zipfile.ZIP_DEFLATED)
                                 for name in sorted(entries)])


def _bytecode(entries: dict[str, bytes]) -> dict[str, bytes]:
    """``{pyc member: bytes}`` of every ``resources/**.py`` member: unchecked hash-based
    pycs, valid wherever the archive is extracted, whatever the files' times."""
    out = {}
    with tempfile.TemporaryDirectory(prefix="ehst_pyc_") as tmp:
        for name, source in entries.items():
            if not (name.startswith("resources/") and name.endswith(".py")):
                continue
            path = Path(tmp, *name.split("/"))
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(source)
            cached = Path(importlib.util.cache_from_source(str(path)))
            py_compile.compile(str(path), cfile=str(cached), doraise=True,
                               invalidation_mode=py_compile.PycInvalidationMode.UNCHECKED_HASH)
            out[cached.relative_to(tmp).as_posix()] = cached.read_bytes()
    return out


def build_all(out_dir: Path) -> list[Path]:
    """Build every FMU of :func:`fmu_scripts` into ``out_dir``; return their paths."""
    return [build_fmu(path, out_dir) for path in fmu_scripts().values()]


def cache_dir() -> Path:
    """Folder of on-demand builds: $EHST_FMU_CACHE, else ~/.cache/ehst/fmus."""
    root = os.environ.get("EHST_FMU_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "ehst" / "fmus"


def builtin_fmu(name: str) -> Path:
    """Path of the built-in FMU ``name`` (case-insensitive), built on demand into cache_dir()."""
    scripts = fmu_scripts()
    by_lower = {k.lower(): k for k in scripts}
    if name.lower() not in by_lower:
        raise BuildError(f"unknown built-in FMU '{name}': expected one of {', '.join(scripts)}")
    model = by_lower[name.lower()]
    script = scripts[model]
    target_dir = cache_dir() / source_hash(script)
    target = target_dir / f"{model}.fmu"
    if target.exists():
        try:
            _check_binaries(target, patched=True)
        except (BuildError, zipfile.BadZipFile):  # a broken or older build: make it again
            target.unlink()
    if not target.exists():
        build_fmu(script, target_dir)
    return target
