"""Benchmarks 1 and 2: the paper loop (AISMC, random reference) under the ehst master, timed
per FMU, and the same loop as one in-process Python function with no FMI (the floor).

    python benchmarks/paper_loop.py --seconds 10
    python benchmarks/paper_loop.py --seconds 10 --clock wall
    python benchmarks/paper_loop.py --seconds 1 --profile 25
    python benchmarks/paper_loop.py --json --repeat 3 [--fixed] [--compare]

Benchmark 1 runs ``scenarios/paper_random.toml`` (stop time ``--seconds``, step 0.5 ms) through
``ehst.cosim.simulate`` twice. The run-time and overhead figures come from the first run, as
``ehst run`` makes it, timed as a whole and from its first to its last progress report (the
stepping loop). The second run wraps every fmi2GetReal / fmi2SetReal / fmi2DoStep of the hot
loop in a pair of clock reads (16 calls per step; the difference of the two runs is printed):
time inside each FMU = the sum over its calls; master overhead = the rest of the loop (its
setup is shorter: the FMUs' modules and kernels are already loaded). Benchmark 2 calls the
same physics/control objects the FMUs wrap (PlantModel.step/outputs, ReferenceSignal.at,
SlidingModeController.update, synthesis/decomposition matrices, PressureStabilizer.offsets)
in the master's gauss-seidel order, and checks that both give the same pose error.
Real-time factor here = wall time / simulated time (below 1 is faster than real time); the
CPU real-time factor (process CPU time / simulated time) is printed beside it, because on a
shared machine it is what a quiet machine's wall figure would be. ``--clock cpu`` (the default)
times the per-FMU calls and the floor's blocks with the process CPU clock, ``--clock wall``
with perf_counter. The load average is printed before and after.

``--json`` prints one JSON object instead, all measured in this one invocation, each
measurement repeated ``--repeat`` times in turn (run, floor, run, floor, ...; medians and
every sample kept): the whole-process wall and CPU time (user + system, from ``wait4``) of an
``ehst run`` subprocess of the paper scenario as a user starts it (the console script, fresh
output folder), the floor's wall and CPU time (setup + loop, after a short warm-up run
that loads its kernels, with no clock read in its loop), their ratios, and the floor's
per-block split from a second floor run timed per block with perf_counter (less the cost of
one clock read per block interval, measured; process_time, a system call, would add 2 us to
every block); ``--fixed`` adds the
same ``ehst run`` stopped at 0.01 s (the fixed cost), ``--compare`` an ``ehst compare`` of the
four sliding-mode controllers with ``--jobs 2``. The load average is recorded with each sample.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import math
import os
import platform
import pstats
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

import ehst.cosim.master as master_module
from ehst.analysis.metrics import run_metrics
from ehst.cosim import resolve_system, simulate
from ehst.cosim.instance import FmuInstance
from ehst.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper_random.toml"
H = 5e-4  # s, the scenario's step
CLOCKS = {"cpu": time.process_time, "wall": time.perf_counter, "none": lambda: 0.0}
#: block intervals of the floor's loop per block (each holds about one clock read)
CLOCK_READS = {"reference": 1, "plant": 2, "mapping": 2, "controller": 1, "stabilizer": 1}


def clock_read_cost(clock: str, n: int = 200_000) -> float:
    """Seconds one read of ``clock`` takes (min of 5 x n reads): process_time is a system
    call (about 2 us here), perf_counter is not (about 0.06 us)."""
    read = CLOCKS[clock]
    best = math.inf
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(n):
            read()
        best = min(best, (time.perf_counter() - start) / n)
    return best


class _TimedInstance(FmuInstance):
    """An FmuInstance whose hot-loop entry points add their wall time to ``SPENT[name]``."""

    SPENT: dict = defaultdict(float)
    CALLS: dict = defaultdict(int)
    SPAN: list = [float("inf"), 0.0]  # first call start, last call end (s, CLOCK)
    CLOCK = time.perf_counter

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        for attr in ("get_real", "set_real", "do_step"):
            setattr(self, attr, self._timed(getattr(self, attr), self.name))

    @classmethod
    def _timed(cls, function, name):
        clock, spent, calls, span = cls.CLOCK, cls.SPENT, cls.CALLS, cls.SPAN

        def call(*args):
            start = clock()
            status = function(*args)
            end = clock()
            spent[name] += end - start
            calls[name] += 1
            span[0] = min(span[0], start)
            span[1] = end
            return status
        return call


def benchmark_plain(seconds: float, clock: str = "cpu") -> dict:
    """Benchmark 1 without the per-call clocks: the run as ``ehst run`` makes it.

    The stepping loop is timed from the first progress report (before step 1) to the last."""
    system = resolve_system(load_scenario(PAPER, [f"simulation.stop_time={seconds}"]))
    read = CLOCKS[clock]
    marks: list = []
    cpu_start = time.process_time()
    result = simulate(system, progress=lambda done, total: marks.append(read()))
    cpu = time.process_time() - cpu_start
    result.raise_for_failure()
    loop = marks[-1] - marks[0]  # marks: before step 1 and after step n
    total = result.wall_time if clock == "wall" else cpu
    return {"wall": result.wall_time, "cpu": cpu, "total": total, "loop": loop}


def benchmark_fmus(seconds: float, profile: int = 0, clock: str = "cpu") -> dict:
    """Benchmark 1: time of the ehst run, per FMU and the master's own share (``clock``)."""
    system = resolve_system(load_scenario(PAPER, [f"simulation.stop_time={seconds}"]))
    plain = master_module.FmuInstance
    master_module.FmuInstance = _TimedInstance
    _TimedInstance.SPENT.clear()
    _TimedInstance.CALLS.clear()
    _TimedInstance.SPAN[:] = [float("inf"), 0.0]
    _TimedInstance.CLOCK = CLOCKS[clock]
    profiler = cProfile.Profile() if profile else None
    try:
        if profiler:
            profiler.enable()
        cpu_start = time.process_time()
        result = simulate(system)
        cpu = time.process_time() - cpu_start
        if profiler:
            profiler.disable()
    finally:
        master_module.FmuInstance = plain
    result.raise_for_failure()
    if profiler:
        pstats.Stats(profiler).sort_stats("tottime").print_stats(profile)
    inside = dict(_TimedInstance.SPENT)
    metrics = run_metrics(result, system.scenario.metrics)
    loop = _TimedInstance.SPAN[1] - _TimedInstance.SPAN[0]
    total = result.wall_time if clock == "wall" else cpu
    return {"wall": result.wall_time, "cpu": cpu, "total": total, "loop": loop,
            "inside": inside,
            "calls": dict(_TimedInstance.CALLS),
            "pose_error_x_rms": metrics["pose_error"]["X"]["rms"]}


