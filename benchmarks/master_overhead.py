"""Benchmark (prints figures, asserts nothing): the master's own cost per communication step.

A chain of trivial test FMUs (counter -> gain -> gain -> delay -> gain) runs 20,000 steps, as a
10 s run at 0.5 ms. Compared:

1. ``simulate`` (the master: merged getReal/setReal on value-reference arrays, status checks,
   recording every step into memory and CSV);
2. the same FMI calls through raw ctypes in a bare loop (no status check, no recording): what
   the FMUs themselves cost;
3. the same calls through fmpy's list-based API (``fmu.getReal([...])``), for reference.

The master overhead per step is (1) - (2); each is the fastest of 3 runs.

    python benchmarks/master_overhead.py
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))  # cosim_testkit: the test FMUs

from cosim_testkit import build_test_fmus, write_scenario  # noqa: E402

from ehst.cosim import resolve_system, simulate  # noqa: E402
from ehst.cosim.instance import FmuInstance  # noqa: E402
from ehst.cosim.plan import Plan  # noqa: E402
from ehst.scenario import load_scenario  # noqa: E402

STEPS = 20_000
SCENARIO = """
[simulation]
stop_time = 10.0
step_size = 0.0005
[components.src]
fmu = "{CosimCounter}"
[components.g1]
fmu = "{CosimGain}"
[components.g2]
fmu = "{CosimGain}"
[components.d]
fmu = "{CosimDelay}"
[components.g3]
fmu = "{CosimGain}"
[[connections]]
from = "src.y"
to = "g1.u"
[[connections]]
from = "g1.y"
to = "g2.u"
[[connections]]
from = "g2.y"
to = "d.u"
[[connections]]
from = "d.y"
to = "g3.u"
[record]
variables = ["src.y", "g1.y", "g2.y", "d.y", "g3.y"]
"""


def bare_loop(system, api: str) -> float:
    """Seconds per step of the master's FMI calls alone (``api``: 'ctypes' or 'fmpy')."""
    from fmpy import extract

    plan = Plan(system)
    work = tempfile.mkdtemp()
    instances = []
    try:
        for i, comp in enumerate(system.components):
            unzipped = extract(str(comp.interface.path), unzipdir=f"{work}/{i}")
            instances.append(FmuInstance(i, comp.name, comp.interface, unzipped, []))
        plan.bind(instances)
        for inst in instances:
            inst.instantiate()
            inst.fmu.setupExperiment(startTime=0.0)
            inst.fmu.enterInitializationMode()
            inst.fmu.exitInitializationMode()
        calls = [call for call, _, _ in plan.propagate]
        fmpy_calls = []
        for c, vr, kind in plan.order:
            fmu = instances[c].fmu
            if kind == "out":
                fmpy_calls.append(lambda f=fmu, v=[vr]: f.getReal(v))
            else:
                fmpy_calls.append(lambda f=fmu, v=[vr]: f.setReal(v, [1.0]))
        steps = [(inst.do_step, inst.handle) for inst in instances]
        fmus = [inst.fmu for inst in instances]
        h = 0.0005
        started = time.perf_counter()
        for k in range(STEPS):
            if api == "ctypes":
                for call in calls:
                    call()
                for do_step, handle in steps:
                    do_step(handle, k * h, h, 1)
            else:
                for call in fmpy_calls:
                    call()
                for fmu in fmus:
                    fmu.doStep(k * h, h)
        return (time.perf_counter() - started) / STEPS
    finally:
        for inst in instances:
            inst.free()


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        fmus = build_test_fmus(Path(tmp))
        system = resolve_system(load_scenario(write_scenario(Path(tmp), SCENARIO, fmus)))
        runs = [simulate(system, csv_path=Path(tmp) / "results.csv") for _ in range(3)]
        result = runs[-1]
        master = min(r.wall_time for r in runs) / STEPS  # min of 3: the machine is shared
        raw = min(bare_loop(system, "ctypes") for _ in range(3))
        fmpy_api = bare_loop(system, "fmpy")
    n_fmus = len(system.components)
    merged = len(_merged_calls(system))
    print(f"{n_fmus} trivial FMUs, {STEPS} steps; per step: {merged} get/set calls "
          f"+ {n_fmus} doStep")
    print(f"  master (simulate, recording 5 columns to CSV): {1e6 * master:8.1f} us/step")
    print(f"  bare raw-ctypes FMI calls (the FMUs' own cost): {1e6 * raw:8.1f} us/step")
    print(f"  bare fmpy list API, unmerged calls:              {1e6 * fmpy_api:8.1f} us/step")
    print(f"  master overhead:                                 {1e6 * (master - raw):8.1f} "
          f"us/step ({100 * (master - raw) / master:.0f} % of the step)")
    print(f"  result rows: {len(result.rows)}, first/last y: {result.rows[0, 1]:g} / "
          f"{result.rows[-1, 1]:g}; check {np.isclose(result.rows[-1, 1], STEPS)}")


def _merged_calls(system):
    plan = Plan(system)
    nodes, runs = plan.order, []
    for node in nodes:
        if not runs or (runs[-1].component, runs[-1].kind) != (node.component, node.kind):
            runs.append(node)
    return runs


if __name__ == "__main__":
    main()
