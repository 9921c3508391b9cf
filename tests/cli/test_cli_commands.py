"""The ehst CLI end to end on test FMUs: outputs, overrides, swaps, failures, exit codes."""

from __future__ import annotations

import json
import re
import sys

import numpy as np
import pytest
from cosim_testkit import template_text
from numpy.testing import assert_allclose, assert_array_equal

from ehst.cli import main
from ehst.cosim.recorder import read_results_csv

N = 100  # steps of 0.01 s
SCALE = 1e-3  # m per step of the counter
# The counter is the "reference" (pose and acc), a gain of 0.5 the "response"; X gets
# element 1 of y6 = SCALE * k * 1, Y element 2, ... so every axis is excited
# (tests/scenarios/reference_loop.toml).
LOOP = ["controller.k=0.5"]  # on tests/scenarios/reference_loop.toml


def ramp_rms(n: int) -> float:
    """RMS of 0, 1, .., n: sqrt(n (n + 1) (2n + 1) / 6 / (n + 1))."""
    return float(np.sqrt(n * (2 * n + 1) / 6))


def test_run_writes_results_metrics_and_outcome(scenario_file, tmp_path, ehst_cli):
    out = tmp_path / "out"
    printed = ehst_cli("run", scenario_file("reference_loop", LOOP), "--out", out)
    assert printed.code == 0
    columns, data = read_results_csv(out / "results.csv")
    assert columns[:6] == tuple(f"controller.y6[{i}]" for i in range(1, 7))
    assert set(columns[6:]) == {f"reference.y6[{i}]" for i in range(1, 7)}  # metric signals
    assert_allclose(data[:, 0], np.arange(N + 1) * 0.01, rtol=0, atol=1e-15)
    k = np.arange(N + 1)
    assert_allclose(data[:, 1], 0.5 * SCALE * k, rtol=1e-15)  # 15 significant digits in CSV
    metrics = json.loads((out / "metrics.json").read_text())
    for i, axis in enumerate(("X", "Y", "Z", "Rx", "Ry", "Rz")):
        peak, rms = SCALE * N * (i + 1), SCALE * (i + 1) * ramp_rms(N)
        # rtol 1e-12: sums of squares of exact multiples of 1e-3, rounded once per sample
        assert_allclose(metrics["reference_pose"][axis]["max"], peak, rtol=1e-12)
        assert_allclose(metrics["pose"][axis]["rms"], 0.5 * rms, rtol=1e-12)
        assert_allclose(metrics["pose_error"][axis]["max"], 0.5 * peak, rtol=1e-12)
        assert_allclose(metrics["acc_error"][axis]["rms"], 0.5 * rms, rtol=1e-12)
    outcome = json.loads((out / "run.json").read_text())
    assert outcome["status"] == "completed" and outcome["steps_done"] == N
    assert str(out / "metrics.json") in printed.out and printed.err == ""


def test_set_and_swap(scenario_file, tmp_path, test_fmus, ehst_cli):
    path = scenario_file("reference_loop", LOOP)
    out = tmp_path / "set"
    assert ehst_cli("run", path, "--out", out, "--set", "controller.k=0.25",
                    "--set", "simulation.stop_time=0.5").code == 0
    _, data = read_results_csv(out / "results.csv")
    assert len(data) == 51
    assert_allclose(data[:, 1], 0.25 * SCALE * np.arange(51), rtol=1e-15)
    # --swap drops the scenario's parameters the new FMU lacks: a delay has no 'k', named in
    # one warning
    out = tmp_path / "swap"
    swap = f"controller={test_fmus['CosimDelay']}"
    swapped = ehst_cli("run", path, "--out", out, "--swap", swap)
    assert swapped.code == 0
    assert swapped.lines == ["ehst: warning: controller: the swapped-in FMU declares no "
                             "parameter(s) k: not applied"]
    _, data = read_results_csv(out / "results.csv")
    # the delay passes the reference one step late (rtol 1e-15: 15 digits in the CSV)
    assert_allclose(data[:, 1], SCALE * np.maximum(np.arange(N + 1) - 1, 0), rtol=1e-15)


@pytest.mark.slow
def test_plot_writes_the_figures_of_the_excited_axes(scenario_file, tmp_path, ehst_cli):
    out = tmp_path / "plots"
    printed = ehst_cli("run", scenario_file("reference_loop", LOOP), "--out", out, "--plot",
                       "--set", "reference.axes=2")  # only X and Y move
    assert printed.code == 0
    stems = ("pose", "pose_error", "acc", "acc_error", "acc_psd")
    expected = {f"{stem}_{axis}.png" for stem in stems for axis in ("X", "Y")}
    assert {p.name for p in out.glob("*.png")} == expected
    for name in expected:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(out / "pose_X.png") in printed.out


