"""ehst run/compare with records: the pre-run demand, the refusal, the spectra and figures."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ehst.cli import main

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
ELCENTRO = str(SCENARIOS / "elcentro.toml")


def test_record_too_strong_is_refused_with_one_line_before_anything_is_written(tmp_path,
                                                                              capsys):
    out = tmp_path / "out"
    assert main(["run", ELCENTRO, "--out", str(out), "--set", "reference.scale=1.0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    refused = [line for line in err if line.startswith("ehst: error")]
    assert len(refused) == 1
    assert "149.4 mm of stroke on y1" in refused[0] and "0.3348" in refused[0]
    assert not out.exists()


@pytest.mark.parametrize("key, value", [("response_spectrum_damping", "1.5"),
                                        ("response_spectrum_frequencies", "[33, 1]")])
def test_bad_spectrum_setting_is_one_line_and_exit_2(tmp_path, capsys, key, value):
    out = tmp_path / "out"
    assert main(["run", ELCENTRO, "--out", str(out), "--set", f"metrics.{key}={value}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"metrics.{key}" in err[0]
    assert not out.exists()


@pytest.mark.slow
def test_run_prints_the_demand_and_writes_spectra_and_their_figures(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", ELCENTRO, "--out", str(out), "--plot",
                 "--set", "simulation.stop_time=1.0", "--set", "reference.duration=1.0",
                 "--set", "metrics.response_spectrum_frequencies=[2.0, 20.0]"]) == 0
    captured = capsys.readouterr()
    assert "record at scale 0.3 needs" in captured.err and "largest scale that fits" in (
        captured.err)
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics["response_spectrum"]) == {"X", "Y", "Z"}
    assert metrics["response_spectrum"]["Z"]["frequencies_hz"][0] == 2.0
    for axis in "XYZ":
        assert (out / f"response_spectrum_{axis}.png").stat().st_size > 10_000
