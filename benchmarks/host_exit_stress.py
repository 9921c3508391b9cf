"""Host exit stress: N processes per host load and run the ehst FMUs, then exit normally.

Counts, per host, the processes that did not survive their own exit (SIGABRT from glibc's
heap checks, or any other non-zero status). Hosts (see ehst.fmi.host_exit): fmpy running
EhstPlant, Aismc, Reference and DofMapping one after the other; the same where every run
raises mid-way; the paper loop's SSP archive in libcosim; the same archive in Ecos.

    nice python benchmarks/host_exit_stress.py --processes 200
    python benchmarks/host_exit_stress.py --processes 20 --hosts fmpy-raise --fmu-dir DIR

``--fmu-dir`` runs the fmpy hosts on the FMUs of DIR (e.g. FMUs built without the exit
repair, to compare); by default the built-in FMUs are used (built on demand). The archive is
``ehst export-ssp scenarios/paper_random.toml`` with the gains docs/external-tools.md gives
for Jacobi masters.
"""

from __future__ import annotations

import argparse
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path
from xml.etree import ElementTree

from ehst.fmi.build import builtin_fmu
from ehst.fmi.host_exit import FMPY_SEQUENCE, HOSTS, run_host

REPO = Path(__file__).resolve().parents[1]
JACOBI_GAINS = ("controller.c1=150", "controller.c2=7500", "controller.c3=3e5",
                "controller.gamma=200", "controller.valve_compensation=false")
SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"


def export_paper_ssp(out: Path) -> Path:
    """The paper scenario as an SSP archive with the Jacobi gains (``ehst export-ssp``)."""
    command = [sys.executable, "-m", "ehst.cli", "export-ssp",
               str(REPO / "scenarios" / "paper_random.toml"), "-o", str(out)]
    for setting in JACOBI_GAINS:
        command += ["--set", setting]
    subprocess.run(command, check=True, capture_output=True, text=True)
    return out


def shared_parameter_set(ssp: Path) -> str:
    """The parameter set name every component of the archive holds, or "" if they differ
    (Ecos applies sets by name only, to the components that hold one of that name)."""
    root = ElementTree.fromstring(zipfile.ZipFile(ssp).read("SystemStructure.ssd"))
    names = {element.get("name") for element in root.iter(f"{SSV}ParameterSet")}
    return names.pop() if len(names) == 1 else ""


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--processes", type=int, default=20, help="processes per host")
    parser.add_argument("--hosts", default=",".join(HOSTS),
                        help=f"comma-separated, from {', '.join(HOSTS)}")
    parser.add_argument("--stop-time", type=float, default=0.05, help="s simulated per run")
    parser.add_argument("--jobs", type=int, default=2, help="processes at a time")
    parser.add_argument("--fmu-dir", type=Path, default=None,
                        help="run the fmpy hosts on DIR/<Model>.fmu instead")
    args = parser.parse_args(argv)
    hosts = [h.strip() for h in args.hosts.split(",") if h.strip()]
    unknown = [h for h in hosts if h not in HOSTS]
    if unknown or args.processes < 1:
        print(f"host_exit_stress: error: unknown host {unknown} (expected {', '.join(HOSTS)})"
              if unknown else "host_exit_stress: error: --processes must be >= 1",
              file=sys.stderr)
        return 2
    if args.fmu_dir is not None:
        fmus = [args.fmu_dir / f"{name}.fmu" for name in FMPY_SEQUENCE]
    else:
        fmus = [builtin_fmu(name) for name in FMPY_SEQUENCE]
    print("command: " + shlex.join([Path(sys.executable).name, *sys.argv]))
    print(f"{'host':<11} {'processes':>9} {'SIGABRT':>8} {'non-zero':>8} "
          f"{'s/process (median)':>19}  one process")
    with tempfile.TemporaryDirectory(prefix="ehst_stress_") as tmp:
        ssp = None
        if {"libcosim", "ecos"} & set(hosts):
            ssp = export_paper_ssp(Path(tmp) / "paper_jacobi.ssp")
        parameter_set = shared_parameter_set(ssp) if ssp else ""
        failed = 0
        for host in hosts:
            started = time.perf_counter()
            runs = run_host(host, args.processes, jobs=args.jobs, nice=10, fmus=fmus, ssp=ssp,
                            stop_time=args.stop_time, parameter_set=parameter_set)
            failed += runs.failures
            print(f"{host:<11} {args.processes:>9} {runs.aborts:>8} {runs.failures:>8} "
                  f"{statistics.median(runs.seconds):>19.1f}  {shlex.join(runs.command)}"
                  f"   [{time.perf_counter() - started:.0f} s]", flush=True)
            if runs.failures:
                print(f"{'':<11} last error: {runs.last_error}")
        if "ecos" in hosts and not parameter_set:
            print("ecos: the archive's components hold differently named parameter sets; "
                  "Ecos applies a set by name only, so it ran the FMUs' defaults")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
