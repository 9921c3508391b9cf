"""What bounds a run's fixed cost and its memory: the libraries every ehst run loads.

    python benchmarks/fixed_cost_bound.py [--repeat 5]

Each sample is a fresh interpreter that imports, in the order a run does, numpy, numba,
fmpy, ehst.cli and scipy.linalg (the controllers' zero-order-hold discretisation needs
``expm``), then calls one cached numba kernel (numba initialises its CPU target on the first
call of a process: every ehst run pays it in its first FMU) and prints the process CPU time
and resident memory after each. Medians over ``--repeat`` fresh interpreters; beside them
the whole ``ehst run`` of the paper scenario stopped at 0.01 s (the fixed cost), measured in
the same invocation. What the libraries take is a floor no change to ehst's own code moves.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper_random.toml"

CHILD = r"""
import json, time, os
def rss():
    with open("/proc/self/status") as f:
        return int(f.read().split("VmRSS:")[1].split()[0]) / 1024
out = [("interpreter", time.process_time(), rss())]
import numpy
out.append(("numpy", time.process_time(), rss()))
import numba
out.append(("numba", time.process_time(), rss()))
import fmpy.fmi2
out.append(("fmpy", time.process_time(), rss()))
import ehst.cli
out.append(("ehst.cli", time.process_time(), rss()))
import scipy.linalg
out.append(("scipy.linalg", time.process_time(), rss()))
from ehst.fmi.ports import all_finite
all_finite(numpy.zeros(8))
out.append(("numba's first kernel", time.process_time(), rss()))
print(json.dumps(out))
"""


def sample() -> list:
    run = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True,
                         check=True)
    return json.loads(run.stdout)


def fixed_run() -> dict:
    script = Path(sys.executable).with_name("ehst")
    argv = [str(script)] if script.is_file() else [sys.executable, "-m", "ehst.cli"]
    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        child = subprocess.Popen(argv + ["run", str(PAPER), "--out", out, "--set",
                                         "simulation.stop_time=0.01"],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        _, status, usage = os.wait4(child.pid, 0)
        if os.waitstatus_to_exitcode(status):
            raise SystemExit("ehst run failed")
        return {"wall_s": time.perf_counter() - started,
                "cpu_s": usage.ru_utime + usage.ru_stime, "peak_rss_mb": usage.ru_maxrss / 1024}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    fixed_run()  # warm: FMUs built and unpacked, kernels cached
    samples = [sample() for _ in range(args.repeat)]
    runs = [fixed_run() for _ in range(args.repeat)]
    steps = [name for name, _, _ in samples[0]]
    report = {"command": "python benchmarks/fixed_cost_bound.py " + " ".join(sys.argv[1:]),
              "load": [round(v, 2) for v in os.getloadavg()], "steps": {}}
    for i, name in enumerate(steps):
        cpu = statistics.median(s[i][1] - (s[i - 1][1] if i else 0.0) for s in samples)
        rss = statistics.median(s[i][2] for s in samples)
        report["steps"][name] = {"cpu_s": round(cpu, 4), "rss_mb_after": round(rss, 1)}
    report["libraries_cpu_s"] = round(statistics.median(s[-1][1] for s in samples), 4)
    report["libraries_rss_mb"] = round(statistics.median(s[-1][2] for s in samples), 1)
    report["fixed_run"] = {k: round(statistics.median(r[k] for r in runs), 4)
                           for k in runs[0]}
    report["libraries_share_of_fixed_cpu"] = round(
        report["libraries_cpu_s"] / report["fixed_run"]["cpu_s"], 3)
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