FAILING = ['record.variables=["src.y"]']  # on tests/scenarios/failing.toml


@pytest.mark.subprocess
def test_failed_run_exits_1_keeps_rows_and_other_files(scenario_file, tmp_path, ehst_cli):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    (out / "metrics.json").write_text("{}")
    done = ehst_cli("run", scenario_file("failing", FAILING), "--out", out, subprocess=True)
    assert done.code == 1
    lines = done.lines
    assert len(lines) == 1 and "Traceback" not in done.err
    assert lines[0].startswith("ehst: error: run failed at t = 0.5 s, component 'bad' "
                               "(CosimFailer) fmi2DoStep returned fmi2Discard")
    assert "pressure relief valve opened" in lines[0]
    _, data = read_results_csv(out / "results.csv")
    assert_array_equal(data[:, 1], np.arange(51))  # t = 0 .. 0.5 s
    assert (out / "notes.txt").read_text() == "keep me"
    assert (out / "metrics.json").read_text() == "{}"
    outcome = json.loads((out / "run.json").read_text())
    assert outcome["status"] == "failed" and outcome["failure"]["component"] == "bad"


@pytest.mark.parametrize("args,match", [
    (["run", "{scenario}", "--set", "src.scale=big"],
     r"--set src\.scale: components\.src\.parameters\.scale: expected a number"),
    (["run", "{scenario}", "--sett", "x"], r"unrecognized arguments: --sett x"),
    (["run", "{missing}"], r"missing\.toml: \(file\): cannot read the scenario"),
    (["run", "{scenario}", "--swap", "bad=Nothing.fmu"],
     r"--swap bad=Nothing\.fmu: components\.bad\.fmu: expected an FMU file, found none"),
    (["compare", "{scenario}", "--controllers", "smc"],
     r"components\.controller: compare swaps each controller into the component 'controller'"),
    (["frobnicate"], r"argument command: invalid choice: 'frobnicate'"),
], ids=["bad-set", "bad-option", "missing-file", "missing-fmu", "compare-no-metrics",
        "bad-command"])
@pytest.mark.subprocess
def test_input_errors_exit_2_with_one_line_and_write_nothing(scenario_file, tmp_path, ehst_cli,
                                                              args, match):
    scenario = scenario_file("failing", FAILING)
    out = tmp_path / "never"
    argv = [a.format(scenario=scenario, missing=tmp_path / "missing.toml") for a in args]
    if argv[0] in ("run", "compare"):
        argv += ["--out", str(out)]
    done = ehst_cli(*argv, subprocess=True)
    assert done.code == 2, done.err
    lines = done.lines
    assert len(lines) == 1 and lines[0].startswith("ehst: error: "), done.err
    assert "Traceback" not in done.err
    assert re.search(match, lines[0]), lines[0]
    assert not out.exists()


def test_algebraic_loop_is_an_input_error(scenario_file, tmp_path, ehst_cli):
    path = scenario_file("gain_loop", ["simulation.stop_time=0.1", "simulation.step_size=0.01"])
    out = tmp_path / "loop"
    assert ehst_cli("run", path, "--out", out).code == 2
    assert not out.exists()


def test_every_scenario_problem_gets_its_line(scenario_file, tmp_path, ehst_cli):
    text = template_text("failing").replace('to = "bad.u"', 'to = "bad.v"')
    text = text.replace("[components.src]", "[components.src]\nfmu_path = 1")
    path = scenario_file(text, FAILING + ["simulation.stop_time=-1"])
    refused = ehst_cli("run", path, "--out", tmp_path / "x")
    assert refused.code == 2
    lines = refused.lines
    assert [line.split(": ")[3] for line in lines] == [
        "simulation.stop_time", "components.src.fmu_path"]


@pytest.mark.subprocess
def test_success_prints_no_progress_when_not_a_terminal(scenario_file, tmp_path, ehst_cli):
    done = ehst_cli("run", scenario_file("reference_loop", LOOP), "--out", tmp_path / "o",
                    subprocess=True)
    assert done.code == 0 and done.err == ""


def test_progress_bar_on_a_terminal(scenario_file, tmp_path, ehst_cli, monkeypatch):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    printed = ehst_cli("run", scenario_file("reference_loop", LOOP), "--out", tmp_path / "o")
    assert printed.code == 0
    err = printed.err
    assert "\r" in err and "100.0 %" in err and "t = 1.000 s" in err