def benchmark_floor(seconds: float, clock: str = "cpu") -> dict:
    """Benchmark 2: the same loop as plain Python calls (no FMI), timed per block."""
    from ehst.control.pressure_stabilizer import PressureStabilizer
    from ehst.control.reference import ReferenceParameters, ReferenceSignal
    from ehst.control.sliding_mode import SlidingModeController, SlidingModeGains
    from ehst.physics.kinematics import PAPER_DECOMPOSITION, synthesis_matrix
    from ehst.physics.parameters import PlantParameters
    from ehst.physics.plant import PlantModel

    params = PlantParameters()
    clock = CLOCKS[clock]
    wall_start, cpu_start = time.perf_counter(), time.process_time()
    started = clock()
    reference = ReferenceSignal(ReferenceParameters(signal="random", dofs=("X", "Y", "Z"),
                                                    rms=0.000881, f_min=0.1, f_max=10.0,
                                                    duration=10.0))
    if hasattr(reference, "tabulate"):  # (absent before the table; kept for before/after)
        reference.tabulate(H)  # as the Reference FMU does at its first step
    controller = SlidingModeController(params, SlidingModeGains(), adaptive=True,
                                       integral=True)
    stabilizer = PressureStabilizer(params, gain=None, bandwidth=5.0)
    plant = PlantModel(params)
    synthesis = synthesis_matrix(0.32)
    state = plant.initial_state()
    rows = np.zeros((4, 6))  # the reference's pose, vel, acc, jerk rows, as the FMU's ports
    pose_ref, vel_ref, acc_ref, jerk_ref = rows
    setup = clock() - started
    n = round(seconds / H)
    spent = defaultdict(float)
    errors = np.empty(n + 1)
    loop_start = clock()
    for k in range(n + 1):
        t = k * H
        c0 = clock()
        reference.into(t, rows)  # as the Reference FMU writes its ports
        c1 = clock()
        out = plant.outputs(state)
        c2 = clock()
        pose, vel, acc = synthesis @ out.x_act, synthesis @ out.v_act, synthesis @ out.a_act
        c3 = clock()
        u_dof = controller.update(H, pose_ref, vel_ref, acc_ref, jerk_ref, pose, vel, acc)
        c4 = clock()
        u_act = PAPER_DECOMPOSITION @ u_dof
        c5 = clock()
        offsets = stabilizer.offsets(out.f_act)
        c6 = clock()
        errors[k] = pose_ref[0] - pose[0]
        if k == n:
            break
        state = plant.step(state, u_act + offsets, H, None)
        c7 = clock()
        spent["reference"] += c1 - c0
        spent["plant"] += (c2 - c1) + (c7 - c6)
        spent["mapping"] += (c3 - c2) + (c5 - c4)
        spent["controller"] += c4 - c3
        spent["stabilizer"] += c6 - c5
    loop = clock() - loop_start
    return {"wall": time.perf_counter() - wall_start, "cpu": time.process_time() - cpu_start,
            "total": setup + loop, "setup": setup, "loop": loop, "inside": dict(spent),
            "pose_error_x_rms": float(np.sqrt(np.mean(errors ** 2)))}


