"""FMUs built under one CPython run in fmpy under another, and no process ever holds two.

The FMU's native loader (ehst.fmi.native) starts a Python only where the process holds none:
in a Python host of another version it must leave that host's interpreter alone, or the
process would hold two runtimes. The other interpreters come from ``$EHST_TEST_PYTHONS``
(``os.pathsep``-separated executables whose environments have numpy, scipy, numba, fmpy and
pythonfmu; ``.ci/run`` makes one per CPython 3.10-3.13 it finds under pyenv).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from interop_helpers import PAPER, ROOT
from numpy.testing import assert_allclose

from ehst.cosim import resolve_system, simulate
from ehst.fmi.build import builtin_fmu, fmu_scripts
from ehst.scenario import load_scenario

STEP, STEPS = 0.0005, 100
LOOP = {"reference": "Reference", "controller": "Aismc", "mapping": "DofMapping",
        "plant": "EhstPlant", "stabilizer": "PressureStabilizer"}
PAPER_SETTINGS = [("simulation.stop_time", 0.3), ("reference.duration", 1.0)]

#: run by the other interpreter: the FMUs of argv[2:] with fmpy, the Real outputs after
#: argv[1] steps, and the libpythons mapped into the process (from /proc/self/maps)
STANDALONE = '''
import json, re, sys
import fmpy
from fmpy.fmi2 import FMU2Slave
out = {}
for fmu in sys.argv[2:]:
    md = fmpy.read_model_description(fmu)
    vrs = [v.valueReference for v in md.modelVariables if v.causality == "output"
           and v.type == "Real"]
    s = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(fmu), instanceName="host",
                  modelIdentifier=md.coSimulation.modelIdentifier)
    s.instantiate(); s.setupExperiment(startTime=0.0)
    s.enterInitializationMode(); s.exitInitializationMode()
    for k in range(int(sys.argv[1])):
        s.doStep(k * 0.0005, 0.0005)
    out[fmu] = s.getReal(vrs)
    s.terminate(); s.freeInstance()
maps = open("/proc/self/maps").read()
libs = sorted(set(re.findall(r"libpython3\\.\\d+", maps)))
print(json.dumps({"outputs": out, "libpython": libs, "version": "%d.%d" % sys.version_info[:2]}))
'''

#: the paper loop under the other interpreter (ehst's master from this source tree) on the
#: FMUs given as component=path arguments: the pose-error RMS on X, Y, Z (m)
LOOP_RUN = '''
import json, sys
import numpy as np
from ehst.cosim import resolve_system, simulate
from ehst.scenario import load_scenario
swaps = [tuple(a.split("=", 1)) for a in sys.argv[2:]]
settings = [("simulation.stop_time", 0.3), ("reference.duration", 1.0)]
result = simulate(resolve_system(load_scenario(sys.argv[1], settings, swaps)))
error = result.vector("reference.pose_ref")[:, :3] - result.vector("mapping.pose")[:, :3]
print(json.dumps(np.sqrt(np.mean(error ** 2, axis=0)).tolist()))
'''


def other_pythons() -> list[str]:
    listed = [p for p in os.environ.get("EHST_TEST_PYTHONS", "").split(os.pathsep) if p]
    return [p for p in listed if Path(p).is_file()]


def version_of(python: str) -> str:
    done = subprocess.run([python, "-c", "import sys; print('%d.%d' % sys.version_info[:2])"],
                          capture_output=True, text=True, check=True)
    return done.stdout.strip()


PYTHONS = other_pythons()
pytestmark = [
    pytest.mark.subprocess,
    pytest.mark.skipif(not PYTHONS, reason="no other CPython 3.10-3.13 with numpy, scipy, "
                       "numba, fmpy and pythonfmu in $EHST_TEST_PYTHONS (.ci/run makes them)"),
]


def child(python: str, script: str, *args: str, timeout: float = 900) -> dict | list:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    done = subprocess.run([python, "-c", script, *args], capture_output=True, text=True,
                          env=env, timeout=timeout)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.splitlines()[-1])


def here(fmus: list[Path]) -> dict:
    """STANDALONE in this process (the same code, the same result format)."""
    done = subprocess.run([sys.executable, "-c", STANDALONE, str(STEPS), *map(str, fmus)],
                          capture_output=True, text=True, timeout=900, check=True)
    return json.loads(done.stdout)


@pytest.fixture(scope="module")
def loop_fmus() -> dict[str, Path]:
    return {component: builtin_fmu(model) for component, model in LOOP.items()}


@pytest.mark.parametrize("python", PYTHONS)
def test_fmus_built_here_run_standalone_under_another_python(python, loop_fmus):
    fmus = list(loop_fmus.values())
    theirs = child(python, STANDALONE, str(STEPS), *map(str, fmus))
    ours = here(fmus)
    # the host's own runtime only: the FMUs' loader brought no libpython of this build's
    assert theirs["libpython"] == [f"libpython{theirs['version']}"], theirs["libpython"]
    for fmu in map(str, fmus):
        # other numpy and numba releases may round differently in the last bits
        assert_allclose(theirs["outputs"][fmu], ours["outputs"][fmu], rtol=1e-9, atol=1e-15)


@pytest.mark.slow
@pytest.mark.parametrize("python", PYTHONS)
def test_fmus_built_here_run_the_paper_loop_under_another_python(python, loop_fmus):
    theirs = child(python, LOOP_RUN, str(PAPER),
                   *(f"{component}={fmu}" for component, fmu in loop_fmus.items()))
    swaps = [(component, str(fmu)) for component, fmu in loop_fmus.items()]
    result = simulate(resolve_system(load_scenario(PAPER, PAPER_SETTINGS, swaps)))
    error = result.vector("reference.pose_ref")[:, :3] - result.vector("mapping.pose")[:, :3]
    ours = (error ** 2).mean(axis=0) ** 0.5
    assert max(theirs) < 20e-6  # tracks (the paper's accuracy is 0.1 mm; ours ~1 um)
    assert_allclose(theirs, ours, rtol=0.05)  # last-bit differences of other numpy releases


@pytest.mark.parametrize("python", PYTHONS)
def test_fmus_built_under_another_python_run_here(python, tmp_path):
    script = fmu_scripts()["Reference"]
    build = ("import sys; from pathlib import Path; from ehst.fmi.build import build_fmu; "
             "print('[\"%s\"]' % build_fmu(Path(sys.argv[1]), Path(sys.argv[2])))")
    (built,) = child(python, build, str(script), str(tmp_path))
    theirs = here([Path(built)])
    ours = here([builtin_fmu("Reference")])
    assert theirs["libpython"] == [f"libpython{version_of(sys.executable)}"]
    assert_allclose(theirs["outputs"][built], next(iter(ours["outputs"].values())),
                    rtol=1e-9, atol=1e-15)
