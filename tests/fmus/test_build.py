"""The build pipeline: complete, honest, reproducible model descriptions for every FMU."""

from __future__ import annotations

import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from ehst.fmi.build import BuildError, build_fmu, builtin_fmu, fmu_scripts

EXPECTED = {"DofMapping", "EhstPlant"}


def test_every_expected_fmu_is_built(built_fmus):
    assert EXPECTED <= set(built_fmus)


def test_fmpy_validation_reports_zero_problems(built_fmus):
    problems = {name: validate_fmu(str(path)) for name, path in built_fmus.items()}
    assert problems == {name: [] for name in built_fmus}


def test_every_real_has_a_unit_and_every_variable_a_description(built_fmus):
    for name, path in built_fmus.items():
        md = read_model_description(str(path))
        defined = {u.name for u in md.unitDefinitions}
        for v in md.modelVariables:
            assert v.description, f"{name}.{v.name} has no description"
            if v.type == "Real":
                assert v.unit in defined, f"{name}.{v.name} unit {v.unit!r} undefined"


def test_cosimulation_flags_and_default_experiment(built_fmus):
    for path in built_fmus.values():
        md = read_model_description(str(path))
        cs = md.coSimulation
        assert not cs.needsExecutionTool
        assert not cs.canHandleVariableCommunicationStepSize
        assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
        assert float(md.defaultExperiment.stepSize) == pytest.approx(5e-4)
        assert {u.variable.name for u in md.initialUnknowns} == {
            o.variable.name for o in md.outputs}


def test_resources_are_self_contained_and_module_names_unique(built_fmus):
    modules = []
    for path in built_fmus.values():
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
            requirements = archive.read("resources/requirements.txt").split()
            assert requirements == [b"numpy", b"scipy", b"numba"]
            module = archive.read("resources/slavemodule.txt").decode().strip()
            assert f"resources/{module}.py" in names
            # the script imports the vendored copy, never the host's ehst
            script = archive.read(f"resources/{module}.py").decode()
            assert "from ehst." not in script
            modules.append(module)
    assert len(set(modules)) == len(modules)


def test_rebuilding_the_same_source_gives_the_same_guid(built_fmus, tmp_path):
    script = fmu_scripts()["DofMapping"]
    again = build_fmu(script, tmp_path)
    first = read_model_description(str(built_fmus["DofMapping"])).guid
    assert read_model_description(str(again)).guid == first


def test_unknown_builtin_name_lists_the_known_ones():
    with pytest.raises(BuildError, match="unknown built-in FMU 'Nope'.*DofMapping"):
        builtin_fmu("Nope")


def test_missing_script_is_a_build_error(tmp_path):
    with pytest.raises(BuildError, match="no FMU script"):
        build_fmu(tmp_path / "absent.py", tmp_path)


def test_fmus_coexist_and_reload_after_their_folders_are_deleted(built_fmus):
    # pythonfmu imports each FMU's Python into this one process: every FMU, extracted again
    # after the previous folder was deleted, must load again (pythonfmu 0.7 segfaulted on the
    # second instance of a slave class without a zero-argument super() call)
    from fmu_harness import FmuHarness

    for _ in range(3):
        for path in built_fmus.values():
            fmu = FmuHarness(path)
            try:
                fmu.initialize()
            finally:
                fmu.close()


@pytest.mark.parametrize("model", ["EhstPlant", "DofMapping", "Reference", "Aismc",
                                   "PressureStabilizer"])
def test_reset_restarts_like_a_fresh_instance(built_fmus, model):
    # fmi2Reset after some steps, then the same initialization: the first outputs equal a
    # fresh instance's to the bit (every internal state is rebuilt, nothing carried over)
    from fmu_harness import FmuHarness

    def outputs(fmu):
        return np.concatenate([fmu.get(o.variable.name.split("[")[0])
                               for o in fmu.description.outputs[:1]])

    used, fresh = FmuHarness(built_fmus[model], "used"), FmuHarness(built_fmus[model], "fresh")
    try:
        used.initialize()
        for name in [v.name for v in used.description.modelVariables
                     if v.causality == "input"][:3]:
            used.set(name, 1e-3)
        for k in range(5):
            used.step(k * 5e-4, 5e-4)
        used.fmu.reset()
        used.initialize()
        fresh.initialize()
        for k in range(3):
            used.step(k * 5e-4, 5e-4)
            fresh.step(k * 5e-4, 5e-4)
        np.testing.assert_array_equal(outputs(used), outputs(fresh))
    finally:
        used.close()
        fresh.close()


@pytest.mark.subprocess
def test_build_after_an_fmu_put_its_pythonfmu_copy_first(built_fmus, tmp_path):
    # in a fresh process, instantiating a PythonFMU first imports pythonfmu from the FMU's
    # resources (a copy without binaries); a build in that process must still take the
    # installed export library (it silently wrote FMUs without one: measured)
    import subprocess
    import sys
    import textwrap

    code = textwrap.dedent(f"""
        import zipfile
        from fmpy import simulate_fmu
        from ehst.fmi.build import build_fmu, fmu_scripts
        simulate_fmu({str(built_fmus["DofMapping"])!r}, stop_time=1e-3, step_size=5e-4)
        import pythonfmu as now
        assert "resources" in now.__file__, now.__file__  # the FMU's copy came first
        built = build_fmu(fmu_scripts()["Reference"], {str(tmp_path)!r})
        print(any(n.endswith(".so") for n in zipfile.ZipFile(built).namelist()), flush=True)
        import os
        os._exit(0)  # skip pythonfmu 0.7's native teardown, which can abort here (measured)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[-1] == "True"