def _ehst() -> list[str]:
    """How a user starts ehst: the console script next to this interpreter, or ``-m``."""
    script = Path(sys.executable).with_name("ehst")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "ehst.cli"]


def _load() -> list[float]:
    return [round(v, 2) for v in os.getloadavg()]


def timed_process(argv: list[str]) -> dict:
    """Wall and CPU time (user + system, s) of one child process run to its end."""
    started = time.perf_counter()
    child = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - started
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{' '.join(argv)} failed:\n{child.stderr.read().decode()}")
    child.stderr.close()
    return {"wall_s": wall, "cpu_s": usage.ru_utime + usage.ru_stime,
            "peak_rss_mb": usage.ru_maxrss / 1024, "load": _load()}


def ehst_run(seconds: float | None) -> dict:
    """``ehst run scenarios/paper_random.toml`` (stopped at ``seconds`` if given)."""
    with tempfile.TemporaryDirectory() as out:
        argv = _ehst() + ["run", str(PAPER), "--out", out]
        if seconds is not None:
            argv += ["--set", f"simulation.stop_time={seconds}"]
        return timed_process(argv)


def ehst_compare(jobs: int = 2) -> dict:
    """``ehst compare`` of the paper scenario's four sliding-mode controllers."""
    with tempfile.TemporaryDirectory() as out:
        return timed_process(_ehst() + ["compare", str(PAPER), "--controllers",
                                        "smc,asmc,ismc,aismc", "--jobs", str(jobs),
                                        "--out", out])


def _summary(samples: list[dict]) -> dict:
    return {"wall_s": statistics.median(s["wall_s"] for s in samples),
            "cpu_s": statistics.median(s["cpu_s"] for s in samples), "samples": samples}


