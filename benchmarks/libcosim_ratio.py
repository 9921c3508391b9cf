"""Benchmark 3: the same FMUs under libcosim (its fixed-step algorithm = ehst's jacobi) and
under ehst's jacobi master: wall-time ratio ehst / libcosim per communication step.

    python benchmarks/libcosim_ratio.py --seconds 2

The paper loop is exported as an SSP (``ehst.ssp.export_ssp``) with the jacobi-tolerant
gains of tests/interop (the paper's gains diverge with jacobi's loop delay) and run by
``ehst.ssp.libcosim.run_libcosim`` (libcosim in a child process). To cancel the child's
start-up and the FMU loading, each master runs twice, for ``--seconds`` and for
``--short`` s, and the ratio is taken on the difference (the steady cost of the steps).
ehst runs in a child process too (``ehst run``), for the same start-up accounting.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ehst.cosim import resolve_system
from ehst.scenario import load_scenario
from ehst.ssp import export_ssp
from ehst.ssp.libcosim import run_libcosim

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper_random.toml"
JACOBI_GAINS = ["controller.c1=150", "controller.c2=7500", "controller.c3=3e5",
                "controller.gamma=200", "controller.valve_compensation=false"]


def libcosim_wall(tmp: Path, seconds: float) -> float:
    settings = [f"simulation.stop_time={seconds}", "simulation.algorithm=jacobi",
                f"reference.duration={max(seconds, 1.0)}", *JACOBI_GAINS]
    scenario = load_scenario(PAPER, settings)
    ssp = export_ssp(scenario, tmp / f"paper_{seconds}.ssp", resolve_system(scenario))
    result = run_libcosim(ssp, ["reference.pose_ref", "mapping.pose", "mapping.acc",
                                "reference.acc_ref"], tmp / f"lib_{seconds}.csv")
    return result.wall_time


def ehst_wall(tmp: Path, seconds: float) -> float:
    settings = [f"simulation.stop_time={seconds}", "simulation.algorithm=jacobi",
                f"reference.duration={max(seconds, 1.0)}", *JACOBI_GAINS]
    command = [sys.executable, "-m", "ehst.cli", "run", str(PAPER), "--out",
               str(tmp / f"ehst_{seconds}")] + [a for s in settings for a in ("--set", s)]
    started = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - started


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--short", type=float, default=0.05)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        tmp = Path(folder)
        lib = {s: libcosim_wall(tmp, s) for s in (args.short, args.seconds)}
        ehst = {s: ehst_wall(tmp, s) for s in (args.short, args.seconds)}
    span = args.seconds - args.short
    for name, walls in (("libcosim", lib), ("ehst jacobi", ehst)):
        print(f"{name:<12} {args.short:g} s: {walls[args.short]:.2f} s wall, "
              f"{args.seconds:g} s: {walls[args.seconds]:.2f} s wall -> "
              f"{(walls[args.seconds] - walls[args.short]) / span:.3f} s wall per simulated s")
    ratio = (ehst[args.seconds] - ehst[args.short]) / (lib[args.seconds] - lib[args.short])
    whole = ehst[args.seconds] / lib[args.seconds]
    print(f"ehst / libcosim wall ratio: {ratio:.3f} on the steps, {whole:.3f} whole runs "
          "(target <= 1.0)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
