"""Response spectra in run_metrics (only when asked) and their figure."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from ehst.analysis.metrics import run_metrics
from ehst.analysis.plots import save_spectrum_plots
from ehst.analysis.response_spectrum import octave_frequencies, response_spectra
from ehst.scenario.model import MetricsSpec

DT = 5e-4


class ColumnResult:
    """The part of RunResult that run_metrics reads, over in-memory (samples, 6) signals."""

    def __init__(self, time, signals: dict):
        self.time = time
        self._columns = {f"{name}[{k + 1}]": values[:, k]
                         for name, values in signals.items() for k in range(6)}

    def columns_of(self, name):
        return [c for c in self._columns if c.startswith(f"{name}[")]

    def column(self, name):
        return self._columns[name]


def shaking_run(response_gain=(1.0, 1.0, 1.0)):
    """4 s of band-limited motion on X, Y, Z (Rx..Rz idle); the response's acceleration is
    the reference's times ``response_gain`` per axis."""
    rng = np.random.default_rng(7)
    time = np.arange(0.0, 4.0, DT)
    acc = np.zeros((time.size, 6))
    kernel = np.hanning(81) / np.hanning(81).sum()
    for i in range(3):
        acc[:, i] = np.convolve(rng.standard_normal(time.size), kernel, mode="same")
    pose = np.cumsum(np.cumsum(acc, axis=0), axis=0) * DT * DT
    achieved = acc * np.array([*response_gain, 1.0, 1.0, 1.0])
    return ColumnResult(time, {"reference.pose_ref": pose, "mapping.pose": pose,
                               "reference.acc_ref": acc, "mapping.acc": achieved})


SPEC = MetricsSpec(enabled=True, response_spectrum=True)


def test_spectra_are_off_unless_asked():
    out = run_metrics(shaking_run(), MetricsSpec(enabled=True))
    assert "response_spectrum" not in out and "response_spectrum" not in out["settings"]


def test_metrics_carry_rrs_trs_and_the_band_check_per_translational_axis():
    run = shaking_run((1.0, 1.2, 0.8))
    out = run_metrics(run, SPEC)
    spectra = out["response_spectrum"]
    assert set(spectra) == {"X", "Y", "Z"}
    f = octave_frequencies(1.0, 33.0)
    expected_y = response_spectra(run.column("reference.acc_ref[2]"),
                                  run.column("mapping.acc[2]"),
                                  float(np.median(np.diff(run.time))), f)
    assert spectra["Y"] == expected_y
    assert spectra["X"]["passed"] and spectra["X"]["max_pct"] == 0.0
    assert spectra["Y"]["passed"] and spectra["Y"]["worst_pct"] == pytest.approx(20.0)
    assert not spectra["Z"]["passed"] and spectra["Z"]["worst_pct"] == pytest.approx(-20.0)
    assert out["settings"]["response_spectrum"] == {
        "damping": 0.05, "frequencies_hz": [1.0, 33.0], "band_pct": [-10.0, 30.0]}
    json.dumps(out)  # JSON-able


def test_damping_frequencies_and_band_are_the_specs():
    spec = dataclasses.replace(SPEC, response_spectrum_damping=0.02,
                               response_spectrum_frequencies=(2.0, 8.0),
                               response_spectrum_band=(-25.0, 25.0))
    out = run_metrics(shaking_run((1.0, 1.2, 0.8)), spec)["response_spectrum"]
    assert out["X"]["frequencies_hz"] == octave_frequencies(2.0, 8.0).tolist()
    assert out["Z"]["passed"] and out["Y"]["passed"]  # +-20 % inside +-25 %
    default = run_metrics(shaking_run(), SPEC)["response_spectrum"]["X"]
    two_pct = run_metrics(shaking_run(), spec)["response_spectrum"]["X"]
    assert two_pct["rrs"][0] > default["rrs"][default["frequencies_hz"].index(2.0)]


def test_spectrum_figure_is_written_per_axis(tmp_path):
    spectra = {"AISMC": run_metrics(shaking_run((1.0, 1.2, 0.8)), SPEC)["response_spectrum"]}
    paths = save_spectrum_plots(tmp_path, spectra, (-10.0, 30.0), 0.05)
    assert [p.name for p in paths] == [f"response_spectrum_{a}.png" for a in "XYZ"]
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000


def test_compare_tables_give_pass_fail_and_worst_deviation_per_axis():
    from ehst.analysis.paper_tables import markdown_tables

    comparison = {"Good": run_metrics(shaking_run(), SPEC),
                  "Low on Z": run_metrics(shaking_run((1.0, 1.2, 0.8)), SPEC)}
    text = markdown_tables(comparison)
    lines = {line.split("|")[1].strip(): line for line in text.splitlines()
             if line.startswith("| ") and ("pass" in line or "FAIL" in line)}
    good = [c.strip() for c in lines["Good"].split("|")[2:-1]]
    low = [c.strip() for c in lines["Low on Z"].split("|")[2:-1]]
    assert good[0::3] == ["pass", "pass", "pass"] and good[1] == "+0.0"
    assert low[0::3] == ["pass", "pass", "FAIL"] and low[4] == "+20.0" and low[7] == "-20.0"
    assert "-10 % / +30 %" in text
    assert "Response spectra" not in markdown_tables(
        {"Good": run_metrics(shaking_run(), MetricsSpec(enabled=True))})
