"""Benchmarks 1 and 2: the paper loop (AISMC, random reference) under the ehst master, timed
per FMU, and the same loop as one in-process Python function with no FMI (the floor).

    python benchmarks/paper_loop.py --seconds 10
    python benchmarks/paper_loop.py --seconds 10 --clock wall
    python benchmarks/paper_loop.py --seconds 1 --profile 25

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
"""

from __future__ import annotations

import argparse
import cProfile
import os
import platform
import pstats
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

import ehst.cosim.master as master_module
from ehst.cosim import load_scenario, resolve_system, simulate
from ehst.cosim.instance import FmuInstance
from ehst.cosim.metrics import run_metrics

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper_random.toml"
H = 5e-4  # s, the scenario's step
CLOCKS = {"cpu": time.process_time, "wall": time.perf_counter}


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

    The stepping loop is timed from the first progress report (after step 1) to the last."""
    system = resolve_system(load_scenario(PAPER, [f"simulation.stop_time={seconds}"]))
    read = CLOCKS[clock]
    marks: list = []
    cpu_start = time.process_time()
    result = simulate(system, progress=lambda done, total: marks.append(read()))
    cpu = time.process_time() - cpu_start
    result.raise_for_failure()
    n = round(seconds / H)
    loop = (marks[-1] - marks[0]) * n / (n - 1)  # marks: after step 1 and after step n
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
    controller = SlidingModeController(params, SlidingModeGains(), adaptive=True,
                                       integral=True)
    stabilizer = PressureStabilizer(params, gain=None, bandwidth=5.0)
    plant = PlantModel(params)
    synthesis = synthesis_matrix(0.32)
    state = plant.initial_state()
    setup = clock() - started
    n = round(seconds / H)
    spent = defaultdict(float)
    errors = np.empty(n + 1)
    loop_start = clock()
    for k in range(n + 1):
        t = k * H
        c0 = clock()
        pose_ref, vel_ref, acc_ref, jerk_ref = reference.at(t)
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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated time (s)")
    parser.add_argument("--profile", type=int, default=0, metavar="N",
                        help="cProfile the ehst run; print the N top functions by own time")
    parser.add_argument("--clock", choices=tuple(CLOCKS), default="cpu",
                        help="clock of the per-FMU and per-block split (default: cpu)")
    parser.add_argument("--skip-floor", action="store_true")
    args = parser.parse_args(argv)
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
