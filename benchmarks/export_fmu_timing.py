"""Wall time of ``ehst export-fmu`` + ``fmpy.simulate_fmu`` against ``ehst run``, same scenario.

    python benchmarks/export_fmu_timing.py [--seconds 1.0]

Runs, one after the other in child processes (each cold: its own interpreter, the numba
cache warm): ``ehst run SCEN --set simulation.stop_time=T``, ``ehst export-fmu SCEN -o
loop.fmu --set simulation.stop_time=T``, then ``python -c "fmpy.simulate_fmu('loop.fmu')"``
(its default experiment: the scenario's T), and prints each wall time and the pose-error RMS
each gives on X, Y, Z.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SIMULATE = """
import sys, json, numpy as np, fmpy
r = fmpy.simulate_fmu(sys.argv[1])
ref = np.column_stack([r[f"reference.pose_ref[{k}]"] for k in (1, 2, 3)])
pose = np.column_stack([r[f"mapping.pose[{k}]"] for k in (1, 2, 3)])
print(json.dumps(np.sqrt(np.mean((ref - pose) ** 2, axis=0)).tolist()))
"""


def timed(command: list[str]) -> tuple[float, str]:
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, check=True)
    return time.perf_counter() - started, done.stdout


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=1.0)
    parser.add_argument("--scenario", default=str(ROOT / "scenarios" / "paper_random.toml"))
    args = parser.parse_args()
    ehst = [sys.executable, "-m", "ehst.cli"]
    stop = ["--set", f"simulation.stop_time={args.seconds}"]
    with tempfile.TemporaryDirectory() as work:
        out, fmu = Path(work) / "run", Path(work) / "loop.fmu"
        run_wall, _ = timed([*ehst, "run", args.scenario, "--out", str(out), *stop])
        metrics = json.loads((out / "metrics.json").read_text())
        ours = [metrics["pose_error"][axis]["rms"] for axis in ("X", "Y", "Z")]
        export_wall, _ = timed([*ehst, "export-fmu", args.scenario, "-o", str(fmu), *stop])
        sim_wall, printed = timed([sys.executable, "-c", SIMULATE, str(fmu)])
        theirs = json.loads(printed.strip().splitlines()[-1])
    um = lambda values: " / ".join(f"{v * 1e6:.3f}" for v in values)  # noqa: E731
    print(f"command: python benchmarks/export_fmu_timing.py --seconds {args.seconds:g}")
    print(f"ehst run                 {run_wall:6.1f} s  pose-error RMS X/Y/Z {um(ours)} um")
    print(f"ehst export-fmu          {export_wall:6.1f} s")
    print(f"fmpy.simulate_fmu        {sim_wall:6.1f} s  pose-error RMS X/Y/Z {um(theirs)} um")
    print(f"export + simulate / run  {(export_wall + sim_wall) / run_wall:6.2f}")


if __name__ == "__main__":
    main()
