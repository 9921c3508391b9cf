"""``ehst iterate``: input errors, and a short drive iteration end to end."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SPECIMEN = ROOT / "scenarios" / "elcentro_specimen.toml"


@pytest.mark.parametrize("args, message", [
    (["--iterations", "0"], "--iterations: expected N >= 1, got 0"),
    (["--iterations", "3", "--gain", "0"], "--gain: expected G in (0, 1], got 0"),
    (["--iterations", "3", "--gain", "1.5"], "--gain: expected G in (0, 1], got 1.5"),
    (["--iterations", "3", "--gain", "nan"], "--gain: expected G in (0, 1], got nan"),
    (["--iterations", "3", "--set", "specimen.mass_2=-5"],
     "components.specimen: parameter 'mass_2' = -5.0 kg: expected a finite value > 0"),
    (["--iterations", "3", "--set", "specimen.storeys=7"],
     "'storeys' = 7 is out of range: expected an integer in [1, 4]"),
    (["--iterations", "3", "--min-coherence", "1"],
     "--min-coherence: expected C in (0, 1), got 1"),
    (["--iterations", "3", "--min-coherence", "-0.1"],
     "--min-coherence: expected C in (0, 1), got -0.1"),
    (["--iterations", "2", "--set", "simulation.stop_time=3"],
     "--iterations 2: a pass of 3 s is shorter than the FRF estimate's segment of 4 s"),
], ids=["no-iterations", "zero-gain", "gain-above-1", "nan-gain", "bad-specimen-mass",
        "too-many-storeys", "coherence-1", "negative-coherence", "pass-shorter-than-a-segment"])
def test_bad_input_gets_one_line_exit_2_and_nothing_written(tmp_path, ehst_cli, args,
                                                             message):
    out = tmp_path / "out"
    printed = ehst_cli("iterate", SPECIMEN, *args, "--out", out)
    assert printed.code == 2
    errors = [line for line in printed.err.splitlines() if line.startswith("ehst: error:")]
    assert len(errors) == 1 and message in errors[0]
    assert "Traceback" not in printed.err
    assert not out.exists()


def test_a_scenario_that_plays_no_record_is_refused(tmp_path, ehst_cli):
    out = tmp_path / "out"
    printed = ehst_cli("iterate", ROOT / "scenarios" / "sine.toml", "--iterations", "2",
                       "--out", out)
    assert printed.code == 2
    assert "needs one Reference playing records" in printed.err
    assert not out.exists()


def test_run_refuses_a_bad_specimen_parameter_before_writing(tmp_path, ehst_cli):
    out = tmp_path / "out"
    printed = ehst_cli("run", SPECIMEN, "--set", "specimen.damping_ratio=2.0", "--out", out)
    assert printed.code == 2
    assert "parameter 'damping_ratio' = 2.0: expected 0 <= value < 1" in printed.err
    assert not out.exists()


@pytest.mark.slow
def test_two_passes_write_drives_runs_and_iteration_json(tmp_path, ehst_cli):
    out = tmp_path / "it"
    short = ["--set", "simulation.stop_time=4", "--set", "reference.duration=4"]
    printed = ehst_cli("iterate", SPECIMEN, "--swap", "controller=ThreeState", "--iterations",
                       "2", "--gain", "0.5", *short, "--out", out)
    assert printed.code == 0
    lines = [line for line in printed.out.splitlines() if line.startswith("iteration ")]
    assert len(lines) == 2 and "X " in lines[0] and "TRS" in lines[0]
    data = json.loads((out / "iteration.json").read_text())
    assert [p["iteration"] for p in data["iterations"]] == [1, 2]
    for entry in data["iterations"]:
        assert set(entry["axes"]) == {"X", "Y", "Z"}
    # the second drive is a record the Reference plays, at scale 1 from t = 0
    reference = json.loads((out / "drive_2" / "reference.json").read_text())["parameters"]
    assert reference["record_x"] == "x.csv" and reference["scale"] == 1.0
    drive = np.loadtxt(out / "drive_2" / "x.csv", delimiter=",")
    assert drive.shape == (8001 + 10000, 2)  # every 0.5 ms over the 4-s run and a 5-s pad
    # the correction is weighted by the Reference's fade window, 0 at both ends of the
    # record: there, and over the pad, the second drive is the drive base (the record's
    # unfaded motion, drive_iteration.targets), to the CSV's 17 digits
    from ehst.drive_iteration.scenario_passes import ScenarioPasses
    from ehst.drive_iteration.targets import drive_base
    from ehst.runs.loading import load_any

    scenario = load_any(SPECIMEN, [s for s in short if s != "--set"])
    base = drive_base(ScenarioPasses(scenario, tmp_path / "unused"), 8001)[:, 0]
    ends = np.r_[0, 8000:18001]
    assert np.abs(drive[ends, 1] - base[ends]).max() <= 1e-15
    assert np.abs(drive[1:8000, 1] - base[1:8000]).max() > 1e-6  # corrected in between
    assert (out / "drive_1" / "RSN6_IMPVALL.I_I-ELC180-hor1.AT2").exists()
    for k in (1, 2):
        assert (out / f"pass_{k}" / "results.csv").exists()
        assert (out / f"pass_{k}" / "metrics.json").exists()
    assert (out / "iteration_convergence.png").exists() and (out / "iteration_trs.png").exists()
