"""Tracking error of a recorded run with the measurement re-aligned to the plant's time.

Under jacobi every direct-feedthrough FMU delays what passes through it by one step, so
the row at t_k holds the DofMapping's ``pose`` of the plant at t_{k-1}: row by row,
ref(t_k) - q(t_{k-1}) adds about h times the reference velocity (~18 um RMS at 0.5 ms on
the paper's random test) to a perfect tracker (metrics.json aligns by the steps it counts
from the wiring and keeps this as ``pose_error_as_received``). This
prints the pose- and acceleration-error RMS (X, Y, Z) with the measurement shifted back by
``--shift`` rows (every step recorded), the true tracking error at shift 1 under jacobi.

    python benchmarks/aligned_error.py out/paper_random/results.csv --shift 0 1 2
"""

from __future__ import annotations

import argparse
import csv

import numpy as np


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", help="results.csv of an ehst run (every step recorded)")
    parser.add_argument("--shift", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--reference", default="reference")
    parser.add_argument("--measured", default="mapping")
    args = parser.parse_args(argv)
    with open(args.results, newline="") as handle:
        rows = csv.reader(handle)
        header = next(rows)
        data = np.array([[float(v) for v in row] for row in rows])
    col = {name: k for k, name in enumerate(header)}
    for shift in args.shift:
        out = []
        for ref, meas, scale in (("pose_ref", "pose", 1e6), ("acc_ref", "acc", 1.0)):
            rms = []
            for axis in (1, 2, 3):
                r = data[:, col[f"{args.reference}.{ref}[{axis}]"]]
                m = data[:, col[f"{args.measured}.{meas}[{axis}]"]]
                e = r[:len(r) - shift] - m[shift:]
                rms.append(np.sqrt(np.mean(e**2)) * scale)
            out.append(" / ".join(f"{v:.3f}" for v in rms))
        print(f"shift {shift}: pose-error RMS X / Y / Z {out[0]} um, acc-error RMS {out[1]} m/s2")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
