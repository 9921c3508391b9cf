"""The FMUs in native hosts: programs that hold no Python, started with a desktop's environment.

Each host runs with ``PATH=/usr/bin:/bin``, ``HOME`` and nothing else (no PYTHONPATH,
PYTHONHOME, LD_PRELOAD, no virtual environment): the FMU's native loader has to find the
interpreter that built it by itself (ehst.fmi.native). Hosts: ehst's minimal C host
(``ehst.fmi.native_host``) on every built-in FMU and on the paper loop's FMU container, and
Ecos's own command-line program and libcosim's C library (from a C program) on the exported
jacobi archive.
"""

from __future__ import annotations

import csv
import importlib.util
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave
from interop_helpers import PAPER
from numpy.testing import assert_allclose

from ehst.cosim import resolve_system, simulate
from ehst.fmi.build import builtin_fmu, fmu_scripts, has_native_loader
from ehst.fmi.native_host import clean_env, compile_host, extract, host_command, printed_outputs
from ehst.scenario import load_scenario
from ehst.ssp import export_ssp
from ehst.ssp.container import export_fmu
from ehst.ssp.ecos import tbb_library

STEP, STEPS = 0.0005, 100
HOME = os.environ.get("HOME", "/root")
#: the host's exit code where fmi2Instantiate returned NULL (native_host.c)
INSTANTIATE_NULL = 4

pytestmark = pytest.mark.subprocess


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    binary = compile_host(tmp_path_factory.mktemp("native_host"))
    if binary is None:
        pytest.skip("no C compiler (cc) or no FMI headers: the native host cannot be built")
    if not has_native_loader():
        pytest.skip("no C compiler: the FMUs were built without the native loader")
    return binary


def run_host(host, fmus, env=None, steps=STEPS, timeout=300):
    command = host_command(host, fmus, STEP, steps)
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout,
                          env=env if env is not None else clean_env(HOME))


def fmpy_run(fmu: Path, outputs, steps=STEPS) -> list[float]:
    """The native host's calls, made by fmpy in this Python process: the Real values of the
    value references ``outputs`` after ``steps`` steps."""
    description = fmpy.read_model_description(str(fmu))
    slave = FMU2Slave(guid=description.guid, unzipDirectory=fmpy.extract(str(fmu)),
                      modelIdentifier=description.coSimulation.modelIdentifier,
                      instanceName="host")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    for k in range(steps):
        slave.doStep(k * STEP, STEP)
    values = slave.getReal(list(outputs))
    slave.terminate()
    slave.freeInstance()
    return values


@pytest.mark.parametrize("model", sorted(fmu_scripts()))
def test_every_fmu_runs_in_a_native_host_as_in_fmpy(host, model, tmp_path):
    fmu = builtin_fmu(model)
    native = extract(fmu, tmp_path / "fmu")
    done = run_host(host, [native])
    assert done.returncode == 0, done.stderr  # 0: every call fmi2OK, every output finite
    (values,) = printed_outputs(done.stdout)
    assert list(values) == list(native.outputs) and values
    # the same numbers as the same calls from fmpy in this Python process, to the bit: the
    # same code, libraries and inputs; only the host differs
    assert list(values.values()) == fmpy_run(fmu, native.outputs)


def test_the_paper_loop_container_runs_in_a_native_host(host, tmp_path):
    container = tmp_path / "paper.fmu"
    export_fmu(load_scenario(PAPER, [("simulation.stop_time", 0.05),
                                     ("reference.duration", 1.0)]), container)
    native = extract(container, tmp_path / "container")
    done = run_host(host, [native])
    assert done.returncode == 0, done.stderr
    (values,) = printed_outputs(done.stdout)
    names = {v.valueReference: v.name for v in
             fmpy.read_model_description(str(container)).modelVariables}
    pose_x = next(vr for vr, name in names.items() if name == "mapping.pose[1]")
    assert abs(values[pose_x]) > 1e-7  # the table moved: the loop ran
    # and exactly as the same calls from fmpy in this Python process
    assert list(values.values()) == fmpy_run(container, native.outputs)


def test_several_fmus_in_one_native_process_exit_cleanly(host, tmp_path):
    models = ("EhstPlant", "Aismc", "Reference", "DofMapping")
    fmus = [extract(builtin_fmu(m), tmp_path / m) for m in models]
    done = run_host(host, fmus, steps=20)
    # 0, not 134 (SIGABRT) or a signal: four pythonfmu libraries loaded, freed and closed
    assert done.returncode == 0, done.stderr
    assert len(printed_outputs(done.stdout)) == len(models)


