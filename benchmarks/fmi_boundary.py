"""Benchmark 1b: one step of the paper loop at the FMI boundary, call by call.

    python benchmarks/fmi_boundary.py --steps 6000

Runs ``scenarios/paper_random.toml`` with the master's own plan and FMU instances (the same
merged fmi2GetReal/fmi2SetReal calls and fmi2DoStep as ``ehst.cosim.simulate``, without the
recorder) and, per call of a step, prints the median wall time of:

* outer: the master's call (ctypes, pythonfmu's C++ export, the Python slave);
* inner: the slave's own Python method (``get_real``/``set_real``/``do_step`` of the
  ``EhstSlave`` object that pythonfmu created in this interpreter, wrapped by a clock pair).

outer - inner is the boundary: ctypes and pythonfmu 0.7's C++, which builds a Python list of
the value references (and one of the values) on every call and calls the slave method by
name. The last table gives that boundary alone, per call, with the slave's methods replaced by
ones that do nothing (for the value counts of the loop's calls). Medians of wall time: robust
to the other processes of a shared machine (a preempted call is an outlier), unlike sums.
"""

from __future__ import annotations

import argparse
import gc
import os
import shutil
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
from fmpy import extract

from ehst.cosim import resolve_system
from ehst.cosim.instance import FmuInstance
from ehst.cosim.plan import Plan
from ehst.cosim.stepping import initialize
from ehst.process import exit_without_teardown
from ehst.scenario import load_scenario

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper_random.toml"
H = 5e-4  # s
clock = time.perf_counter_ns


def _setup(workdir: str):
    system = resolve_system(load_scenario(PAPER))
    plan = Plan(system)
    instances, messages = [], []
    for i, comp in enumerate(system.components):
        folder = extract(str(comp.interface.path), unzipdir=f"{workdir}/{i}")
        instances.append(FmuInstance(i, comp.name, comp.interface, folder, messages))
    plan.bind(instances)
    initialize(system, instances, plan, 0.0, 10.0, messages)
    return system, plan, instances


def _slaves() -> dict:
    """The EhstSlave objects pythonfmu made in this interpreter, by instance name."""
    return {o.instance_name: o for o in gc.get_objects()
            if hasattr(o, "_real_slots") and hasattr(o, "instance_name")}


def _wrap(slaves: dict, samples: dict) -> None:
    for name, slave in slaves.items():
        for method in ("get_real", "set_real", "do_step"):
            function, spent = getattr(slave, method), samples[(name, method)]

            def timed(*args, function=function, spent=spent):
                start = clock()
                result = function(*args)
                spent.append(clock() - start)
                return result
            setattr(slave, method, timed)  # pythonfmu looks the method up by name


def _loop(plan, instances, names, steps: int, k0: int = 0) -> dict:
    calls = [(call, names[index], fname) for call, index, fname in plan.propagate]
    steppers = [(inst.do_step, inst.handle, inst.name) for inst in instances]
    outer = defaultdict(list)
    for k in range(k0, k0 + steps):
        for j, (call, name, fname) in enumerate(calls):
            start = clock()
            status = call()
            outer[(j, name, fname)].append(clock() - start)
            assert status <= 1, (name, fname, status)
        for j, (do_step, handle, name) in enumerate(steppers):
            start = clock()
            status = do_step(handle, k * H, H, 1)
            outer[(100 + j, name, "fmi2DoStep")].append(clock() - start)
            assert status <= 1, (name, status)
    return outer


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=6000)
    args = parser.parse_args(argv)
    print(f"load average {' '.join(f'{v:.2f}' for v in os.getloadavg())}; {args.steps} steps")
    workdir = tempfile.mkdtemp(prefix="ehst_boundary_")
    try:
        system, plan, instances = _setup(workdir)
        names = [c.name for c in system.components]
        slaves = _slaves()
        inner = defaultdict(list)
        _wrap(slaves, inner)
        cpu = time.process_time()
        outer = _loop(plan, instances, names, args.steps)
        cpu = time.process_time() - cpu
        counts = defaultdict(int)
        for (_, name, fname) in outer:
            counts[(name, {"fmi2GetReal": "get_real", "fmi2SetReal": "set_real",
                           "fmi2DoStep": "do_step"}[fname])] += 1
        print(f"CPU {1e6 * cpu / args.steps:.1f} us/step (with the clock reads)\n")
        print(f"{'call':<24} {'n':>3} {'outer':>8} {'inner':>8} {'boundary':>9}  (us, median)")
        n_values = {}
        total_outer = total_inner = 0.0
        for key in sorted(outer):
            _, name, fname = key
            method = {"fmi2GetReal": "get_real", "fmi2SetReal": "set_real",
                      "fmi2DoStep": "do_step"}[fname]
            o = float(np.median(outer[key])) / 1e3
            # the slave's samples of this method, split evenly over its calls per step
            mine = np.array(inner[(name, method)]).reshape(args.steps, -1)
            position = [k for k in sorted(outer) if k[1] == name and k[2] == fname].index(key)
            i = float(np.median(mine[:, position])) / 1e3
            n = _call_size(plan, names, key)
            n_values[key] = n
            total_outer += o
            total_inner += i
            print(f"{name + ' ' + fname[4:]:<24} {n:>3} {o:8.2f} {i:8.2f} {o - i:9.2f}")
        print(f"{'sum per step':<28} {total_outer:8.1f} {total_inner:8.1f} "
              f"{total_outer - total_inner:9.1f}")
        print("\nthe boundary alone (slave methods that do nothing), per call:")
        for slave in slaves.values():
            zeros: dict = {}
            slave.get_real = lambda vrs, zeros=zeros: zeros.get(len(vrs)) or zeros.setdefault(
                len(vrs), [0.0] * len(vrs))
            slave.set_real = lambda vrs, values: None
            slave.do_step = lambda t, h: True
        empty = _loop(plan, instances, names, 2000, args.steps)
        total = 0.0
        for key in sorted(empty):
            value = float(np.median(empty[key])) / 1e3
            total += value
            print(f"  {key[1] + ' ' + key[2][4:]:<24} {n_values[key]:>3} values {value:6.2f} us")
        print(f"  sum per step {total:.1f} us")
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    return 0


def _call_size(plan, names, key) -> int:
    if key[2] == "fmi2DoStep":
        return 0
    call = plan.propagate[key[0]][0]
    keep = getattr(call, "keep", None) or call.__defaults__[0]
    return len(keep[0])


if __name__ == "__main__":
    code = main()
    exit_without_teardown(code)
