"""What the FMUs' native loader costs a Python host: fmi2GetReal through the loader against the
same call straight into pythonfmu's library behind it, on one instance, alternating.

    python benchmarks/loader_forwarding.py --batches 40 --calls 2000

The loader (ehst.fmi.native) forwards each FMI call through one function pointer; the
difference is what a host pays for it per call. Medians of batch means (robust to the other
processes of a shared machine), and the fastest batch.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import shlex
import statistics
import sys
import time
from pathlib import Path

import fmpy
from fmpy.fmi2 import FMU2Slave

from ehst.fmi.build import builtin_fmu, has_native_loader
from ehst.fmi.native import INNER_SUFFIX

VALUES = 24  # the Reference's outputs: the loop's reference read


def get_real(library, name: str):
    function = getattr(library, name)
    function.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                         ctypes.POINTER(ctypes.c_double)]
    function.restype = ctypes.c_int
    return function


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batches", type=int, default=40)
    parser.add_argument("--calls", type=int, default=2000, help="calls per batch")
    args = parser.parse_args(argv)
    if not has_native_loader():
        print("loader_forwarding: error: no C compiler here, so no loader", file=sys.stderr)
        return 2
    fmu = builtin_fmu("Reference")
    description = fmpy.read_model_description(str(fmu))
    folder = fmpy.extract(str(fmu))
    slave = FMU2Slave(guid=description.guid, unzipDirectory=folder, instanceName="bench",
                      modelIdentifier="Reference")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    inner = ctypes.CDLL(str(Path(folder, "binaries", "linux64", f"Reference{INNER_SUFFIX}")),
                        mode=os.RTLD_NOLOAD)
    calls = {"through the loader": get_real(slave.dll, "fmi2GetReal"),
             "straight into pythonfmu": get_real(inner, "fmi2GetReal")}
    refs = [v.valueReference for v in description.modelVariables if v.causality == "output"]
    vr = (ctypes.c_uint * VALUES)(*refs[:VALUES])
    values = (ctypes.c_double * VALUES)()
    samples = {name: [] for name in calls}
    for _ in range(args.batches):
        for name, call in calls.items():
            started = time.perf_counter()
            for _ in range(args.calls):
                call(slave.component, vr, VALUES, values)
            samples[name].append((time.perf_counter() - started) / args.calls * 1e6)
    print("command: " + shlex.join([Path(sys.executable).name, *sys.argv]))
    for name, times in samples.items():
        print(f"fmi2GetReal of {VALUES} values {name}: median {statistics.median(times):.3f} us, "
              f"fastest batch {min(times):.3f} us")
    slave.terminate()
    slave.freeInstance()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
