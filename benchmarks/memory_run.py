"""Benchmark 5: peak resident memory of one recorded paper-loop run, streamed to results.csv.

    python benchmarks/memory_run.py --seconds 15 60
    python benchmarks/memory_run.py --seconds 600          # the real thing: ~20-30 min
    python benchmarks/memory_run.py --seconds 15 --cli     # through `ehst run` instead

Each duration runs in its own child process and reports its peak RSS (``ru_maxrss``).
Library mode (default): ``ehst.cosim.simulate`` of ``scenarios/paper_random.toml`` with the
scenario's recording and a CSV path, then ``run_metrics``; the peak is reported after loading
(imports, FMU build check), after the run and after the metrics. ``--cli``: ``ehst run
SCENARIO --out TMP --set simulation.stop_time=T --set reference.duration=T``
(results.csv, run.json, metrics.json), peak from ``wait4``. The reference's duration is set
to the run's length so the excitation covers it. With several durations the script fits
peak = base + slope * seconds and prints the value at ``--target`` s.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper_random.toml"

CHILD = """
import json, resource, sys, time
from pathlib import Path
from ehst.cosim import resolve_system, simulate
from ehst.scenario import load_scenario
from ehst.analysis.metrics import run_metrics
def peak():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
seconds, csv = float(sys.argv[1]), Path(sys.argv[2])
system = resolve_system(load_scenario(sys.argv[3], [f"simulation.stop_time={seconds}",
                                                    f"reference.duration={seconds}"]))
loaded = peak()
with simulate(system, csv_path=csv) as result:
    result.raise_for_failure()
    ran = peak()
    started = time.perf_counter()
    run_metrics(result, system.scenario.metrics)
    metrics_s = time.perf_counter() - started
    spool_mb = sum(p.stat().st_size for p in result._store.folder.iterdir()) / 2**20
    print(json.dumps({"seconds": seconds, "peak_mb": peak(), "loaded_mb": loaded,
                      "run_mb": ran, "rows": result.row_count, "columns": len(result.columns),
                      "csv_mb": csv.stat().st_size / 2**20, "spool_mb": spool_mb,
                      "wall_s": result.wall_time, "metrics_s": metrics_s}))
"""


def measure(seconds: float) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        done = subprocess.run([sys.executable, "-c", CHILD, str(seconds),
                               str(Path(tmp) / "results.csv"), str(PAPER)],
                              capture_output=True, text=True)
        if done.returncode != 0:
            raise SystemExit(f"the {seconds:g}-s run failed:\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def measure_cli(seconds: float) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        child = subprocess.Popen(
            [sys.executable, "-m", "ehst.cli", "run", str(PAPER), "--out", tmp,
             "--set", f"simulation.stop_time={seconds}",
             "--set", f"reference.duration={seconds}"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        _, status, usage = os.wait4(child.pid, 0)
        child.returncode = os.waitstatus_to_exitcode(status)
        if child.returncode != 0:
            raise SystemExit(f"the {seconds:g}-s run failed: {child.stderr.read().decode()}")
        csv = Path(tmp) / "results.csv"
        rows = csv.read_bytes().count(b"\n") - 1
        return {"seconds": seconds, "peak_mb": usage.ru_maxrss / 1024, "rows": rows,
                "csv_mb": csv.stat().st_size / 2**20, "wall_s": time.perf_counter() - started}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, nargs="+", default=[600.0])
    parser.add_argument("--target", type=float, default=600.0, help="s to extrapolate to")
    parser.add_argument("--cli", action="store_true", help="measure `ehst run` instead")
    args = parser.parse_args(argv)
    print(f"# python benchmarks/memory_run.py {' '.join(argv or sys.argv[1:])}", flush=True)
    rows = []
    for seconds in args.seconds:
        if args.cli:
            row = measure_cli(seconds)
            print(f"{seconds:g} s (ehst run): peak RSS {row['peak_mb']:.1f} MB, "
                  f"{row['rows']} rows, CSV {row['csv_mb']:.1f} MB, wall {row['wall_s']:.1f} s",
                  flush=True)
        else:
            row = measure(seconds)
            print(f"{seconds:g} s: peak RSS {row['peak_mb']:.1f} MB (after loading "
                  f"{row['loaded_mb']:.1f} MB, after the run {row['run_mb']:.1f} MB), "
                  f"{row['rows']} rows x {row['columns']} columns, CSV {row['csv_mb']:.1f} MB, "
                  f"spool {row['spool_mb']:.1f} MB, run {row['wall_s']:.1f} s, metrics "
                  f"{row['metrics_s']:.1f} s", flush=True)
        rows.append(row)
    if len(rows) > 1:
        slope, base = np.polyfit([r["seconds"] for r in rows], [r["peak_mb"] for r in rows], 1)
        print(f"fit: peak = {base:.1f} MB + {slope:.3f} MB/s * T -> {args.target:g} s: "
              f"{base + slope * args.target:.0f} MB (target < 300 MB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
