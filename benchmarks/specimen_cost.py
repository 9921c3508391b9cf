"""The Specimen FMU's cost: its step standalone against EhstPlant's, and a run with it against
the same run without it.

    python benchmarks/specimen_cost.py                       # both parts
    python benchmarks/specimen_cost.py --part step --rounds 3 --steps 2000
    python benchmarks/specimen_cost.py --part run --pairs 4 --seconds 6
    PYTHONPATH=OLD/src python benchmarks/specimen_cost.py --part step --fmus OLD/fmus

(OLD: a worktree of the commit to compare with, e.g. ``git worktree add OLD 9f6c1f8``.)

(a) ``step``: the Specimen and EhstPlant FMUs, built from ``--fmus`` (default: the repo's
fmus/) with the ehst the interpreter imports, each alone under fmpy: per step one fmi2DoStep
and one fmi2GetReal of every output (the Specimen's pose and velocity held at a non-zero
motion, so its feedthrough outputs are computed on each read). Best of ``--rounds`` rounds
of ``--steps`` steps, wall clock, in microseconds a step.

(b) ``run``: ``ehst run scenarios/elcentro_specimen.toml`` against ``scenarios/elcentro.toml``
(the same test without the specimen), ``--seconds`` simulated, as subprocesses interleaved
(with, without, with, ...; after one untimed short run of each, which builds the FMUs into
the cache if the sources changed), each timed by its CPU time (user + system, from wait4): the
ratio of each pair and their median. CPU, not wall: on a shared machine the CPU time is what
a quiet machine's wall time would be.
"""

from __future__ import annotations

import argparse
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from ehst.fmi.build import build_fmu

ROOT = Path(__file__).resolve().parents[1]
H = 5e-4  # s
POSE = [2e-3, -1e-3, 5e-4, 1e-3, -2e-3, 0.0]  # m, rad: a table away from rest
VEL = [0.05, -0.02, 0.01, 0.01, -0.02, 0.0]  # m/s, rad/s


def _slave(fmu: Path, name: str):
    description = read_model_description(str(fmu))
    folder = extract(str(fmu))
    slave = FMU2Slave(guid=description.guid, unzipDirectory=folder, instanceName=name,
                      modelIdentifier=description.coSimulation.modelIdentifier)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    variables = {v.name: v.valueReference for v in description.modelVariables}
    outputs = [v.valueReference for v in description.modelVariables if v.causality == "output"]
    return slave, variables, outputs


def step_cost(fmu: Path, rounds: int, steps: int, inputs: dict) -> float:
    """Best of ``rounds`` rounds of ``steps`` (doStep + getReal of every output), us a step."""
    slave, variables, outputs = _slave(fmu, fmu.stem)
    for name, values in inputs.items():
        slave.setReal([variables[f"{name}[{k + 1}]"] for k in range(len(values))], values)
    best, t = float("inf"), 0.0
    for _ in range(rounds):
        started = time.perf_counter()
        for _ in range(steps):
            slave.doStep(t, H)
            slave.getReal(outputs)
            t += H
        best = min(best, (time.perf_counter() - started) / steps * 1e6)
    slave.terminate()
    slave.freeInstance()
    return best


def step_part(fmus: Path, rounds: int, steps: int) -> None:
    with tempfile.TemporaryDirectory(prefix="ehst_specimen_cost_") as tmp:
        specimen = build_fmu(fmus / "ehst_specimen.py", Path(tmp))
        plant = build_fmu(fmus / "ehst_plant.py", Path(tmp))
        cost = {"Specimen": step_cost(specimen, rounds, steps, {"pose": POSE, "vel": VEL}),
                "EhstPlant": step_cost(plant, rounds, steps, {})}
    print(f"(a) standalone under fmpy, doStep + getReal of every output, best of {rounds} "
          f"rounds of {steps} steps (FMU scripts: {fmus}):")
    for name, us in cost.items():
        print(f"    {name:9s} {us:7.1f} us a step")
    print(f"    Specimen / EhstPlant: {cost['Specimen'] / cost['EhstPlant']:.2f}")


def cpu_of_run(scenario: Path, seconds: float, out: Path) -> float:
    """CPU seconds (user + system) of one ``ehst run`` subprocess."""
    command = [str(Path(sys.executable).with_name("ehst")), "run", str(scenario), "--out", str(out),
               "--set", f"simulation.stop_time={seconds:g}"]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(process.pid, 0)
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.returncode != 0:
        raise SystemExit(f"specimen_cost: error: {shlex.join(command)} failed: "
                         f"{process.stderr.read().decode()[-400:]}")
    return usage.ru_utime + usage.ru_stime


def run_part(pairs: int, seconds: float) -> None:
    with_it, without = ROOT / "scenarios/elcentro_specimen.toml", ROOT / "scenarios/elcentro.toml"
    ratios, cpu = [], {"with": [], "without": []}
    with tempfile.TemporaryDirectory(prefix="ehst_specimen_runs_") as tmp:
        for scenario in (with_it, without):  # untimed: builds the FMUs into the cache once
            cpu_of_run(scenario, 0.01, Path(tmp, f"warm_{scenario.stem}"))
        for k in range(pairs):
            cpu["with"].append(cpu_of_run(with_it, seconds, Path(tmp, f"with_{k}")))
            cpu["without"].append(cpu_of_run(without, seconds, Path(tmp, f"without_{k}")))
            ratios.append(cpu["with"][-1] / cpu["without"][-1])
    print(f"(b) ehst run, {seconds:g} s simulated, {pairs} interleaved pairs, CPU time:")
    print(f"    {with_it.name}: " + ", ".join(f"{c:.2f}" for c in cpu["with"]) + " s")
    print(f"    {without.name}: " + ", ".join(f"{c:.2f}" for c in cpu["without"]) + " s")
    print("    ratio per pair: " + ", ".join(f"{r:.3f}" for r in ratios)
          + f"; median {statistics.median(ratios):.3f}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=("step", "run", "both"), default="both")
    parser.add_argument("--fmus", type=Path, default=ROOT / "fmus",
                        help="folder of the FMU scripts to build (default: the repo's)")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--pairs", type=int, default=4)
    parser.add_argument("--seconds", type=float, default=6.0)
    args = parser.parse_args(argv)
    print("command: " + shlex.join([Path(sys.executable).name, *sys.argv]))
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    if args.part in ("step", "both"):
        step_part(args.fmus, args.rounds, args.steps)
    if args.part in ("run", "both"):
        run_part(args.pairs, args.seconds)
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
