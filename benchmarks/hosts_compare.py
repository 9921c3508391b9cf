"""The paper loop in libcosim, Ecos and ehst, 1 s of the random reference: pose-error RMS of
the consumed measurement (``mapping.pose``) and of the table's true pose
(``plant.pose_true``), and wall time (the table of docs/external-tools.md).

    python benchmarks/hosts_compare.py

Exports ``scenarios/paper_random.toml`` for jacobi (the paper's gains, the loop_delay_steps
and measurement_delay_steps ehst computes for jacobi), runs the archive in libcosim and in
Ecos (child processes, ehst's wrappers), then ehst (in this process) under jacobi
(compensated, and uncompensated) and gauss-seidel. One after the other; wall times on a
shared machine are indicative only.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from ehst.cosim import resolve_system, simulate
from ehst.scenario import load_scenario
from ehst.ssp import export_ssp
from ehst.ssp.ecos import run_ecos
from ehst.ssp.libcosim import run_libcosim

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper_random.toml"
RECORD = ["reference.pose_ref", "mapping.pose", "plant.pose_true"]
BASE = [("simulation.stop_time", 1.0), ("reference.duration", 1.0),
        ("record.variables", RECORD)]
UNCOMPENSATED = [("controller.loop_delay_steps", 0), ("controller.measurement_delay_steps", 0),
                 ("controller.delay_identification", False)]


def um(result, pose) -> str:
    error = result.vector("reference.pose_ref")[:, :3] - result.vector(pose)[:, :3]
    return " / ".join(f"{v * 1e6:.2f}" for v in np.sqrt(np.mean(error ** 2, axis=0)))


def main() -> None:
    print("command: python benchmarks/hosts_compare.py")
    print("run | mapping.pose X/Y/Z um | plant.pose_true X/Y/Z um | wall")
    with tempfile.TemporaryDirectory() as work:
        out = Path(work)
        jacobi = load_scenario(PAPER, [*BASE, ("simulation.algorithm", "jacobi")])
        archive = export_ssp(jacobi, out / "jacobi.ssp")
        for name, run in (("libcosim", run_libcosim), ("Ecos", run_ecos)):
            result = run(archive, RECORD, out / f"{name}.csv", timeout=3000)
            print(f"{name} | {um(result, 'mapping.pose')} | {um(result, 'plant.pose_true')} | "
                  f"{result.wall_time:.1f} s (child process)", flush=True)
        for name, extra in (("ehst jacobi", [("simulation.algorithm", "jacobi")]),
                            ("ehst jacobi, uncompensated",
                             [("simulation.algorithm", "jacobi"), *UNCOMPENSATED]),
                            ("ehst gauss-seidel", [])):
            started = time.perf_counter()
            result = simulate(resolve_system(load_scenario(PAPER, [*BASE, *extra])))
            wall = time.perf_counter() - started
            print(f"{name} | {um(result, 'mapping.pose')} | {um(result, 'plant.pose_true')} | "
                  f"{wall:.1f} s ({'completed' if result.ok else 'stopped'})", flush=True)


if __name__ == "__main__":
    main()