def measure_json(seconds: float, repeat: int, fixed: bool, compare: bool) -> dict:
    """Everything of ``--json`` (see the module docstring), measured side by side."""
    benchmark_floor(0.05, "cpu")  # warm-up: the floor's kernels loaded from numba's cache
    read_cost = clock_read_cost("wall")
    runs, floors, fixes, compares = [], [], [], []
    for _ in range(repeat):
        runs.append(ehst_run(None if seconds == 10.0 else seconds))
        load = _load()
        # the floor's time without clock reads in its loop (8 process_time reads per step
        # cost 16 us, 11 % of the floor); its split from a second run timed per block with
        # perf_counter, less one read per block interval
        floor = benchmark_floor(seconds, "none")
        split = benchmark_floor(seconds, "wall")
        steps = round(seconds / H)
        blocks = {name: spent - CLOCK_READS[name] * steps * read_cost
                  for name, spent in split["inside"].items()}
        floors.append({"wall_s": floor["wall"], "cpu_s": floor["cpu"], "load": load,
                       "blocks_wall_s": blocks,
                       "split_run_wall_s": split["wall"] - 8 * steps * read_cost})
        if fixed:
            fixes.append(ehst_run(0.01))
        if compare:
            compares.append(ehst_compare())
    run, floor = _summary(runs), _summary(floors)
    blocks = {name: statistics.median(f["blocks_wall_s"][name] for f in floors)
              for name in floors[0]["blocks_wall_s"]}
    split_total = statistics.median(f["split_run_wall_s"] for f in floors)
    out = {"command": "python benchmarks/paper_loop.py " + " ".join(sys.argv[1:]),
           "machine": f"{platform.node()}, {os.cpu_count()} cpus, Python "
                      f"{platform.python_version()}",
           "seconds_simulated": seconds, "repeat": repeat,
           "ehst_run": run, "floor": floor,
           "ratio_wall": run["wall_s"] / floor["wall_s"],
           "ratio_cpu": run["cpu_s"] / floor["cpu_s"],
           "clock_read_s": read_cost,
           "floor_split_wall": {name: {"s": v, "share": v / split_total}
                                for name, v in sorted(blocks.items(), key=lambda kv: -kv[1])}}
    if fixed:
        out["fixed_cost"] = _summary(fixes)
        out["fixed_over_floor_wall"] = out["fixed_cost"]["wall_s"] / floor["wall_s"]
        out["fixed_over_floor_cpu"] = out["fixed_cost"]["cpu_s"] / floor["cpu_s"]
    if compare:
        out["compare_jobs_2"] = _summary(compares)
        out["compare_over_run_wall"] = out["compare_jobs_2"]["wall_s"] / run["wall_s"]
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated time (s)")
    parser.add_argument("--profile", type=int, default=0, metavar="N",
                        help="cProfile the ehst run; print the N top functions by own time")
    parser.add_argument("--clock", choices=tuple(CLOCKS), default="cpu",
                        help="clock of the per-FMU and per-block split (default: cpu)")
    parser.add_argument("--skip-floor", action="store_true")
    parser.add_argument("--json", action="store_true",
                        help="one JSON object: ehst run subprocess vs floor (see the docstring)")
    parser.add_argument("--repeat", type=int, default=3, help="samples of each (--json)")
    parser.add_argument("--fixed", action="store_true", help="add the 0.01-s run (--json)")
    parser.add_argument("--compare", action="store_true",
                        help="add ehst compare --jobs 2 of four controllers (--json)")
    args = parser.parse_args(argv)
    if args.json:
        print(json.dumps(measure_json(args.seconds, args.repeat, args.fixed, args.compare),
                         indent=1))
        return 0
    n = round(args.seconds / H)
    print(f"machine: {platform.node()} {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}, {os.cpu_count()} cpus; load average "
          f"{' '.join(f'{v:.2f}' for v in os.getloadavg())}; split by {args.clock} time")
    run = benchmark_plain(args.seconds, args.clock)
    print(f"\n[1] ehst master, {args.seconds:g} s simulated at h = {H * 1e3:g} ms ({n} steps)")
    print(f"    wall {run['wall']:.2f} s, real-time factor (wall/simulated) "
          f"{run['wall'] / args.seconds:.3f}; CPU {run['cpu']:.2f} s, CPU real-time factor "
          f"{run['cpu'] / args.seconds:.3f}; stepping loop {run['loop']:.2f} s "
          f"({1e6 * run['loop'] / n:.1f} us/step, {args.clock})")
    fmu = benchmark_fmus(args.seconds, args.profile, args.clock)
    inside = sum(fmu["inside"].values())
    total = fmu["total"]
    print(f"    split (a second run, every FMI call between two {args.clock} clock reads: "
          f"{args.clock} {total:.2f} s, {1e6 * (total - run['total']) / n:+.1f} us/step "
          "of clock reads):")
    for name, spent in sorted(fmu["inside"].items(), key=lambda kv: -kv[1]):
        print(f"    inside {name:<11} {spent:8.2f} s  {100 * spent / total:5.1f} %  "
              f"({fmu['calls'][name]} calls, {1e6 * spent / fmu['calls'][name]:.1f} us/call)")
    print(f"    master in loop {fmu['loop'] - inside:8.2f} s  "
          f"{100 * (fmu['loop'] - inside) / total:5.1f} %  "
          f"({1e6 * (fmu['loop'] - inside) / n:.1f} us/step)")
    print(f"    setup          {total - fmu['loop']:8.2f} s  "
          f"{100 * (total - fmu['loop']) / total:5.1f} %  (extract, instantiate, "
          "initialize, first propagation; free)")
    print(f"    pose error X RMS {fmu['pose_error_x_rms']:.6e} m")
    if args.skip_floor:
        return 0
    floor = benchmark_floor(args.seconds, args.clock)
    print(f"\n[2] in-process floor (no FMI), {args.seconds:g} s simulated")
    print(f"    wall {floor['wall']:.2f} s, real-time factor {floor['wall'] / args.seconds:.3f}; "
          f"CPU {floor['cpu']:.2f} s, CPU real-time factor {floor['cpu'] / args.seconds:.3f} "
          f"(setup {floor['setup']:.2f} s)")
    for name, spent in sorted(floor["inside"].items(), key=lambda kv: -kv[1]):
        print(f"    {name:<11} {spent:8.2f} s  {100 * spent / floor['total']:5.1f} %")
    print(f"    loop glue {floor['loop'] - sum(floor['inside'].values()):8.2f} s")
    print(f"    pose error X RMS {floor['pose_error_x_rms']:.6e} m "
          f"(ehst: {fmu['pose_error_x_rms']:.6e} m)")
    print(f"\n    FMI + master overhead over the floor ({args.clock} time, the run without "
          f"clock reads): stepping loop {100 * (run['loop'] / floor['loop'] - 1):.1f} %, "
          f"whole run {100 * (run['total'] / floor['total'] - 1):.1f} % (target <= 30 %)")
    print(f"    load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
