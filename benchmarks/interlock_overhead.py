"""Benchmark (prints figures, asserts nothing): the interlocks' cost per communication step.

1. Per check, on the paper loop's plan (``scenarios/paper_random.toml``: 16 connections, 90
   connected scalars): ``Interlocks.check(k)`` called 20 000 times on the plan's value buffer
   (nothing trips), for (c) alone (no ``[interlocks]`` table: non-finite values on
   connections) and for (c) + a pose-error bound on 6 axes + a limit on the 8 actuator
   strokes. No FMU runs: this is the check's own cost.
2. Per step of ``simulate`` on the chain of 5 trivial test FMUs of
   ``benchmarks/master_overhead.py`` (20 000 steps, as 10 s at 0.5 ms), where the
   master's own cost is the largest share of a step: without any check (the interlocks
   replaced by a stub, as the master was before them), with (c) alone, and with (c) plus two
   limits. Each figure is the fastest of 5 runs (the machine is shared).

    python benchmarks/interlock_overhead.py
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

import numpy as np  # noqa: E402
from cosim_testkit import build_test_fmus, write_scenario  # noqa: E402
from master_overhead import SCENARIO as CHAIN  # noqa: E402

from ehst.cosim import resolve_system, simulate  # noqa: E402
from ehst.cosim import trip_hold as trip_hold_module  # noqa: E402
from ehst.cosim.interlocks import Interlocks  # noqa: E402
from ehst.cosim.plan import Plan  # noqa: E402
from ehst.scenario import load_scenario  # noqa: E402

STEPS = 20_000
PAPER = REPO / "scenarios" / "paper_random.toml"
CHAIN_LIMITS = """
[[interlocks.limit]]
variable = "g3.y"
max_abs = 1e12
[[interlocks.limit]]
variable = "src.y"
min = -1.0
"""


def per_check(limits: bool) -> tuple[float, int, int]:
    """Seconds per ``check(k)`` on the paper plan; (time, connection scalars, bounds).

    ``limits``: with the scenario's own ``[interlocks]`` (pose error, actuator stroke), else
    with them switched off (non-finite check alone)."""
    system = resolve_system(load_scenario(PAPER, [] if limits else ["interlocks.enabled=false"]))
    plan = Plan(system)
    checker = Interlocks(system, plan)
    plan.values[:] = 1e-4  # within every limit
    best = float("inf")
    for _ in range(5):
        started = time.perf_counter()
        for k in range(STEPS):
            checker.check(k)
        best = min(best, (time.perf_counter() - started) / STEPS)
    assert checker.trip is None
    return best, checker._nc, checker._n


class _NoInterlocks:
    """Stand-in for the master without interlocks: ``stop()`` asked as before."""

    trip = None
    watching = False

    def __init__(self, system, plan):
        pass

    def check(self, k):
        return None


def per_step(system, csv: Path, stub: bool) -> float:
    saved = trip_hold_module.Interlocks
    if stub:
        trip_hold_module.Interlocks = _NoInterlocks
    try:
        runs = [simulate(system, csv_path=csv) for _ in range(5)]
    finally:
        trip_hold_module.Interlocks = saved
    assert all(r.complete for r in runs)
    assert all(np.array_equal(r.rows, runs[0].rows) for r in runs)
    return min(r.wall_time for r in runs) / STEPS, runs[0].rows


def main() -> None:
    alone, n_conn, _ = per_check(limits=False)
    lab, _, n_bounds = per_check(limits=True)
    print(f"Interlocks.check on the paper plan ({n_conn} connection scalars), {STEPS} calls:")
    print(f"  (c) non-finite on connections:                 {1e6 * alone:6.2f} us/check")
    print(f"  (c) + pose error (6) + x_act stroke (8): {n_bounds:2d} bounds {1e6 * lab:6.2f} "
          "us/check")
    with tempfile.TemporaryDirectory() as tmp:
        fmus = build_test_fmus(Path(tmp))
        plain = resolve_system(load_scenario(write_scenario(Path(tmp), CHAIN, fmus)))
        limited = resolve_system(load_scenario(write_scenario(Path(tmp), CHAIN + CHAIN_LIMITS,
                                                              fmus, "limits.toml")))
        csv = Path(tmp) / "results.csv"
        base, rows_base = per_step(plain, csv, stub=True)
        c_only, rows_c = per_step(plain, csv, stub=False)
        both, rows_both = per_step(limited, csv, stub=False)
    identical = np.array_equal(rows_base, rows_c) and np.array_equal(rows_base, rows_both)
    print(f"simulate, 5 trivial FMUs, {STEPS} steps (fastest of 5):")
    print(f"  no interlocks (stub):            {1e6 * base:7.1f} us/step")
    print(f"  (c) alone:                       {1e6 * c_only:7.1f} us/step "
          f"(+{1e6 * (c_only - base):.1f})")
    print(f"  (c) + 2 limits:                  {1e6 * both:7.1f} us/step "
          f"(+{1e6 * (both - base):.1f})")
    print(f"  recorded rows identical in all three: {identical}")


if __name__ == "__main__":
    main()
