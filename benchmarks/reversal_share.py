"""Where the acceleration error of a run sits: near the velocity reversals, or elsewhere.

Reads a results.csv that recorded the reference acceleration, the scored acceleration and
the scored velocity (e.g. ``ehst run scenarios/lab_random.toml``, which records
``reference.acc_ref``, ``truth.acc`` and ``truth.vel``) and prints per axis X, Y, Z: the
acceleration-error RMS, the share of its energy within +-WINDOW of the axis's velocity
reversals (sign changes of the velocity), the share of time those windows cover, and the RMS
of the error outside them. Statistics from --start (default 0.5 s, after the fade-in).

    python benchmarks/reversal_share.py out/lab/aismc/results.csv
    python benchmarks/reversal_share.py out/lab_budget/ideal/results.csv --window 0.005
"""

from __future__ import annotations

import argparse
import sys

import numpy as np


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv")
    parser.add_argument("--acc", default="truth.acc")
    parser.add_argument("--vel", default="truth.vel")
    parser.add_argument("--reference", default="reference.acc_ref")
    parser.add_argument("--window", type=float, default=0.005, help="s, each side")
    parser.add_argument("--start", type=float, default=0.5, help="s")
    args = parser.parse_args(argv)
    print("command: python benchmarks/reversal_share.py " + " ".join(sys.argv[1:]))
    header = open(args.csv, encoding="utf-8").readline().strip().split(",")
    names = [f"{p}[{i}]" for p in (args.reference, args.acc, args.vel) for i in (1, 2, 3)]
    missing = [n for n in names if n not in header]
    if missing:
        sys.exit(f"reversal_share: {args.csv}: no column {missing[0]}")
    data = np.loadtxt(args.csv, delimiter=",", skiprows=1,
                      usecols=[header.index("time")] + [header.index(n) for n in names])
    t = data[:, 0]
    h = float(np.median(np.diff(t)))
    half = int(round(args.window / h))
    keep = t >= args.start
    print(f"{args.csv}: {keep.sum()} rows from {args.start:g} s, "
          f"windows +-{args.window * 1e3:g} ms")
    print("| axis | acc-error RMS m/s2 | energy near reversals | time near reversals | "
          "RMS elsewhere m/s2 | reversals |")
    print("| --- | --- | --- | --- | --- | --- |")
    for axis, name in enumerate("XYZ"):
        error = data[:, 1 + axis] - data[:, 4 + axis]
        vel = data[:, 7 + axis]
        flips = np.flatnonzero(np.signbit(vel[1:]) != np.signbit(vel[:-1])) + 1
        near = np.zeros(len(t), dtype=bool)
        for k in flips:
            near[max(k - half, 0):k + half + 1] = True
        e, n = error[keep], near[keep]
        energy = np.sum(e**2)
        print(f"| {name} | {np.sqrt(np.mean(e**2)):.4f} | {np.sum(e[n]**2) / energy:.1%} | "
              f"{n.mean():.1%} | {np.sqrt(np.mean(e[~n]**2)):.4f} | "
              f"{int(np.sum(flips >= np.argmax(keep)))} |")


if __name__ == "__main__":
    main()