@pytest.mark.subprocess
def test_a_bad_controller_with_worker_processes_started_exits_2_with_one_line(
        scenario_file, tmp_path, test_fmus, ehst_cli):
    # with --jobs 2 the worker processes start before the controllers are checked: a
    # refused controller still ends the command with its one line, and nothing is written
    out = tmp_path / "never"
    done = ehst_cli("compare", scenario_file("reference_loop"), "--controllers",
                    f"{test_fmus['CosimGain']},nosuch", "--jobs", "2", "--out", out,
                    subprocess=True)
    assert done.code == 2, done.err
    assert len(done.lines) == 1 and "nosuch" in done.lines[0], done.err
    assert "Traceback" not in done.err
    assert not out.exists()


@pytest.mark.parametrize("jobs", ["1", pytest.param("2", marks=[pytest.mark.subprocess,
                                                                pytest.mark.slow])],
                         ids=["sequential", "two-processes"])
def test_compare_prints_tables_and_writes_comparison(scenario_file, tmp_path, test_fmus,
                                                     ehst_cli, jobs):
    path = scenario_file("reference_loop")  # no k: the delay has none
    out = tmp_path / "cmp"
    controllers = f"{test_fmus['CosimGain']},{test_fmus['CosimDelay']}"
    compared = ehst_cli("compare", path, "--controllers", controllers, "--out", out,
                        "--set", "reference.axes=1", "--jobs", jobs)
    assert compared.code == 0
    printed = compared.out
    assert "Table 2. Pose (mm)" in printed and "Table 5. Acceleration error (m/s^2)" in printed
    table3 = printed.split("Table 3. Pose error (mm)")[1].split("Table 4")[0]
    # default gain k = 2: error = ref - 2 ref = -ref, so max |error| on X = 1e-3 * 100 m = 100 mm
    assert "| CosimGain | 100 |" in table3
    # the delay: error = ref(t) - ref(t - h) = 1e-3 m = 1 mm at every step after the first
    assert "| CosimDelay | 1 | " in table3
    comparison = json.loads((out / "comparison.json").read_text())
    assert list(comparison) == ["CosimGain", "CosimDelay"]
    assert_allclose(comparison["CosimDelay"]["pose_error"]["X"]["max"], SCALE, rtol=1e-12)
    assert (out / "CosimGain" / "results.csv").exists()
    assert (out / "pose_X.png").exists()


def test_build_lists_the_built_fmus(monkeypatch, tmp_path, capsys):
    calls = []

    def fake_build_all(out_dir):
        calls.append(out_dir)
        return [out_dir / "A.fmu", out_dir / "B.fmu"]

    monkeypatch.setattr("ehst.fmi.build.build_all", fake_build_all)
    assert main(["build", "--out", str(tmp_path / "f")]) == 0
    assert calls == [tmp_path / "f"]
    assert capsys.readouterr().out.split() == [str(tmp_path / "f" / "A.fmu"),
                                               str(tmp_path / "f" / "B.fmu")]


@pytest.mark.parametrize("loader", [True, False], ids=["with-loader", "without"])
def test_build_says_when_its_fmus_load_in_python_hosts_only(monkeypatch, tmp_path, capsys,
                                                           loader):
    monkeypatch.setattr("ehst.fmi.build.build_all", lambda out_dir: [out_dir / "A.fmu"])
    monkeypatch.setattr("ehst.fmi.build.has_native_loader", lambda: loader)
    assert main(["build", "--out", str(tmp_path)]) == 0
    note = capsys.readouterr().err
    assert ("these FMUs load in Python hosts only" in note) is not loader


@pytest.mark.subprocess
def test_a_reader_that_stops_early_gets_no_error_line():
    # `ehst info --json EhstPlant | head -1`: stdout's pipe closes under the command (here it
    # is closed before it writes; the 19 kB of JSON overflow the 8 kB buffer), which is no
    # input error to report: no line, the shell's usual 128 + SIGPIPE (was "ehst: error:
    # Broken pipe", exit 2)
    import os
    import signal
    import subprocess

    from cli_kit import child_env, ehst_command

    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        done = subprocess.run(ehst_command("info", "--json", "EhstPlant"), stdout=write_end,
                              stderr=subprocess.PIPE, text=True, timeout=120, env=child_env())
    finally:
        os.close(write_end)
    assert (done.returncode, done.stderr) == (128 + signal.SIGPIPE, "")
