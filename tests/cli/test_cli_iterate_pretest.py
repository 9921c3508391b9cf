"""``ehst iterate --pretest``: bad options, a pre-test drive the interlocks refuse, and the
first drive as the inverse-corrected target, end to end."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
SPECIMEN = SCENARIOS / "elcentro_specimen.toml"
SHORT = ["--set", "simulation.stop_time=4", "--set", "reference.duration=4"]


@pytest.mark.parametrize("args, message", [
    (["--pretest-level", "0"], "--pretest-level: expected MM > 0, got 0"),
    (["--pretest-level", "nan"], "--pretest-level: expected MM > 0, got nan"),
    (["--pretest-band", "40,0.5"], "--pretest-band: expected LOW,HIGH in Hz with 0 < LOW < "
     "HIGH, got '40,0.5'"),
    (["--pretest-band", "1"], "--pretest-band: expected LOW,HIGH"),
    (["--pretest-band", "0.5,1200"], "--pretest-band: expected HIGH below the Nyquist "
     "frequency 1000 Hz, got 1200"),
    (["--pretest-duration", "4"], "--pretest-duration: expected S >= 8"),
], ids=["zero-level", "nan-level", "band-reversed", "band-one-value", "band-above-nyquist",
        "too-short"])
def test_bad_pretest_options_get_one_line_exit_2_and_nothing_written(tmp_path, ehst_cli, args,
                                                                     message):
    out = tmp_path / "out"
    printed = ehst_cli("iterate", SPECIMEN, "--iterations", "2", "--pretest", *args,
                       "--out", out)
    assert printed.code == 2
    errors = [line for line in printed.err.splitlines() if line.startswith("ehst: error:")]
    assert len(errors) == 1 and message in errors[0], printed.err
    assert "Traceback" not in printed.err
    assert not out.exists()


def interlocked(tmp_path) -> Path:
    """elcentro.toml (which fits the 45-mm interlock: 0.3 of El Centro needs 44.8 mm) with a
    stroke interlock at 90 % of the stroke, the record paths made absolute."""
    text = (SCENARIOS / "elcentro.toml").read_text()
    text = text.replace('"records/', f'"{SCENARIOS.as_posix()}/records/')
    text += '\n[interlocks]\n[[interlocks.limit]]\nvariable = "plant.x_act"\nmax_abs = 0.045\n'
    path = tmp_path / "interlocked.toml"
    path.write_text(text)
    return path


def test_a_pretest_drive_beyond_the_interlock_is_refused_with_one_line_nothing_lost(
        tmp_path, ehst_cli):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("kept")  # what the folder held before
    printed = ehst_cli("iterate", interlocked(tmp_path), "--iterations", "2", "--pretest",
                       "--pretest-level", "30", "--out", out)
    assert printed.code == 2, printed.err
    errors = [line for line in printed.err.splitlines() if line.startswith("ehst: error:")]
    assert len(errors) == 1 and "Traceback" not in printed.err
    assert errors[0].startswith("ehst: error: the pre-test drive (pink noise at 30 mm RMS on "
                                "0.5-40 Hz) cannot be played: it needs "), errors[0]
    assert "of stroke on " in errors[0] and "interlocks.limit[0]'s 45 mm" in errors[0]
    assert "(set --pretest-level)" in errors[0]
    fits = float(errors[0].split("the largest level that fits is ")[1].split(" mm")[0])
    assert 3.0 < fits < 30.0  # the default 3 mm fits, 30 mm does not
    assert (out / "notes.txt").read_text() == "kept"
    assert not (out / "pretest" / "results.csv").exists()  # nothing ran
    assert not (out / "pass_1").exists() and not (out / "iteration.json").exists()


def test_a_pretest_stopped_by_an_interlock_exits_as_ehst_run_does_nothing_lost(tmp_path,
                                                                              ehst_cli):
    # a pose-error interlock no drive meets (the record check cannot foresee it): the
    # pre-test's run trips at once; the exit code is ehst run's for a trip (3)
    text = (SCENARIOS / "elcentro.toml").read_text().replace(
        '"records/', f'"{SCENARIOS.as_posix()}/records/')
    path = tmp_path / "tight.toml"
    path.write_text(text + "\n[interlocks]\npose_error_max = 1e-9\n")
    out = tmp_path / "out"
    printed = ehst_cli("iterate", path, "--iterations", "2", "--pretest", "--out", out)
    assert printed.code == 3, printed.err
    errors = [line for line in printed.err.splitlines() if line.startswith("ehst: error:")]
    assert len(errors) == 1 and errors[0].startswith("ehst: error: the pre-test: "), errors
    assert "Traceback" not in printed.err
    assert (out / "pretest" / "run.json").exists()  # the tripped run, as ehst run keeps it
    assert not (out / "pass_1").exists() and not (out / "iteration.json").exists()


@pytest.mark.slow
def test_the_first_drive_is_the_inverse_corrected_target(tmp_path, ehst_cli):
    from ehst.drive_iteration.first_drive import inverse_corrected_target
    from ehst.drive_iteration.pretest_frf import pretest_estimate
    from ehst.drive_iteration.scenario_passes import ScenarioPasses
    from ehst.drive_iteration.targets import drive_base, target_of
    from ehst.runs.loading import load_any

    out = tmp_path / "it"
    printed = ehst_cli("iterate", SPECIMEN, "--iterations", "1", "--pretest",
                       "--pretest-duration", "8", *SHORT, "--out", out)
    assert printed.code == 0, printed.err
    assert printed.out.startswith("pre-test: X |H| ")
    for name in ("results.csv", "metrics.json", "frf.csv", "frf.png", "drive/x.csv"):
        assert (out / "pretest" / name).exists(), name
    # the pre-test's run is also a test ehst identify reads: currents, strokes and the rest
    from ehst.identify.data import read_recorded_test

    recorded = read_recorded_test(out / "pretest" / "results.csv")
    assert all(recorded.has(name) for name in ("i_valve", "x_act", "a_act", "p_load", "f_act"))
    assert recorded.duration == pytest.approx(8.0)
    data = json.loads((out / "iteration.json").read_text())
    assert data["pretest"]["level_m"] == 3e-3 and data["pretest"]["duration_s"] == 8.0
    # the pass-1 drive, recomputed here from the pre-test's own recorded run
    passes = ScenarioPasses(load_any(SPECIMEN, [s for s in SHORT if s != "--set"]),
                            tmp_path / "unused")
    run = np.genfromtxt(out / "pretest" / "results.csv", delimiter=",", names=True)
    played = np.column_stack([run[f"referenceacc_ref{c}"] for c in (1, 2, 3)])
    achieved = np.column_stack([run[f"mappingacc{c}"] for c in (1, 2, 3)])
    frf = pretest_estimate(played, achieved, passes.dt)
    target = target_of(passes, 8001)
    corrected = inverse_corrected_target(target, frf, 0.1, 0.5, (0.2, 50.0),
                                         passes.correction_window(8001))
    expected = drive_base(passes, 8001)
    expected[:8001] += corrected - target
    drive = np.loadtxt(out / "drive_1" / "x.csv", delimiter=",")[:, 1]
    # 1e-9 of the peak: results.csv holds the pre-test's signals to 10 significant digits
    tolerance = 1e-9 * np.abs(expected).max()
    assert np.abs(drive - expected[:, 0]).max() <= tolerance
    # and the raw target is far outside it (AISMC's |H| departs from 1 by a few % at
    # 10-40 Hz): a pass 1 that plays the raw target fails the line above
    assert np.abs(expected[:8001, 0] - target[:, 0]).max() > 1e4 * tolerance
