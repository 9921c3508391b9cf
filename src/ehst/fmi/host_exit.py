"""Processes that load and run ehst FMUs the way a host does, then exit normally.

Each host is a short program run in its own child process with nothing of ehst imported
(the FMUs bring their own code): it loads the FMUs, runs them, and ends through the
interpreter's and the C library's normal teardown. A non-zero exit status (134 for the
SIGABRT of glibc's heap checks, -6 when the signal itself is reported) means the process
did not survive its own exit. :func:`run_host` runs one host N times and counts those.

Hosts (:data:`HOSTS`):

* ``fmpy``: ``fmpy.simulate_fmu`` on EhstPlant, Aismc, Reference and DofMapping, one after
  the other, in one process;
* ``fmpy-raise``: the same, where every ``simulate_fmu`` raises mid-run (an
  ``output_interval`` given as a string, caught by the host), so no FMU is ever freed;
* ``libcosim``: the paper loop of an SSP archive in libcosim (``libcosimpy``);
* ``ecos``: the same archive in Ecos (``ecospy``; its library needs ``libtbb.so.12`` of the
  ``tbb`` wheel, found through ``LD_LIBRARY_PATH=<prefix>/lib``);
* ``native``: the fmpy hosts' FMUs in ehst's C host (:mod:`ehst.fmi.native_host`), a process
  with no Python but the one the FMUs' loader starts, in a desktop's environment.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

#: the four FMUs of the fmpy hosts, in the order they run
FMPY_SEQUENCE = ("EhstPlant", "Aismc", "Reference", "DofMapping")

_FMPY = '''\
import numpy  # first, as a user's script would
import sys

import fmpy

stop_time, bad_interval = float(sys.argv[1]), sys.argv[2] == "raise"
for fmu in sys.argv[3:]:
    try:
        fmpy.simulate_fmu(fmu, stop_time=stop_time,
                          **({"output_interval": "0.01"} if bad_interval else {}))
    except TypeError:  # the string interval, once the run has started
        if not bad_interval:
            raise
'''

_LIBCOSIM = '''\
import sys

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver

log_output_level(CosimLogLevel.ERROR)
ssp, stop_time, step = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
execution = CosimExecution.from_ssp_file(ssp, step_size=round(step * 1e9))
observer = CosimObserver.create_last_value()
execution.add_observer(observer)
assert execution.simulate_until(round(stop_time * 1e9)), "libcosim stopped"
mapping = execution.slave_index_from_instance_name("mapping")
pose = next(v.reference for v in execution.slave_variables(mapping) if v.name == b"pose[1]")
print("pose[1]", observer.last_real_values(mapping, [pose])[0])
'''

_ECOS = '''\
import sys

from ecospy import EcosLib, EcosSimulation

EcosLib.set_log_level("err")
ssp, stop_time, step, parameter_set = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), \\
    sys.argv[4]
sim = EcosSimulation(step_size=step, ssp_path=ssp)
assert sim.init(parameter_set=parameter_set or None), EcosLib.get_last_error()
sim.step_until(stop_time)
print("pose[1]", sim.get_real("mapping::pose[1]"))
sim.terminate()
sim.free()
'''

_PROGRAMS = {"fmpy": _FMPY, "fmpy-raise": _FMPY, "libcosim": _LIBCOSIM, "ecos": _ECOS}
HOSTS = (*_PROGRAMS, "native")


@dataclass
class HostRuns:
    """What N runs of one host gave: exit statuses, wall time per process (s), the command."""

    host: str
    command: list[str]
    statuses: list[int] = field(default_factory=list)
    seconds: list[float] = field(default_factory=list)
    last_error: str = ""

    @property
    def failures(self) -> int:
        """Processes that did not exit with status 0."""
        return sum(status != 0 for status in self.statuses)

    @property
    def aborts(self) -> int:
        """Processes ended by SIGABRT (status 134 through a shell, -6 from Popen)."""
        return sum(status in (134, -6) for status in self.statuses)


def host_command(host: str, script: Path, *, fmus=None, ssp=None, stop_time: float = 0.05,
                 step_size: float = 5e-4, parameter_set: str = "") -> list[str]:
    """The argv of one run of ``host``, whose program this writes at ``script``.

    ``fmus``: the FMU files of the fmpy hosts, in order (:data:`FMPY_SEQUENCE`); ``ssp``: the
    archive of libcosim and Ecos; ``stop_time`` and ``step_size`` in s; ``parameter_set``:
    the set Ecos applies at init ("" for none).
    """
    if host not in HOSTS:
        raise ValueError(f"unknown host '{host}': expected one of {', '.join(HOSTS)}")
    if host == "native":
        return _native_command(script.parent, fmus, stop_time, step_size)
    script.write_text(_PROGRAMS[host])
    command = [sys.executable, str(script)]
    if host.startswith("fmpy"):
        if not fmus:
            raise ValueError(f"host '{host}' needs FMU files")
        mode = "raise" if host == "fmpy-raise" else "ok"
        return command + [repr(stop_time), mode, *map(str, fmus)]
    if ssp is None:
        raise ValueError(f"host '{host}' needs an SSP archive")
    command += [str(ssp), repr(stop_time), repr(step_size)]
    return command + ([parameter_set] if host == "ecos" else [])


def _native_command(folder: Path, fmus, stop_time: float, step_size: float) -> list[str]:
    """The C host's argv on ``fmus`` (extracted into ``folder``), compiled there."""
    from . import native_host

    if not fmus:
        raise ValueError("host 'native' needs FMU files")
    binary = native_host.compile_host(folder)
    if binary is None:
        raise ValueError("host 'native' needs a C compiler (cc) and fmpy's FMI headers")
    extracted = [native_host.extract(Path(fmu), folder / f"fmu_{k}") for k, fmu in
                 enumerate(fmus)]
    return native_host.host_command(binary, extracted, step_size, round(stop_time / step_size))


