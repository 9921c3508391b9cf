"""Wall time of ``ehst identify`` on 10 s of data at 0.5 ms for the default parameters.

The record: the closed-loop random test of tests/identify/identify_kit.py on the plant of
scenarios/lab_identify.toml (lab_random's plant with a weaker valve, more leakage and a
wider dead band), with the lab's sensor noise and quantisation and a noisy pressure
reading: 20001 rows of i_valve, x_act, a_act, p_load. The command is timed as a user runs
it (a fresh process: imports and the numba kernels loaded from their cache included), from
the paper's table (scenarios/paper_random.toml); it prints the wall time of each repeat, the
identification's own share (identification.json's ``wall_time_s``) and the largest relative
error of the estimates. Target: at most 60 s on the 2-core machine.

    python benchmarks/identify_cost.py [--repeats 2] [--duration 10]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "identify"))

from identify_kit import recorded_test, write_csv  # noqa: E402

from ehst.physics.parameters import PlantParameters  # noqa: E402

REAL = {"bulk_modulus": 6.3e8, "payload_mass": 1100.0, "viscous_damping": 2600.0,
        "coulomb_friction": 195.0, "stribeck_friction": 130.0, "rated_flow": 0.006,
        "leakage_coefficient": 3e-12, "dead_zone": 0.008}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--duration", type=float, default=10.0, help="record length (s)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        data = write_csv(Path(tmp) / "lab.csv",
                         recorded_test(PlantParameters(**REAL), duration=args.duration))
        command = [sys.executable, "-m", "ehst.cli", "identify", str(data), "--scenario",
                   str(REPO / "scenarios" / "paper_random.toml")]
        print("command: ehst identify lab.csv --scenario scenarios/paper_random.toml "
              f"--out DIR  ({args.duration:g} s at 0.5 ms, default parameters)")
        for k in range(args.repeats):
            out = Path(tmp) / f"out{k}"
            began = time.perf_counter()
            subprocess.run([*command, "--out", str(out)], check=True, capture_output=True)
            wall = time.perf_counter() - began
            result = json.loads((out / "identification.json").read_text())
            worst = max(abs(e["estimate"] / REAL[n] - 1.0)
                        for n, e in result["parameters"].items())
            print(f"repeat {k + 1}: wall {wall:.1f} s (identification {result['wall_time_s']:.1f}"
                  f" s, {result['evaluations']} fit evaluations); worst estimate error "
                  f"{100 * worst:.2f} %")
    print("python benchmarks/identify_cost.py " + " ".join(argv or sys.argv[1:]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
