"""Benchmark 4: a 16-run sweep of the paper loop in this process (sequential) and on a
2-process Dask LocalCluster: parallel efficiency = T_sequential / (2 T_dask).

    python benchmarks/sweep_scaling.py --runs 16 --seconds 10 --workers 2

The 16 runs differ in ``plant.payload_mass`` (equal cost). T_dask includes starting and
stopping the LocalCluster (printed apart), as a user pays it.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from ehst.sweep import sweep

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper_random.toml"


def timed_sweep(out: Path, runs: int, seconds: float, workers: int) -> tuple[float, float]:
    """(wall time of the sweep (s), sum of the runs' own wall times (s))."""
    masses = ",".join(str(800 + 25 * i) for i in range(runs))
    started = time.perf_counter()
    table = sweep(PAPER, out, params=[f"plant.payload_mass={masses}"],
                  overrides=[f"simulation.stop_time={seconds}"], workers=workers,
                  keep_results=False)
    wall = time.perf_counter() - started
    assert not table.failed, table.failed
    return wall, float(sum(table.column("wall_time_s")))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=16)
    parser.add_argument("--seconds", type=float, default=10.0,
                        help="simulated time per run (10: the paper scenario)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    print(f"machine: {os.cpu_count()} cpus; {args.runs} runs of {args.seconds:g} s simulated")
    with tempfile.TemporaryDirectory() as tmp:
        seq, seq_runs = timed_sweep(Path(tmp) / "seq", args.runs, args.seconds, 0)
        print(f"sequential (in process): {seq:.1f} s (runs themselves {seq_runs:.1f} s)")
        from dask.distributed import Client, LocalCluster

        started = time.perf_counter()
        with LocalCluster(n_workers=args.workers, threads_per_worker=1,
                          dashboard_address=None) as cluster, Client(cluster):
            startup = time.perf_counter() - started
        startup_stop = time.perf_counter() - started
        par, par_runs = timed_sweep(Path(tmp) / "dask", args.runs, args.seconds, args.workers)
        print(f"dask, {args.workers} workers: {par:.1f} s (runs themselves {par_runs:.1f} s; "
              f"an empty LocalCluster takes {startup:.1f} s to start, {startup_stop:.1f} s "
              "with its shutdown)")
        print(f"parallel efficiency: {seq / (args.workers * par):.2f} "
              f"(excluding cluster start/stop: {seq / (args.workers * (par - startup_stop)):.2f})"
              " (target >= 0.80)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