def bogus_pythons(tmp_path) -> dict[str, tuple[str, str]]:
    """setting -> (its value, what the logged message must say)."""
    bare = tmp_path / "bare"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(bare)], check=True)
    endless = tmp_path / "endless"  # a program that never stops printing
    endless.write_text("#!/bin/sh\nwhile :; do echo y; done\n")
    endless.chmod(0o755)
    return {
        "missing file": ("/nonexistent/python3", "cannot run the Python interpreter "
                         "'/nonexistent/python3' (from EHST_FMU_PYTHON): No such file"),
        "not a Python": ("/bin/true", "'/bin/true' (from EHST_FMU_PYTHON) did not answer "
                         "as a Python 3.10+ does"),
        "no packages": (str(bare / "bin" / "python"), "(from EHST_FMU_PYTHON) has no numpy, "
                        "scipy, numba"),
        "endless output": (str(endless), "printed more than 1048576 bytes instead of "
                           "answering"),
    }


def test_a_bogus_interpreter_setting_gives_null_and_a_logged_message(host, tmp_path):
    native = extract(builtin_fmu("Reference"), tmp_path / "fmu")
    for case, (python, says) in bogus_pythons(tmp_path).items():
        done = run_host(host, [native], env=clean_env(HOME, EHST_FMU_PYTHON=python))
        # NULL from fmi2Instantiate, reported by the host; never a signal (negative status)
        assert done.returncode == INSTANTIATE_NULL, (case, done.returncode, done.stderr)
        logged = [line for line in done.stderr.splitlines() if "logStatusError" in line]
        assert len(logged) == 1 and says in logged[0], (case, done.stderr)
        assert "set EHST_FMU_PYTHON to a Python 3.10+ executable" in logged[0]


def libpython_of(python: str) -> str:
    """The shared libpython of the interpreter ``python`` ("" for a static build)."""
    code = ("import os, sysconfig; v = sysconfig.get_config_var; "
            "print(os.path.join(v('LIBDIR'), v('INSTSONAME')) if v('Py_ENABLE_SHARED') else '')")
    return subprocess.run([python, "-c", code], capture_output=True, text=True,
                          check=True).stdout.strip()


def linked_host(tmp_path, libpython: str) -> Path:
    """The C host linked with ``libpython``, which it never initializes (a native tool that
    embeds Python for its own scripting and has not started it)."""
    folder, name = os.path.split(libpython)
    return compile_host(tmp_path / name, link=(f"-L{folder}", "-Wl,--no-as-needed",
                                               f"-l:{name}", f"-Wl,-rpath,{folder}"))


def test_a_host_linked_with_an_unstarted_python_gets_it_started_if_it_is_the_fmus(host,
                                                                                 tmp_path):
    own = libpython_of(sys.executable)
    if not own:
        pytest.skip("this Python has no shared libpython to link a host with")
    native = extract(builtin_fmu("Reference"), tmp_path / "fmu")
    done = run_host(linked_host(tmp_path, own), [native])
    assert done.returncode == 0, done.stderr  # the interpreter's own runtime: started
    others = [libpython_of(p) for p in os.environ.get("EHST_TEST_PYTHONS", "").split(
        os.pathsep) if p]
    others = [lib for lib in others if lib and os.path.realpath(lib) != os.path.realpath(own)]
    if not others:
        pytest.skip("no other CPython's libpython ($EHST_TEST_PYTHONS) to link a host with")
    done = run_host(linked_host(tmp_path, others[0]), [native])
    # another version's runtime is neither started with this interpreter's name nor joined
    # by a second one: NULL and one line, no abort
    assert done.returncode == INSTANTIATE_NULL, done.stderr
    assert "this process holds a Python runtime that it has not started" in done.stderr
    assert os.path.basename(others[0]) in done.stderr


def package_folder(name: str) -> Path:
    """The installed folder of package ``name``, found without importing it (ecospy's and
    libcosimpy's modules load their native libraries on import); skip where it is absent."""
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        pytest.skip(f"{name} is not installed")
    return Path(spec.submodule_search_locations[0])


#: libcosimpy (a Python host) on the archive argv[1] to argv[2] s, with the C program's
#: observer (last values): the plant's pose_true[1..3]
LIBCOSIMPY = """
import sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
log_output_level(CosimLogLevel.ERROR)
execution = CosimExecution.from_ssp_file(sys.argv[1], step_size=500_000)
observer = CosimObserver.create_last_value()
execution.add_observer(observer)
assert execution.simulate_until(round(float(sys.argv[2]) * 1e9))
plant = execution.slave_index_from_instance_name("plant")
print(" ".join(repr(v) for v in observer.last_real_values(plant, list(map(int, sys.argv[3:])))))
"""


