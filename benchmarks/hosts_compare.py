"""The paper loop in libcosim, Ecos and ehst, 1 s of the random reference: pose-error RMS and
wall time of each (the table of docs/external-tools.md).

    python benchmarks/hosts_compare.py

Exports ``scenarios/paper_random.toml`` for jacobi (the paper's gains, the loop_delay_steps
ehst computes for jacobi), runs the archive in libcosim and in Ecos (child processes, ehst's
wrappers), then ``ehst run`` on the TOML under jacobi (compensated, and uncompensated) and
gauss-seidel. Runs one after the other; wall times on a shared machine are indicative only.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ehst.ssp.ecos import run_ecos
from ehst.ssp.libcosim import run_libcosim

ROOT = Path(__file__).resolve().parents[1]
PAPER = str(ROOT / "scenarios" / "paper_random.toml")
UNCOMPENSATED = ["controller.loop_delay_steps=0", "controller.delay_identification=false"]
BASE = ["simulation.stop_time=1", "reference.duration=1"]
EHST = [sys.executable, "-m", "ehst.cli"]


def sets(values):
    return [a for v in values for a in ("--set", v)]


def um(values) -> str:
    return " / ".join(f"{v * 1e6:.2f}" for v in values)


def rms(result, pose) -> np.ndarray:
    error = result.vector("reference.pose_ref")[:, :3] - result.vector(pose)[:, :3]
    return np.sqrt(np.mean(error ** 2, axis=0))


def main() -> None:
    print("command: python benchmarks/hosts_compare.py")
    with tempfile.TemporaryDirectory() as work:
        out = Path(work)
        archive = out / "jacobi.ssp"
        subprocess.run([*EHST, "export-ssp", PAPER, "-o", str(archive),
                        *sets([*BASE, "simulation.algorithm=jacobi"])], check=True,
                       capture_output=True)
        lib = run_libcosim(archive, ["reference.pose_ref", "mapping.pose"], out / "lib.csv",
                           timeout=3000)
        print(f"libcosim                       {um(rms(lib, 'mapping.pose'))} um  "
              f"{lib.wall_time:.1f} s")
        ecos = run_ecos(archive, ["reference.pose_ref", "mapping.pose", "plant.pose_true"],
                        out / "ecos.csv", timeout=3000)
        print(f"Ecos, mapping.pose             {um(rms(ecos, 'mapping.pose'))} um  "
              f"{ecos.wall_time:.1f} s")
        print(f"Ecos, plant.pose_true          {um(rms(ecos, 'plant.pose_true'))} um")
        for name, extra in [("ehst jacobi", ["simulation.algorithm=jacobi"]),
                            ("ehst jacobi, uncompensated",
                             ["simulation.algorithm=jacobi", *UNCOMPENSATED]),
                            ("ehst gauss-seidel", [])]:
            folder = out / name.replace(" ", "_").replace(",", "")
            started = time.perf_counter()
            subprocess.run([*EHST, "run", PAPER, "--out", str(folder), *sets([*BASE, *extra])],
                           capture_output=True)
            wall = time.perf_counter() - started
            metrics = json.loads((folder / "metrics.json").read_text())
            run = json.loads((folder / "run.json").read_text())
            figures = [metrics["pose_error"][axis]["rms"] for axis in "XYZ"]
            print(f"{name:30s} {um(figures)} um  {wall:.1f} s  {run['status']} at "
                  f"{run['stopped_at']:g} s")


if __name__ == "__main__":
    main()
