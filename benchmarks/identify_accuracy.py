"""Accuracy of the identification on recorded tests of plants with known parameters.

For each plant of tests/identify/test_identify_estimates.py (lab_random's with a weaker
valve, more leakage and a wider dead band; a stiff light one; a soft heavy one): a 4 s
closed-loop random test with the lab's sensor noise and quantisation and a noisy pressure
reading (tests/identify/identify_kit.py), identified from the paper's table. Prints per
parameter the relative error of the closed-form start and of the refined estimate, and the
refined estimate's 95 % half-width, in %.

    python benchmarks/identify_accuracy.py [--duration 4]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "identify"))

from identify_kit import recorded_test  # noqa: E402
from test_identify_estimates import GAINS, PLANTS  # noqa: E402

from ehst.identify.data import RecordedTest  # noqa: E402
from ehst.identify.identification import identify  # noqa: E402
from ehst.identify.parameters import DEFAULT_PARAMETERS  # noqa: E402
from ehst.physics.parameters import PlantParameters  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4.0)
    args = parser.parse_args(argv)
    print(f"{'plant':6} {'parameter':20} {'start %':>8} {'refined %':>9} {'+-95 %':>7}")
    for name, values in PLANTS.items():
        truth = PlantParameters(**values)
        record = recorded_test(truth, duration=args.duration, seed=len(name), gain=GAINS[name])
        test = RecordedTest(name, record["time"], {k: record[k] for k in
                                                   ("i_valve", "x_act", "a_act", "p_load")})
        result = identify(test, PlantParameters(), DEFAULT_PARAMETERS)
        for parameter, entry in result["parameters"].items():
            true = getattr(truth, parameter)
            low, high = entry["interval95"]
            print(f"{name:6} {parameter:20} {100 * (entry['closed_form'] / true - 1):+8.2f} "
                  f"{100 * (entry['estimate'] / true - 1):+9.2f} "
                  f"{100 * (high - low) / 2 / entry['estimate']:7.2f}")
    print("python benchmarks/identify_accuracy.py " + " ".join(argv or sys.argv[1:]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
