"""The numpy Welch estimator against scipy.signal.welch / csd (the estimator it replaces)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from ehst.analysis.spectra import hann_periodic, welch_spectra


def _signals(n, seed=0):
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.normal(size=n)) + 3.0  # an offset: each segment's mean is removed
    y = np.convolve(x, [0.2, 0.5, 0.3], mode="same") + 0.1 * rng.normal(size=n)
    return x, y


@pytest.mark.parametrize("n, nperseg", [(20_001, 4096), (1000, 256), (63, 63), (65, 64),
                                        (5000, 5000)],
                         ids=["paper", "short", "odd-whole", "just-one", "one-segment"])
def test_matches_scipy(n, nperseg):
    x, y = _signals(n)
    fs = 2000.0
    f, pxx, pyy, pxy = welch_spectra(x, y, fs, nperseg)
    f_s, pxx_s = signal.welch(x, fs=fs, nperseg=nperseg)
    _, pyy_s = signal.welch(y, fs=fs, nperseg=nperseg)
    _, pxy_s = signal.csd(x, y, fs=fs, nperseg=nperseg)
    np.testing.assert_array_equal(f, f_s)
    # rounding only: the same sums in another order and another FFT implementation
    for got, want in ((pxx, pxx_s), (pyy, pyy_s), (pxy, pxy_s)):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.max(np.abs(want)))


def test_auto_spectrum_alone():
    x, _ = _signals(4000, seed=2)
    f, pxx, pyy, pxy = welch_spectra(x, None, 100.0, 512)
    assert pyy is None and pxy is None
    np.testing.assert_allclose(pxx, signal.welch(x, fs=100.0, nperseg=512)[1], rtol=1e-12)


def test_window_is_scipys_periodic_hann():
    np.testing.assert_allclose(hann_periodic(64), signal.get_window("hann", 64), atol=1e-15)


def test_a_sine_lands_in_its_bin_with_its_power():
    # closed form: a sine of amplitude a at a bin centre has total power a^2/2
    fs, n, nperseg, a = 1000.0, 8192, 1024, 0.3
    t = np.arange(n) / fs
    f, pxx, _, _ = welch_spectra(a * np.sin(2 * np.pi * 125.0 * t), None, fs, nperseg)
    assert f[np.argmax(pxx)] == 125.0
    # the Hann window spreads a bin-centred line over 3 bins and nothing else (Parseval):
    # their sum times the bin width is the sine's power, one-sided
    k = int(np.argmax(pxx))
    assert np.sum(pxx[k - 1:k + 2]) * (fs / nperseg) == pytest.approx(a**2 / 2, rel=1e-9)


def test_segment_longer_than_the_signal_is_refused():
    with pytest.raises(ValueError, match="nperseg = 100: expected 1..50"):
        welch_spectra(np.zeros(50), None, 1.0, 100)
