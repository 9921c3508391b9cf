"""``ehst export-fmu``: the whole scenario as one FMU container, run by fmpy as a host would.

Sequential mode steps the embedded FMUs one after the other in the order of the wiring;
parallel mode steps them all from the previous step's outputs, which is ehst's jacobi.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from interop_helpers import PAPER, ROOT
from numpy.testing import assert_allclose

from ehst.cli import main
from ehst.cosim import resolve_system, simulate
from ehst.fmi.fmu_info import validation_problems
from ehst.scenario import load_scenario
from ehst.ssp.container import container_plan, container_system, export_fmu

STOP = 0.4  # s
BASE = [("simulation.stop_time", STOP), ("reference.duration", 1.0)]


def pose_error_rms(result, pose="mapping.pose") -> np.ndarray:
    """RMS of reference - pose on X, Y, Z from a structured fmpy result or an ehst result."""
    if isinstance(result, np.ndarray):
        ref = np.column_stack([result[f"reference.pose_ref[{k}]"] for k in (1, 2, 3)])
        got = np.column_stack([result[f"{pose}[{k}]"] for k in (1, 2, 3)])
    else:
        ref, got = result.vector("reference.pose_ref")[:, :3], result.vector(pose)[:, :3]
    return np.sqrt(np.mean((ref - got) ** 2, axis=0))


def ehst_run(settings, algorithm):
    scenario = load_scenario(PAPER, [*settings, ("simulation.algorithm", algorithm)])
    return simulate(resolve_system(scenario))


@pytest.fixture(scope="module")
def parallel_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("container_parallel") / "paper.fmu"
    export_fmu(load_scenario(PAPER, BASE), out, sequential=False)
    return out, fmpy.simulate_fmu(str(out)), ehst_run(BASE, "jacobi")


@pytest.fixture(scope="module")
def sequential_run(tmp_path_factory):
    """The paper scenario itself (paper gains, latency 0), sequential: ehst's gauss-seidel."""
    out = tmp_path_factory.mktemp("container_sequential") / "paper.fmu"
    export_fmu(load_scenario(PAPER, BASE), out)
    return out, fmpy.simulate_fmu(str(out)), ehst_run(BASE, "gauss-seidel")


@pytest.mark.slow
def test_parallel_container_equals_ehst_jacobi(parallel_run):
    _, theirs, ours = parallel_run
    assert len(theirs) == round(STOP / 0.0005) + 1  # the default experiment: the scenario's
    assert_allclose(pose_error_rms(theirs), pose_error_rms(ours), rtol=0.01)
    # every FMU steps from the previous step's outputs in both: the same trajectory (the
    # container's initialization propagates once more; measured difference below 1e-12 m)
    pose = np.column_stack([theirs[f"mapping.pose[{k}]"] for k in range(1, 7)])
    assert_allclose(pose, ours.vector("mapping.pose"), rtol=0, atol=1e-9)


@pytest.mark.slow
def test_sequential_container_equals_ehst_gauss_seidel_within_one_percent(sequential_run):
    _, theirs, ours = sequential_run
    rms = pose_error_rms(theirs)
    # the same loop; the container's controller skips the update on the inputs of t0 (its
    # held output starts at zero), a transient of about 1e-7 m
    assert_allclose(rms, pose_error_rms(ours), rtol=0.01)
    ref = np.column_stack([theirs[f"reference.pose_ref[{k}]"] for k in (1, 2, 3)])
    assert np.all(rms < 0.005 * np.sqrt(np.mean(ref ** 2, axis=0)))  # the paper's accuracy


@pytest.mark.slow
def test_the_sequential_container_holds_the_controller_one_step_more(sequential_run):
    path, _, _ = sequential_run
    md = fmpy.read_model_description(str(path))
    assert md.defaultExperiment.stopTime == str(STOP) or float(md.defaultExperiment.stopTime) \
        == STOP
    text = zipfile.ZipFile(path).read("resources/container.txt").decode()
    assert text  # the start values are in the container's own configuration
    system = container_system(load_scenario(PAPER, BASE), sequential=True)
    controller = system.components[system.index("controller")]
    values = {p.name: p.values[0] for p in controller.parameters}
    assert (values["latency_steps"], values["loop_delay_steps"]) == (1, 0)


@pytest.mark.slow
def test_the_container_validates_and_runs_sequentially(sequential_run):
    path, _, _ = sequential_run
    assert validation_problems(path) == []
    flags = zipfile.ZipFile(path).read("resources/container.txt").decode().splitlines()[2]
    assert flags.split() == ["0", "0", "1"]  # <MT> <Profiling> <Sequential>


