"""The native loader in front of pythonfmu's Linux library: FMUs that load in any FMI host.

pythonfmu 0.7's ``binaries/linux64/<model>.so`` uses the Python C API without linking a
libpython: it loads only into a process that already holds a Python. The build therefore puts
pythonfmu's library at ``<model>_pythonfmu.so`` and, in its place, a small loader compiled
from ``native_loader.c`` with the system C compiler. In a Python process the loader only
forwards; elsewhere it starts the interpreter that built the FMU (or the one
``$EHST_FMU_PYTHON`` names) before pythonfmu's library is loaded. docs/external-tools.md says
what a host needs.

Where no C compiler (``$CC``, else ``cc``) or no FMI headers can be found, the FMU keeps
pythonfmu's library alone, as before: it then runs in Python hosts only.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from ..errors import EhstError

LOADER_SOURCE = Path(__file__).with_name("native_loader.c")
#: the name of pythonfmu's library beside the loader: ``<model>`` + this
INNER_SUFFIX = "_pythonfmu.so"

#: run by the interpreter (``python -c PROBE``) before it is embedded: its shared libpython,
#: its executable, and which of the FMU's packages it lacks ({required}: a Python list)
PROBE_TEMPLATE = """\
import importlib.util, os, sys, sysconfig
v = sysconfig.get_config_var
names = [n for n in (v("INSTSONAME"), v("LDLIBRARY")) if n and ".so" in n]
dirs = [d for d in (v("LIBDIR"), os.path.join(v("LIBDIR") or "", v("MULTIARCH") or ""),
                    v("LIBPL"), os.path.join(sys.base_prefix, "lib")) if d]
found = [os.path.join(d, n) for n in names for d in dirs if os.path.isfile(os.path.join(d, n))]
missing = [m for m in {required} if importlib.util.find_spec(m) is None]
print("libpython=" + (found[0] if found else ""))
print("executable=" + sys.executable)
print("missing=" + ", ".join(missing))
"""


class NativeLoaderError(RuntimeError, EhstError):
    """The C compiler refused the loader (the message holds what it printed)."""


def probe_script(required: list[str]) -> str:
    """The probe's Python source, for the packages ``required``."""
    return PROBE_TEMPLATE.format(required=repr(list(required)))


def c_string(text: str) -> str:
    """``text`` as a C string literal (every byte outside printable ASCII escaped)."""
    out = []
    for byte in text.encode("utf-8"):
        char = chr(byte)
        if char in '"\\':
            out.append("\\" + char)
        elif 32 <= byte < 127:
            out.append(char)
        else:
            out.append(f"\\{byte:03o}")
    return '"' + "".join(out) + '"'


def fmi_headers() -> Path | None:
    """The folder of the FMI 2 C headers fmpy ships, or None."""
    try:
        import fmpy
    except ImportError:
        return None
    folder = Path(fmpy.__file__).parent / "c-code"
    return folder if (folder / "fmi2Functions.h").is_file() else None


def compiler() -> str | None:
    """The C compiler: ``$CC``, else ``cc``, if it can be found."""
    return shutil.which(os.environ.get("CC") or "cc")


def config_header(executable: str, required: list[str]) -> str:
    """ehst_loader_config.h: the building interpreter, the probe, the inner library's name."""
    names = ", ".join(required[:-1]) + (" and " if len(required) > 1 else "") + required[-1]
    return "\n".join([
        "/* written by ehst.fmi.native for one FMU build */",
        f"#define EHST_EXECUTABLE {c_string(executable)}",
        f"#define EHST_PROBE {c_string(probe_script(required))}",
        f"#define EHST_REQUIRED {c_string(names)}",
        f"#define EHST_INNER_SUFFIX {c_string(INNER_SUFFIX)}",
        "",
    ])


def loader_identity(required: list[str]) -> bytes:
    """What the compiled loader depends on, for the build's source hash."""
    return (LOADER_SOURCE.read_bytes() + b"\0" + config_header(sys.executable, required).encode()
            + b"\0" + str(compiler()).encode())


def compile_loader(required: list[str]) -> bytes | None:
    """The loader library for this interpreter, or None where no compiler or headers exist.

    Compiled without debug information, symbols or paths of the temporary folder, so that the
    same source, interpreter and compiler give the same bytes.
    """
    cc, headers = compiler(), fmi_headers()
    if cc is None or headers is None:
        return None
    with tempfile.TemporaryDirectory(prefix="ehst_loader_") as tmp:
        Path(tmp, "ehst_loader_config.h").write_text(config_header(sys.executable, required))
        shutil.copyfile(LOADER_SOURCE, Path(tmp, LOADER_SOURCE.name))
        command = [cc, "-shared", "-fPIC", "-O2", "-s", "-fvisibility=hidden",
                   "-Wall", "-I.", f"-I{headers}", LOADER_SOURCE.name,
                   "-o", "loader.so", "-ldl", "-lpthread"]
        done = subprocess.run(command, cwd=tmp, capture_output=True, text=True)
        if done.returncode != 0:
            raise NativeLoaderError(f"compiling the native loader failed ({' '.join(command)}):"
                                    f" {done.stderr.strip()[:2000]}")
        return Path(tmp, "loader.so").read_bytes()