@pytest.mark.libcosim
def test_libcosims_c_library_runs_the_jacobi_archive_from_a_c_program(host, tmp_path):
    # libcosimc.so driven from C (tests/interop/native/libcosim_host.c), with a desktop's
    # environment, gives the bits libcosimpy gives with the same observer
    from fmpy import read_model_description

    from ehst.fmi.native import compiler

    library = package_folder("libcosimpy") / "libcosimc" / "libcosimc.so"
    binary = tmp_path / "libcosim_host"
    subprocess.run([compiler(), "-O1", "-Wall", "-o", str(binary),
                    str(Path(__file__).parent / "native" / "libcosim_host.c"), "-ldl"],
                   check=True)
    stop = 0.05
    archive = export_ssp(load_scenario(PAPER, [("simulation.algorithm", "jacobi"),
                                               ("simulation.stop_time", stop)]),
                         tmp_path / "paper_jacobi.ssp")
    plant = read_model_description(str(builtin_fmu("EhstPlant"))).modelVariables
    vrs = [str(v.valueReference) for k in (1, 2, 3) for v in plant
           if v.name == f"pose_true[{k}]"]
    done = subprocess.run([str(binary), str(library), str(archive), repr(stop), repr(STEP),
                           "plant", *vrs], capture_output=True, text=True, timeout=600,
                          env=clean_env(HOME))
    assert done.returncode == 0, done.stderr[-2000:]
    theirs = [float(field.split("=")[1]) for field in done.stdout.split()]
    # the same environment: OpenBLAS's thread count (OPENBLAS_NUM_THREADS=1 in a test
    # session) changes the FMUs' last bits, which the loop amplifies
    python = subprocess.run([sys.executable, "-c", LIBCOSIMPY, str(archive), repr(stop), *vrs],
                            capture_output=True, text=True, timeout=600, check=True,
                            env=clean_env(HOME))
    ours = [float(v) for v in python.stdout.split()]
    assert abs(ours[0]) > 1e-7  # the table moved
    assert theirs == ours  # one library, the same FMUs and calls: the same bits


def ecos_binary(tmp_path) -> Path:
    """Ecos's CLI from the ecospy wheel, copied with its execute bit (the wheel drops it)."""
    source = package_folder("ecospy") / "binaries"
    target = tmp_path / "ecos_binaries"
    shutil.copytree(source, target)
    for program in ("ecos", "proxyfmu"):
        path = target / program
        path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return target / "ecos"


def true_time_pose_error_rms(csv_path: Path) -> np.ndarray:
    """RMS over X, Y, Z of reference.pose_ref - plant.pose_true at the same time (m)."""
    with open(csv_path, newline="") as handle:
        rows = csv.reader(handle)
        header = [name.strip() for name in next(rows)]
        columns = [header.index(f"{c}::{v}[{k}][REAL]") for c, v in
                   (("reference", "pose_ref"), ("plant", "pose_true")) for k in (1, 2, 3)]
        data = np.array([[float(row[c]) for c in columns] for row in rows])
    return np.sqrt(np.mean((data[:, :3] - data[:, 3:]) ** 2, axis=0))


@pytest.mark.ecos
@pytest.mark.slow
def test_ecos_cli_runs_the_jacobi_archive_with_a_desktop_environment(host, tmp_path):
    stop = 2.0
    settings = [("simulation.algorithm", "jacobi"), ("simulation.stop_time", stop)]
    archive = export_ssp(load_scenario(PAPER, settings), tmp_path / "paper_jacobi.ssp")
    ecos, tbb = ecos_binary(tmp_path), tbb_library()
    assert tbb is not None, "the tbb wheel (in ehst's test extra) has no libtbb.so.12"
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    # only the libtbb path that Ecos itself needs
    env = clean_env(HOME, LD_LIBRARY_PATH=str(tbb.parent))
    done = subprocess.run([str(ecos), "simulate", "--path", str(archive), "--stepSize",
                           repr(STEP), "--stopTime", repr(stop), "--parameterSet", "default"],
                          cwd=run_dir, env=env, capture_output=True, text=True, timeout=1800)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    (written,) = run_dir.glob("*.csv")
    theirs = true_time_pose_error_rms(written)
    assert np.all(theirs <= 5e-6), theirs  # the bound: 5 um on X, Y and Z
    scenario = load_scenario(PAPER, [*settings, ("record.variables",
                                                 ["reference.pose_ref", "plant.pose_true"])])
    ours = simulate(resolve_system(scenario))
    error = ours.vector("reference.pose_ref")[:, :3] - ours.vector("plant.pose_true")[:, :3]
    # as ehst's own jacobi run of the same scenario, within the loop's micrometre-level
    # spread between hosts (tests/interop/test_interop_ecos.py: 20 %)
    assert_allclose(theirs, np.sqrt(np.mean(error ** 2, axis=0)), rtol=0.2)