def host_env(host: str = "fmpy") -> dict[str, str]:
    """The children's environment: this one, with ``<prefix>/lib`` on LD_LIBRARY_PATH (the
    tbb wheel's ``libtbb.so.12``, which Ecos's library needs) and no PYTHONPATH (a host has
    no ehst); for the ``native`` host, a desktop's PATH and HOME only."""
    if host == "native":
        from .native_host import clean_env

        return clean_env(str(Path.home()))
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    lib = str(Path(sys.prefix) / "lib")
    paths = [p for p in env.get("LD_LIBRARY_PATH", "").split(os.pathsep) if p]
    env["LD_LIBRARY_PATH"] = os.pathsep.join([lib, *[p for p in paths if p != lib]])
    return env


def run_host(host: str, processes: int, *, jobs: int = 2, timeout: float = 600.0,
             nice: int = 0, **options) -> HostRuns:
    """Run ``host`` in ``processes`` separate processes (``jobs`` at a time); see host_command
    for ``options`` (fmus, ssp, stop_time, step_size, parameter_set)."""
    with tempfile.TemporaryDirectory(prefix="ehst_host_") as tmp:
        script = Path(tmp) / f"host_{host.replace('-', '_')}.py"
        command = host_command(host, script, **options)
        runs = HostRuns(host, command)
        env = host_env(host)
        env["TMPDIR"] = tmp  # fmpy's extractions of FMUs that were never freed go here

        def one(_):
            started = time.perf_counter()
            done = subprocess.run(command, capture_output=True, text=True, env=env, cwd=tmp,
                                  timeout=timeout,
                                  preexec_fn=(lambda: os.nice(nice)) if nice else None)
            return done.returncode, time.perf_counter() - started, done.stderr

        with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            for status, seconds, stderr in pool.map(one, range(processes)):
                runs.statuses.append(status)
                runs.seconds.append(seconds)
                if status != 0:
                    lines = [line for line in stderr.splitlines() if line.strip()]
                    runs.last_error = lines[-1] if lines else f"status {status}"
    return runs
