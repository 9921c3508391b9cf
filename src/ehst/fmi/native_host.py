"""A native FMI 2 host for ehst's tests and benchmarks: ``native_host.c``, compiled here.

The program holds no Python of its own: an FMU that runs in it runs in Simulink, Dymola,
OMSimulator or the FMU Compliance Checker as far as loading and stepping go. It runs one FMU
after another in one process (``STEP STEPS FMU...``, each FMU as
``LIBRARY,RESOURCE_URI,GUID[,VR...]``) and prints the Real outputs asked for after the last
step; its exit codes are in the C source.
"""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from dataclasses import dataclass
from pathlib import Path

from .native import NativeLoaderError, compiler, fmi_headers

HOST_SOURCE = Path(__file__).with_name("native_host.c")
#: the PATH of a user who starts a tool from a desktop menu
DESKTOP_PATH = "/usr/bin:/bin"


@dataclass(frozen=True)
class NativeFmu:
    """An FMU extracted for the native host: its library, resources URI, GUID, and the value
    references of the Real outputs to print."""

    library: Path
    resource_uri: str
    guid: str
    outputs: tuple[int, ...] = ()

    def argument(self) -> str:
        """The host's argument for this FMU."""
        return ",".join([str(self.library), self.resource_uri, self.guid,
                         *map(str, self.outputs)])


def compile_host(out_dir: Path, link: tuple[str, ...] = ()) -> Path | None:
    """Compile the host into ``out_dir`` (``link``: more linker arguments); its path, or None
    without a C compiler or headers."""
    cc, headers = compiler(), fmi_headers()
    if cc is None or headers is None:
        return None
    out_dir.mkdir(parents=True, exist_ok=True)
    binary = out_dir / "native_host"
    command = [cc, "-O1", "-Wall", "-I", str(headers), str(HOST_SOURCE), "-o", str(binary),
               "-ldl", "-lm", *link]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise NativeLoaderError(f"compiling the native host failed: {done.stderr.strip()}")
    return binary


def extract(fmu: Path, folder: Path, outputs: list[str] | None = None) -> NativeFmu:
    """Unzip ``fmu`` into ``folder`` (replaced) for the host; ``outputs``: the names of the
    Real variables to print (default: every Real output)."""
    from fmpy import read_model_description

    if folder.exists():
        shutil.rmtree(folder)
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    description = read_model_description(str(folder))
    model = description.coSimulation.modelIdentifier
    by_name = {v.name: v for v in description.modelVariables}
    names = outputs if outputs is not None else [
        v.name for v in description.modelVariables if v.causality == "output"
        and v.type == "Real"]
    return NativeFmu(folder / "binaries" / "linux64" / f"{model}.so",
                     (folder / "resources").as_uri(), description.guid,
                     tuple(by_name[name].valueReference for name in names))


def host_command(binary: Path, fmus: list[NativeFmu], step: float, steps: int) -> list[str]:
    """The argv of one host process running ``fmus`` in turn for ``steps`` steps of ``step``."""
    return [str(binary), repr(step), str(steps), *(fmu.argument() for fmu in fmus)]


def printed_outputs(stdout: str) -> list[dict[int, float]]:
    """``[{vr: value}]``, one per FMU, from what the host printed."""
    rows = []
    for line in stdout.splitlines():
        fields = line.split()
        rows.append({int(k): float(v) for k, v in (f.split("=") for f in fields[1:])})
    return rows


def clean_env(home: str, **extra: str) -> dict[str, str]:
    """The environment of a tool started from a desktop menu: PATH, HOME and ``extra`` only
    (no PYTHONPATH, PYTHONHOME, LD_PRELOAD, no virtual environment)."""
    return {"PATH": DESKTOP_PATH, "HOME": home, **extra}
