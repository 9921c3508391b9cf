"""``ehst run`` and ``ehst compare`` when an interlock trips: files, one line, exit code 3.

The counter is the reference (``y6 = 1e-3 k (1..6)``), a gain the response; its outputs are
closed-form, so the trip step is known exactly (see each test).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.cli import EXIT_INTERLOCK, main
from ehst.cosim.recorder import read_results_csv

LOOP = """
[simulation]
stop_time = 1.0
step_size = 0.01
[components.reference]
fmu = "{CosimCounter}"
parameters = { scale = 0.001 }
[components.controller]
fmu = "{CosimGain}"
[[connections]]
from = "reference.y6"
to = "controller.u6"
[record]
variables = ["controller.y6"]
[metrics]
reference_pose = "reference.y6"
pose = "controller.y6"
reference_acc = "reference.y6"
acc = "controller.y6"
"""


def test_run_stopped_by_an_interlock_exits_3_with_its_files(cli_scenario, tmp_path, capsys):
    # gain 0.5: pose error on Rz = 0.5 * 6e-3 k = 3e-3 k rad, beyond 0.1 first at k = 34
    text = LOOP.replace('[components.controller]\nfmu = "{CosimGain}"\n',
                        '[components.controller]\nfmu = "{CosimGain}"\n'
                        'parameters = { k = 0.5 }\n')
    out = tmp_path / "out"
    code = main(["run", str(cli_scenario(text + "[interlocks]\npose_error_max = 0.1\n")),
                 "--out", str(out)])
    assert code == EXIT_INTERLOCK == 3
    printed = capsys.readouterr()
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


def test_run_within_its_interlocks_writes_the_same_results(cli_scenario, tmp_path, capsys):
    plain, guarded = tmp_path / "plain", tmp_path / "guarded"
    path = str(cli_scenario(LOOP))
    limits = str(cli_scenario(LOOP + "[interlocks]\npose_error_max = 1.0\n[[interlocks.limit]]"
                              "\nvariable = 'controller.y6'\nmax_abs = 10.0\n", "limits.toml"))
    assert main(["run", path, "--out", str(plain)]) == 0
    assert main(["run", limits, "--out", str(guarded)]) == 0
    capsys.readouterr()
    assert (guarded / "results.csv").read_bytes() == (plain / "results.csv").read_bytes()
    assert json.loads((guarded / "run.json").read_text())["interlock"] is None


@pytest.mark.parametrize("jobs", ["1", "2"], ids=["sequential", "two-processes"])
def test_compare_reports_a_tripped_controller_and_scores_the_others(cli_scenario, tmp_path,
                                                                    cli_fmus, capsys, jobs):
    # CosimGain (k = 2): y6[6] = 2 * 6e-3 k beyond 0.7 first at k = 59 (0.708); CosimDelay:
    # y6[6] = 6e-3 (k - 1) <= 0.594 over the run, never beyond
    text = LOOP + "[[interlocks.limit]]\nvariable = 'controller.y6'\nmax_abs = 0.7\n"
    out = tmp_path / "cmp"
    controllers = f"{cli_fmus['CosimGain']},{cli_fmus['CosimDelay']}"
    code = main(["compare", str(cli_scenario(text)), "--controllers", controllers,
                 "--out", str(out), "--jobs", jobs])
    assert code == EXIT_INTERLOCK
    errors = [line for line in capsys.readouterr().err.splitlines()
              if line.startswith("ehst: error:")]
    assert errors == [
        "ehst: error: CosimGain: interlock interlocks.limit[0] tripped at t = 0.59 s: "
        "controller.y6[6] = 0.708 rad, beyond +-0.7 rad; "
        f"{out / 'CosimGain' / 'results.csv'} keeps 60 rows, "
        f"{out / 'CosimGain' / 'metrics.json'} is marked incomplete"]
    assert list(json.loads((out / "comparison.json").read_text())) == ["CosimDelay"]
    assert json.loads((out / "CosimGain" / "run.json").read_text())["status"] == "interlock"
    assert json.loads((out / "CosimDelay" / "run.json").read_text())["status"] == "completed"
