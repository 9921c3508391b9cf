"""Benchmark 5: peak resident memory of one recorded paper-loop run, streamed to results.csv.

    python benchmarks/memory_run.py --seconds 600
    python benchmarks/memory_run.py --seconds 1 3 6   # and extrapolate

Each duration runs in its own child process (``ehst.cosim.simulate`` with the scenario's
recording and a CSV path, then the metrics), which reports its peak RSS (``ru_maxrss``).
With several durations the script fits peak = base + slope * seconds and prints the value
at 600 s.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper_random.toml"

CHILD = """
import json, resource, sys, time
from pathlib import Path
from ehst.cosim import load_scenario, resolve_system, simulate
from ehst.cosim.metrics import run_metrics
seconds, csv = float(sys.argv[1]), Path(sys.argv[2])
system = resolve_system(load_scenario(sys.argv[3], [f"simulation.stop_time={seconds}",
                                                    f"reference.duration={max(seconds, 1.0)}"]))
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
result = simulate(system, csv_path=csv)
result.raise_for_failure()
run_metrics(result, system.scenario.metrics)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"seconds": seconds, "peak_mb": peak / 1024, "loaded_mb": before / 1024,
                  "rows": int(result.rows.shape[0]), "columns": len(result.columns),
                  "csv_mb": csv.stat().st_size / 2**20, "wall_s": result.wall_time}))
"""


def measure(seconds: float) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        done = subprocess.run([sys.executable, "-c", CHILD, str(seconds),
                               str(Path(tmp) / "results.csv"), str(PAPER)],
                              capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, nargs="+", default=[600.0])
    parser.add_argument("--target", type=float, default=600.0, help="s to extrapolate to")
    args = parser.parse_args(argv)
    rows = []
    for seconds in args.seconds:
        row = measure(seconds)
        rows.append(row)
        print(f"{seconds:g} s: peak RSS {row['peak_mb']:.1f} MB (after loading "
              f"{row['loaded_mb']:.1f} MB), {row['rows']} rows x {row['columns']} columns, "
              f"CSV {row['csv_mb']:.1f} MB, wall {row['wall_s']:.1f} s")
    if len(rows) > 1:
        slope, base = np.polyfit([r["seconds"] for r in rows], [r["peak_mb"] for r in rows], 1)
        print(f"fit: peak = {base:.1f} MB + {slope:.2f} MB/s * T -> {args.target:g} s: "
              f"{base + slope * args.target:.0f} MB (target < 300 MB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
