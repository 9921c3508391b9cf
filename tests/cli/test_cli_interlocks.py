"""``ehst run`` and ``ehst compare`` when an interlock trips: files, one line, exit code 3.

The counter is the reference (``y6 = 1e-3 k (1..6)``), a gain the response; its outputs are
closed-form, so the trip step is known exactly (see each test). The scenario is
tests/scenarios/reference_loop.toml.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.cli import EXIT_INTERLOCK
from ehst.cosim.recorder import read_results_csv


def test_run_stopped_by_an_interlock_exits_3_with_its_files(scenario_file, tmp_path, ehst_cli):
    # gain 0.5: pose error on Rz = 0.5 * 6e-3 k = 3e-3 k rad, beyond 0.1 first at k = 34
    path = scenario_file("reference_loop", ["controller.k=0.5", "interlocks.pose_error_max=0.1"])
    out = tmp_path / "out"
    printed = ehst_cli("run", path, "--out", out)
    assert printed.code == EXIT_INTERLOCK == 3
    assert printed.out == ""  # the list of written files is for completed runs
    assert printed.err.splitlines() == [
        "ehst: error: interlock interlocks.pose_error_max tripped at t = 0.34 s: "
        "pose_error[Rz] = reference.y6[6] - controller.y6[6] = 0.102 rad, beyond +-0.1 rad; "
        f"{out / 'results.csv'} keeps 35 rows, {out / 'metrics.json'} is marked incomplete"]
    _, data = read_results_csv(out / "results.csv")
    assert_allclose(data[:, 0], np.arange(35) * 0.01, rtol=0, atol=1e-15)  # t_0 .. t_34
    run = json.loads((out / "run.json").read_text())
    assert run["status"] == "interlock" and run["stopped_by"] is None
    assert run["steps_done"] == 34 and run["stopped_at"] == pytest.approx(0.34, rel=1e-15)
    trip = run["interlock"]
    assert (trip["interlock"], trip["key"], trip["variable"], trip["component"]) == (
        "pose_error", "interlocks.pose_error_max", "pose_error[Rz]", "controller")
    assert trip["value"] == pytest.approx(0.102, rel=1e-12) and trip["high"] == 0.1
    assert trip["message"] in printed.err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["complete"] is False and metrics["rows"] == 35
    assert metrics["interlock"] == trip and metrics["stopped_at"] == run["stopped_at"]
    # the statistics of the rows kept: reference peak on X = 1e-3 * 34 m (rtol: 15 digits)
    assert_allclose(metrics["reference_pose"]["X"]["max"], 0.034, rtol=1e-12)


def test_run_within_its_interlocks_writes_the_same_results(scenario_file, tmp_path, ehst_cli):
    plain, guarded = tmp_path / "plain", tmp_path / "guarded"
    path = scenario_file("reference_loop")
    limits = scenario_file("reference_loop", [
        "interlocks.pose_error_max=1.0",
        "interlocks.limit=[{variable = 'controller.y6', max_abs = 10.0}]"], "limits.toml")
    assert ehst_cli("run", path, "--out", plain).code == 0
    assert ehst_cli("run", limits, "--out", guarded).code == 0
    assert (guarded / "results.csv").read_bytes() == (plain / "results.csv").read_bytes()
    assert json.loads((guarded / "run.json").read_text())["interlock"] is None


@pytest.mark.parametrize("jobs", ["1", pytest.param("2", marks=pytest.mark.subprocess)],
                         ids=["sequential", "two-processes"])
@pytest.mark.slow
def test_compare_reports_a_tripped_controller_and_scores_the_others(scenario_file, tmp_path,
                                                                    test_fmus, ehst_cli, jobs):
    # CosimGain (k = 2): y6[6] = 2 * 6e-3 k beyond 0.7 first at k = 59 (0.708); CosimDelay:
    # y6[6] = 6e-3 (k - 1) <= 0.594 over the run, never beyond
    path = scenario_file("reference_loop",
                         ["interlocks.limit=[{variable = 'controller.y6', max_abs = 0.7}]"])
    out = tmp_path / "cmp"
    controllers = f"{test_fmus['CosimGain']},{test_fmus['CosimDelay']}"
    compared = ehst_cli("compare", path, "--controllers", controllers, "--out", out,
                        "--jobs", jobs)
    assert compared.code == EXIT_INTERLOCK
    errors = [line for line in compared.lines if line.startswith("ehst: error:")]
    assert errors == [
        "ehst: error: CosimGain: interlock interlocks.limit[0] tripped at t = 0.59 s: "
        "controller.y6[6] = 0.708 rad, beyond +-0.7 rad; "
        f"{out / 'CosimGain' / 'results.csv'} keeps 60 rows, "
        f"{out / 'CosimGain' / 'metrics.json'} is marked incomplete"]
    assert list(json.loads((out / "comparison.json").read_text())) == ["CosimDelay"]
    assert json.loads((out / "CosimGain" / "run.json").read_text())["status"] == "interlock"
    assert json.loads((out / "CosimDelay" / "run.json").read_text())["status"] == "completed"
