"""Metrics against closed forms: sine peaks/RMS, a known gain and delay in the FRF and PSD."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.analysis.metrics import AXES, peak_and_rms, segment_length, tracking_metrics

FS = 1000.0  # Hz
T = np.arange(10_000) / FS  # 10 s: ten whole periods of 1 Hz


def six(columns: dict) -> np.ndarray:
    """(samples, 6) with the given axis columns, zeros elsewhere."""
    out = np.zeros((len(T), 6))
    for axis, values in columns.items():
        out[:, AXES.index(axis)] = values
    return out


def test_sine_peak_rms_and_error_of_a_half_gain_response():
    amplitude = 2e-3  # m
    ref = six({"X": amplitude * np.sin(2 * np.pi * T), "Z": -amplitude * np.sin(2 * np.pi * T)})
    omega2 = (2 * np.pi) ** 2
    metrics = tracking_metrics(T, ref, 0.5 * ref, -omega2 * ref, -0.5 * omega2 * ref)
    # rtol 1e-12: whole periods make mean(sin^2) = 1/2 up to rounding; sample k = 250 is the peak
    for axis in ("X", "Z"):
        assert_allclose(metrics["reference_pose"][axis]["max"], amplitude, rtol=1e-12)
        assert_allclose(metrics["reference_pose"][axis]["rms"], amplitude / np.sqrt(2),
                        rtol=1e-12)
        assert_allclose(metrics["pose_error"][axis]["max"], amplitude / 2, rtol=1e-12)
        assert_allclose(metrics["pose_error"][axis]["rms"], amplitude / 2 / np.sqrt(2),
                        rtol=1e-12)
        assert_allclose(metrics["acc"][axis]["max"], 0.5 * omega2 * amplitude, rtol=1e-12)
    assert metrics["pose"]["Y"] == {"max": 0.0, "rms": 0.0}
    assert metrics["frf"]["Y"] is None and metrics["acc_psd_deviation_db"]["Rz"] is None
    assert metrics["settings"]["active_axes"] == ["X", "Z"]


def test_frf_and_psd_of_a_known_gain_and_delay():
    rng = np.random.default_rng(7)
    n, fs, gain, lag = 20_000, 2000.0, 0.8, 5  # samples, Hz, -, samples
    time = np.arange(n) / fs
    x = rng.standard_normal(n + lag)
    reference = x[lag:]
    response = gain * x[:-lag]  # response(t) = gain * reference(t - lag / fs)
    ref6 = np.zeros((n, 6))
    res6 = np.zeros((n, 6))
    ref6[:, 0], res6[:, 0] = reference, response
    metrics = tracking_metrics(time, ref6, res6, ref6, gain * ref6, band_hz=(0.1, 10.0))
    frf = metrics["frf"]["X"]
    # the delay is 5 samples of a 4096-sample segment: H1 is biased low by about
    # 5 / 4096 = 0.12 % in magnitude, so 1 % bounds it with margin; the phase is unbiased and
    # only the random leakage of the 5 unmatched samples perturbs it (1 % on the delay)
    assert metrics["settings"]["nperseg"] == 4096
    assert_allclose(frf["amplitude_ratio"]["mean"], gain, rtol=1e-2)
    assert_allclose(frf["delay_s"], lag / fs, rtol=1e-2)
    assert frf["phase_deg"]["max"] < 0  # the response lags everywhere in the band
    assert frf["f_max_hz"] <= 10.0 and frf["f_min_hz"] >= 0.1
    # a pure gain on acceleration: PSD ratio gain^2 in every bin (rounding only)
    psd = metrics["acc_psd_deviation_db"]["X"]
    assert_allclose([psd["mean"], -psd["max_abs"]], 2 * [20 * np.log10(gain)], rtol=1e-9)


def test_peak_is_of_the_absolute_value():
    values = np.zeros((3, 6))
    values[:, 1] = [0.1, -0.3, 0.2]
    stats = peak_and_rms(values)
    assert stats["Y"]["max"] == pytest.approx(0.3, rel=1e-15)
    assert stats["Y"]["rms"] == pytest.approx(np.sqrt((0.01 + 0.09 + 0.04) / 3), rel=1e-14)


def test_start_time_drops_the_transient():
    ref = six({"X": np.where(T < 1.0, 5.0, 1.0)})
    metrics = tracking_metrics(T, ref, ref, ref, ref, start_time=1.0)
    assert metrics["reference_pose"]["X"] == {"max": 1.0, "rms": 1.0}
    assert metrics["settings"]["samples"] == 9000


@pytest.mark.parametrize("n,expected", [(20_001, 4096), (1000, 128), (100, 64), (40, 40)],
                         ids=["paper-run", "short", "floor", "tiny"])
def test_segment_length(n, expected):
    assert segment_length(n) == expected
