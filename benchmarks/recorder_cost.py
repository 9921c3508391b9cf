"""What recording costs per row: the spool alone, and the spool with the CSV.

    python benchmarks/recorder_cost.py [--rows 20001] [--columns 50]

Appends ``--rows`` rows of ``--columns`` values (random, 15 significant digits each, as a
run's are) to a :class:`ehst.cosim.recorder.Recorder`, once without a CSV file and once with
one, and prints the process CPU time per row (min of 3) and what that is for the rows of a
10-s paper run (20 001 rows of 50 columns: the paper scenario records 50). The difference is
the CSV's ``%.15g`` formatting, Python's float-to-text conversion.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ehst.cosim.recorder import Recorder


def per_row(rows: int, columns: int, csv: bool) -> float:
    """CPU seconds per appended row (min of 3 recorders)."""
    values = np.random.default_rng(0).normal(size=3 * columns) * 1e-3
    index = np.arange(columns, dtype=np.intp) * 3
    best = float("inf")
    for _ in range(3):
        with tempfile.TemporaryDirectory() as folder:
            spool = Path(folder) / "spool"
            spool.mkdir()
            recorder = Recorder([f"c{i}" for i in range(columns)], spool,
                                Path(folder) / "results.csv" if csv else None)
            start = time.process_time()
            for k in range(rows):
                recorder.append(k * 5e-4, values, index)
            recorder.close()
            best = min(best, (time.process_time() - start) / rows)
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=20001)
    parser.add_argument("--columns", type=int, default=50)
    args = parser.parse_args(argv)
    spool, with_csv = per_row(args.rows, args.columns, False), per_row(args.rows, args.columns,
                                                                       True)
    print(json.dumps({
        "command": "python benchmarks/recorder_cost.py " + " ".join(sys.argv[1:]),
        "rows": args.rows, "columns": args.columns,
        "spool_us_per_row": round(1e6 * spool, 2), "csv_us_per_row": round(1e6 * with_csv, 2),
        "csv_formatting_us_per_value": round(1e6 * (with_csv - spool) / args.columns, 3),
        "paper_run_s": {"spool": round(20001 * spool, 3), "with_csv": round(20001 * with_csv, 3)},
    }, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
