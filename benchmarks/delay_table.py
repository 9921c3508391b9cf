"""Tracking error against the loop's round-trip delay, with and without delay compensation.

The in-process loop of ``tune_loop.py`` (nonlinear plant, holding current, pressure
stabilizer, the paper's random test on X, Y, Z) with D steps of 0.5 ms between the
measurement and the valves. "uncompensated": the controller is not told (loop_delay_steps
= 0, identification off); "compensated": loop_delay_steps = D (identification off);
"identified": not told, identification on. A run whose pose error passes 5 mm (or
goes non-finite) is reported as diverged at that time.

    python benchmarks/delay_table.py --seconds 2
    python benchmarks/delay_table.py --seconds 2 --modes identified -- aismc
"""

from __future__ import annotations

import argparse
import sys

from tune_loop import run_loop

from ehst.control.sliding_mode import SlidingModeGains
from ehst.physics.parameters import PlantParameters

MODES = {"uncompensated": (False, False), "compensated": (True, False),
         "identified": (False, True)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("controllers", nargs="*", default=["three_state", "smc", "aismc"])
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--delays", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--modes", nargs="+", default=["uncompensated", "compensated"],
                        choices=sorted(MODES))
    parser.add_argument("--fast", action="store_true", help="small-angle plant geometry")
    parser.add_argument("--friction", action="store_true",
                        help="friction feedforward on (sliding modes)")
    args = parser.parse_args(argv)
    gains = SlidingModeGains(friction_compensation=args.friction)
    params = PlantParameters()
    print(f"command: python benchmarks/delay_table.py {' '.join(argv or sys.argv[1:])}")
    print("| controller | delay, steps | mode | pose-error RMS X / Y / Z, um | "
          "acc-error RMS X / Y / Z, m/s2 | delay in use at the end |")
    print("| --- | ---: | --- | --- | --- | ---: |")
    for name in args.controllers:
        for delay in args.delays:
            for mode in args.modes:
                compensate, identify = MODES[mode]
                try:
                    r = run_loop(name, gains, params, args.seconds, args.fast, True,
                                 delay=delay, compensate=compensate, identify=identify)
                except RuntimeError as error:
                    text = str(error).split("diverged ")[-1]
                    print(f"| {name} | {delay} | {mode} | diverged {text} | | |")
                    continue
                pose = " / ".join(f"{v * 1e3:.2f}" for v in r["pose_rms_mm"])
                acc = " / ".join(f"{v:.3f}" for v in r["acc_rms"])
                print(f"| {name} | {delay} | {mode} | {pose} | {acc} | {r['delay_final']} |")
                sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
