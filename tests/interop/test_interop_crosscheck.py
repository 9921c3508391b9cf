"""``ehst build --cross-check DIR``: the FMI cross-check layout, and every reference
re-simulated by fmpy's own ``simulate_fmu`` (not the loop that wrote it)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.cross_check.validate_vendor_repo import validate_repo
from fmpy.util import read_csv, read_ref_opt_file, validate_result
from numpy.testing import assert_allclose

from ehst.cli import main
from ehst.fmi.build import build_all, fmu_scripts
from ehst.fmi.crosscheck import model_dir
from ehst.physics.kinematics import PAPER_DECOMPOSITION, synthesis_matrix

MODELS = sorted(fmu_scripts())


@pytest.fixture(scope="module")
def vendor_dir(tmp_path_factory):
    """``ehst build --out B --cross-check X`` (through the interop entry point)."""
    base = tmp_path_factory.mktemp("crosscheck")
    assert main(["build", "--out", str(base / "fmus"), "--cross-check", str(base / "xc")]) == 0
    return base / "xc"


def test_layout_passes_the_cross_check_validator(vendor_dir):
    fmu_count, result_count, problems = validate_repo(str(vendor_dir))
    assert (fmu_count, result_count, problems) == (len(MODELS), 0, [])


@pytest.mark.parametrize("model", MODELS, ids=MODELS)
def test_files_per_model(vendor_dir, model):
    folder = model_dir(vendor_dir, model)
    names = {p.name for p in folder.iterdir()}
    has_inputs = model != "Reference"  # every FMU but the signal generator has inputs
    expected = {f"{model}.fmu", f"{model}_ref.csv", f"{model}_ref.opt", "ReadMe.md"}
    assert names == expected | ({f"{model}_in.csv"} if has_inputs else set())
    opt = read_ref_opt_file(str(folder / f"{model}_ref.opt"))
    assert opt == {"StartTime": 0.0, "StopTime": 0.25, "StepSize": 0.0005, "RelTol": 1e-6}


@pytest.mark.parametrize("model", MODELS, ids=MODELS)
def test_fmpy_reproduces_each_reference(vendor_dir, model):
    folder = model_dir(vendor_dir, model)
    opt = read_ref_opt_file(str(folder / f"{model}_ref.opt"))
    reference = read_csv(folder / f"{model}_ref.csv")
    inputs = read_csv(folder / f"{model}_in.csv") if model != "Reference" else None
    result = simulate_fmu(str(folder / f"{model}.fmu"), start_time=opt["StartTime"],
                          stop_time=opt["StopTime"], step_size=opt["StepSize"],
                          output_interval=opt["StepSize"], input=inputs,
                          output=list(reference.dtype.names[1:]))
    # fmpy's criterion: the share of samples outside its band around the reference
    assert validate_result(result, reference) == 0
    # tighter: both drive the same deterministic FMU with the same sampled inputs; fmpy's
    # time grid differs in the last bits (measured up to 6e-13 relative, on the plant)
    assert_allclose(result["time"], reference["time"], rtol=0, atol=1e-12)
    for name in reference.dtype.names[1:]:
        scale = np.abs(reference[name]).max()
        assert_allclose(result[name], reference[name], rtol=1e-9, atol=1e-9 * scale,
                        err_msg=name)


def test_inputs_are_the_documented_sines(vendor_dir):
    inputs = read_csv(model_dir(vendor_dir, "DofMapping") / "DofMapping_in.csv")
    t = inputs["time"]
    w = 2 * math.pi * 2.0
    # x_act[3]: 1 mm, 2 Hz, phase 0.5 rad per element + 0.2 rad (a measured input)
    assert_allclose(inputs["x_act[3]"], 1e-3 * np.sin(w * t + 1.0 + 0.2), rtol=0, atol=1e-15)
    # v_act[3] is its derivative, a_act[3] its second derivative
    assert_allclose(inputs["v_act[3]"], 1e-3 * w * np.cos(w * t + 1.2), rtol=0, atol=1e-14)
    assert_allclose(inputs["a_act[3]"], -1e-3 * w**2 * np.sin(w * t + 1.2), rtol=0,
                    atol=1e-12)
    # u_dof[1]: 2 mA
    assert_allclose(inputs["u_dof[1]"], 2e-3 * np.sin(w * t + 0.2), rtol=0, atol=1e-15)


def test_mapping_reference_matches_the_dof_matrices(vendor_dir):
    folder = model_dir(vendor_dir, "DofMapping")
    inputs = read_csv(folder / "DofMapping_in.csv")
    reference = read_csv(folder / "DofMapping_ref.csv")

    def matrix(table, port, n):
        return np.column_stack([table[f"{port}[{k}]"] for k in range(1, n + 1)])

    # convention: the row at t_k+1 is read after the step, its inputs still those of t_k
    held = lambda a: np.vstack([a[:1], a[:-1]])  # noqa: E731
    expected_pose = held(matrix(inputs, "x_act", 8)) @ synthesis_matrix(0.32).T
    expected_u = (held(matrix(inputs, "u_dof", 6)) @ PAPER_DECOMPOSITION.T
                  + held(matrix(inputs, "u_internal", 8)))  # added per valve
    # one 8x6 / 6x8 product in double precision on values of 1e-3
    assert_allclose(matrix(reference, "pose", 6), expected_pose, rtol=1e-12, atol=1e-18)
    assert_allclose(matrix(reference, "u_act", 8), expected_u, rtol=1e-12, atol=1e-18)


def test_cross_check_of_given_fmus_only(tmp_path):
    built = {p.stem: p for p in build_all(tmp_path / "fmus")}
    from ehst.cli.interop import cross_check

    folders = cross_check(tmp_path / "xc", [built["PressureStabilizer"]])
    assert folders == [model_dir(tmp_path / "xc", "PressureStabilizer")]


def test_a_failing_fmu_is_a_build_error_naming_it(tmp_path, test_fmus):
    from ehst.fmi.build import BuildError
    from ehst.fmi.crosscheck import cross_check

    # CosimFailer rejects its steps from fail_time = 0.5 s (tests/cosim/fmus/cosim_test_failer.py)
    with pytest.raises(BuildError, match=r"cross-check reference of '.*CosimFailer.fmu' "
                       "failed"):
        cross_check(tmp_path / "xc", [test_fmus["CosimFailer"]], stop_time=0.6)
