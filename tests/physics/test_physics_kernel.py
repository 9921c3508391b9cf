"""The compiled plant kernel: argument layout, run-time constants, uncompiled run, disk cache."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.physics import _plant_kernel
from ehst.physics._plant_constants import Constants
from ehst.physics.plant import POSE, POSE_RATE, PRESSURE, SPOOL, PlantModel

PHYSICS = Path(_plant_kernel.__file__).parent


def busy_state(model):
    x = model.initial_state()
    x[SPOOL] = np.linspace(-0.3, 0.4, 8)
    x[PRESSURE] += np.linspace(-2e6, 2e6, 8)
    x[POSE] = [0.012, -0.008, 0.015, 0.01, -0.015, 0.012]
    x[POSE_RATE] = [0.1, -0.2, 0.05, 0.3, -0.1, 0.2]
    return x


def test_constant_layout_matches_the_kernel():
    assert Constants._fields == _plant_kernel.CONSTANT_FIELDS


def test_constant_arrays_are_read_at_call_time():
    # an actuator fault changes the arrays of a built model: halving z1's area halves its
    # hydraulic force A P_L (friction unchanged) on the very next call
    model = PlantModel()
    x = busy_state(model)
    before = model.outputs(x).f_act
    model._const.area[4] *= 0.5
    after = model.outputs(x).f_act
    hydraulic = 0.5 * PlantModel().params.area * x[PRESSURE][4]
    assert_allclose(before[4] - after[4], hydraulic, rtol=1e-12)
    assert_allclose(np.delete(after, 4), np.delete(before, 4), rtol=0.0, atol=0.0)
    model._const = model._const._replace(area=np.zeros(8))  # a new tuple is read too
    friction_only = before - model.params.area * x[PRESSURE]
    assert_allclose(model.outputs(x).f_act, friction_only, rtol=1e-9, atol=1e-6)


_PROBE = """
import json, sys
import numpy as np
from ehst.physics.plant import PlantModel
from ehst.physics import _plant_kernel, jit
model = PlantModel()
x = np.array(json.loads(sys.argv[1]))
y = model.step(x, model.holding_current() + 0.01, 5e-4)
stats = _plant_kernel.integrate.stats if jit.compiled() else None
print(json.dumps({"compiled": jit.compiled(), "dx": model.derivatives(x, 0.0).tolist(),
                  "y": y.tolist(), "a": model.outputs(x).a_act.tolist(),
                  "hits": sum(stats.cache_hits.values()) if stats else 0,
                  "misses": sum(stats.cache_misses.values()) if stats else 0}))
"""


def probe(x, **env):
    result = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(x.tolist())],
                            capture_output=True, text=True, check=True,
                            env={**os.environ, **env})
    return json.loads(result.stdout)


@pytest.mark.subprocess
def test_the_same_source_runs_uncompiled():
    model = PlantModel()
    x = busy_state(model)
    plain = probe(x, NUMBA_DISABLE_JIT="1")
    assert not plain["compiled"]
    # compiled and interpreted sum in the same order; LLVM may contract a*b+c into one
    # rounding, so agreement to a few ulp of each quantity's scale, not bit for bit
    assert_allclose(plain["dx"], model.derivatives(x, 0.0), rtol=1e-12, atol=1e-6)
    assert_allclose(plain["y"], model.step(x, model.holding_current() + 0.01, 5e-4),
                    rtol=1e-12, atol=1e-12)
    assert_allclose(plain["a"], model.outputs(x).a_act, rtol=1e-12, atol=1e-12)


@pytest.mark.subprocess
@pytest.mark.slow
def test_a_vendored_copy_in_a_fresh_folder_finds_the_compiled_code(tmp_path):
    # what an FMU does: the physics package vendored under its own (stable) package name,
    # extracted into a new folder on every run
    cache = tmp_path / "cache"
    x = busy_state(PlantModel())
    results = []
    for copy in ("first", "second"):
        package = tmp_path / copy / "vendored"
        shutil.copytree(PHYSICS, package / "physics",
                        ignore=shutil.ignore_patterns("__pycache__"))
        (package / "__init__.py").write_text("")
        shutil.copyfile(PHYSICS.parent / "errors.py", package / "errors.py")  # vendored too
        code = _PROBE.replace("from ehst.", "from vendored.")
        run = subprocess.run([sys.executable, "-c", code, json.dumps(x.tolist())],
                             capture_output=True, text=True, check=True, cwd=tmp_path / copy,
                             env={**os.environ, "EHST_NUMBA_CACHE": str(cache),
                                  "PYTHONPATH": str(tmp_path / copy)})
        results.append(json.loads(run.stdout))
    assert results[0]["misses"] == 1 and results[0]["hits"] == 0  # compiled and stored
    assert results[1]["misses"] == 0 and results[1]["hits"] == 1  # loaded from the cache
    # one folder holds compiled code (numba makes the folder of every cached module it
    # imports, empty until one of its kernels is compiled)
    folders = [p.name for p in cache.iterdir() if any(p.iterdir())]
    assert len(folders) == 1 and folders[0].startswith("_plant_kernel-")
    assert results[0]["y"] == results[1]["y"]
