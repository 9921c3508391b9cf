"""The paper loop's stepping in one process: the best and the median of N ``simulate()``
runs of ``scenarios/paper_random.toml`` (after one warm-up run), results.csv written.

    python benchmarks/simulate_min.py [--runs 5] [--seconds 10]
    PYTHONPATH=OLD/src python benchmarks/simulate_min.py   # OLD: a worktree of another commit

Run the two in turn, several times, and compare their best figures: on a shared or noisy
machine the best of many runs is the figure least moved by what else runs (docs/performance.md,
benchmark 9).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from ehst.cosim import resolve_system, simulate
from ehst.scenario import load_scenario

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper_random.toml"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=10.0)
    args = parser.parse_args(argv)
    system = resolve_system(load_scenario(PAPER, [f"simulation.stop_time={args.seconds}"]))
    simulate(system).close()  # warm-up: kernels loaded, FMUs unpacked
    times = []
    with tempfile.TemporaryDirectory() as folder:
        for _ in range(args.runs):
            began = time.perf_counter()
            result = simulate(system, csv_path=Path(folder) / "results.csv")
            times.append(time.perf_counter() - began)
            result.close()
    print(f"simulate() of {args.seconds:g} s: best {min(times):.3f} s, median "
          f"{statistics.median(times):.3f} s of {args.runs} runs")
    print("python benchmarks/simulate_min.py " + " ".join(argv or sys.argv[1:]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