@pytest.mark.slow
def test_outputs_are_what_record_and_metrics_name(sequential_run):
    path, result, _ = sequential_run
    md = fmpy.read_model_description(str(path))
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    expected = {f"{port}[{k}]" for port in ("reference.pose_ref", "reference.acc_ref",
                                            "mapping.pose", "mapping.acc", "controller.u_dof",
                                            "controller.s", "controller.k_hat")
                for k in range(1, 7)}
    expected |= {f"controller.u_internal[{k}]" for k in range(1, 9)}  # controller.* is recorded
    assert outputs == expected
    assert {v.causality for v in md.modelVariables} <= {"independent", "local", "output"}
    units = {v.name: v.unit for v in md.modelVariables if v.causality == "output"}
    assert units["mapping.pose[1]"] == "m" and units["mapping.acc[3]"] == "m/s2"


def test_the_order_follows_the_wiring():
    system = resolve_system(load_scenario(PAPER))
    plan = container_plan(system)
    names = [i.name for i in plan.instances]
    # the mapping once per side, each after what it reads through direct feedthrough
    assert sorted(names) == ["controller", "mapping", "mapping_2", "plant", "reference",
                             "stabilizer"]
    rank = names.index
    assert rank("plant") < rank("mapping") < rank("controller") < rank("mapping_2")
    assert rank("reference") < rank("controller")
    # the only links left going backwards end at the plant, whose outputs depend on no
    # input directly: there ehst's gauss-seidel applies the same values
    assert plan.delayed == ["mapping.u_act -> plant.i_valve",
                            "stabilizer.i_offset -> plant.i_offset"]


def test_exposed_parameters_are_settable_from_the_host(tmp_path):
    settings = [("simulation.stop_time", 0.02), ("reference.rms", 0.0005)]
    out = tmp_path / "ref.fmu"
    export_fmu(load_scenario(PAPER, settings), out, expose=["reference.rms"])
    md = fmpy.read_model_description(str(out))
    rms = next(v for v in md.modelVariables if v.name == "reference.rms")
    assert rms.causality == "parameter" and float(rms.start) == 0.0005  # the scenario's
    assert rms.unit == "m"
    changed = fmpy.simulate_fmu(str(out), start_values={"reference.rms": 0.0007})
    ours = ehst_run([("simulation.stop_time", 0.02), ("reference.rms", 0.0007)],
                    "gauss-seidel").vector("reference.pose_ref")
    theirs = np.column_stack([changed[f"reference.pose_ref[{k}]"] for k in range(1, 7)])
    assert_allclose(theirs, ours, rtol=0, atol=1e-15)
    assert np.abs(ours[-1, :3]).max() > 1e-7  # a signal that the RMS visibly scales


@pytest.fixture(scope="module")
def integer_fmu(tmp_path_factory):
    from plain_fmu import build_plain_fmu

    script = Path(__file__).resolve().parent / "fmus" / "interop_plain_count.py"
    return build_plain_fmu(script, tmp_path_factory.mktemp("count"),
                           canHandleVariableCommunicationStepSize=True)


@pytest.mark.parametrize("case", ["missing", "integer", "expose"])
def test_bad_input_is_one_line_exit_2_and_no_fmu(tmp_path, capsys, integer_fmu, case):
    text = PAPER.read_text(encoding="utf-8")
    expose = []
    if case == "missing":
        text = text.replace('fmu = "PressureStabilizer"', 'fmu = "nowhere/Stab.fmu"')
        needle = "nowhere/Stab.fmu"
    elif case == "integer":
        text += (f'\n[components.count]\nfmu = "{integer_fmu.as_posix()}"\n'
                 '[[connections]]\nfrom = "count.n"\nto = "plant.i_offset[1]"\n')
        text = text.replace('from = "stabilizer.i_offset"\nto = "plant.i_offset"',
                            'from = "stabilizer.i_offset[2]"\nto = "plant.i_offset[2]"')
        needle = "'count.n' is Integer"
    else:
        expose = ["--expose", "controller.c1,plant.no_such_thing"]
        needle = "--expose 'plant.no_such_thing'"
    scenario = tmp_path / "scenario.toml"
    scenario.write_text(text, encoding="utf-8")
    out = tmp_path / "loop.fmu"
    out.write_bytes(b"kept")  # what was there stays
    assert main(["export-fmu", str(scenario), "-o", str(out), *expose]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and err[0].startswith("ehst: error: "), err
    assert out.read_bytes() == b"kept"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["loop.fmu", "scenario.toml"]


def test_the_command_prints_the_order_and_writes_the_fmu(tmp_path, capsys):
    out = tmp_path / "paper.fmu"
    assert main(["export-fmu", str(ROOT / "scenarios" / "paper_random.toml"), "-o", str(out),
                 "--set", "simulation.stop_time=0.01"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == ("order: reference, plant, mapping, stabilizer, controller, "
                        "mapping_2")
    assert lines[-1] == str(out) and out.is_file()
