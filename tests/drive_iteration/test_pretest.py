"""The pre-test's pink noise, its FRF against a plant of known FRF, the first drive and the
pseudoinverse law (pure numpy, closed forms)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.signal import bilinear, freqz, lfilter

from ehst.analysis.spectra import welch_spectra
from ehst.drive_iteration.first_drive import inverse_corrected_target
from ehst.drive_iteration.pretest_frf import predicted_response, pretest_estimate
from ehst.drive_iteration.pretest_signal import (
    PretestSettings,
    pink_acceleration_rms,
    pretest_drive,
    raised_cosine_fade,
)
from ehst.drive_iteration.pseudoinverse import (
    diagonal_pseudoinverse,
    pseudoinverse,
    pseudoinverse_drive,
)

DT = 1e-3  # s
BAND = (0.2, 50.0)  # Hz, the correction band


def second_order(frequency, damping):
    """Digital (b, a) of w^2 / (s^2 + 2 zeta w s + w^2) by the bilinear transform."""
    w = 2 * math.pi * frequency
    return bilinear([w * w], [1.0, 2 * damping * w, w * w], fs=1 / DT)


def unfaded(settings):
    return PretestSettings(settings.level, settings.band_hz, settings.duration, 0.0,
                           settings.seed)


def test_the_noise_is_pink_in_its_band_and_silent_outside():
    settings = PretestSettings(duration=40.0)
    drive = pretest_drive(unfaded(settings), DT, 1)[:, 0]
    f, power, _, _ = welch_spectra(drive, None, 1 / DT, 4000)
    inside = (f >= 1.0) & (f <= 35.0)
    slope = np.polyfit(np.log(f[inside]), np.log(power[inside]), 1)[0]
    # a PSD c / f has slope -1 in log-log; 0.05: the Welch estimate's scatter over ~140
    # lines of ~19 averages (white noise, the bug "not shaped", gives 0)
    assert slope == pytest.approx(-1.0, abs=0.05)
    assert power[f > 45.0].max() < 1e-3 * power[inside].min()  # the Hann window's leakage


def test_the_level_is_the_displacement_rms_and_sets_the_acceleration_rms():
    settings = PretestSettings(level=3e-3, band_hz=(0.5, 40.0), duration=160.0)
    drive = pretest_drive(unfaded(settings), DT, 2)
    # closed form for a PSD c / f: 0.124 m/s2 at 3 mm on 0.5-40 Hz; 2 %: the lines' sum
    # (1/160 Hz apart) against the integral, whose f^-5 displacement weighs the band's lowest
    # lines (~2 df / f1 in variance); the bug "white, not pink" is 60 % off
    expected = pink_acceleration_rms(3e-3, (0.5, 40.0))
    assert expected == pytest.approx(0.1239, rel=1e-3)
    assert_allclose(np.sqrt(np.mean(drive**2, axis=0)), expected, rtol=0.02)
    spectrum = np.fft.rfft(drive[:, 0])
    f = np.fft.rfftfreq(drive.shape[0], DT)
    displacement = np.fft.irfft(np.where(f > 0, -spectrum / (2 * np.pi * np.where(f > 0, f, 1))
                                         ** 2, 0.0), drive.shape[0])
    assert np.sqrt(np.mean(displacement**2)) == pytest.approx(3e-3, rel=1e-9)


def test_the_drive_is_seeded_independent_per_axis_and_faded():
    settings = PretestSettings(duration=10.0, fade=1.0)
    drive = pretest_drive(settings, DT, 3)
    assert np.array_equal(drive, pretest_drive(settings, DT, 3))
    other = pretest_drive(PretestSettings(duration=10.0, fade=1.0, seed=2), DT, 3)
    assert not np.allclose(drive, other)
    # independent: 10 s of a noise whose power sits at its lowest lines has few degrees of
    # freedom, so the sample correlation scatters (measured 0.11); one noise twice gives 1
    assert abs(np.corrcoef(drive[:, 0], drive[:, 1])[0, 1]) < 0.3
    assert np.all(drive[0] == 0.0) and np.all(drive[-1] == 0.0)
    window = raised_cosine_fade(drive.shape[0], DT, 1.0)
    assert window[500] == pytest.approx(0.5) and np.all(window[1000:-1001] == 1.0)


def test_the_pretest_frf_is_the_plants_known_frf():
    # a 12-Hz, 30 %-damped plant (a table's roll-off) and a 6-Hz, 20 %-damped resonance
    # driven by the 40-s pre-test noise; H1 against freqz in closed form
    plants = [second_order(12.0, 0.3), second_order(6.0, 0.2)]
    drive = pretest_drive(PretestSettings(duration=40.0), DT, 2)
    achieved = np.column_stack([lfilter(b, a, drive[:, i]) for i, (b, a) in enumerate(plants)])
    frf = pretest_estimate(drive, achieved, DT)
    inside = (frf.frequencies >= 1.0) & (frf.frequencies <= 35.0)
    for i, (b, a) in enumerate(plants):
        _, exact = freqz(b, a, worN=frf.frequencies[inside], fs=1 / DT)
        estimate = frf.response()[inside, i]
        # 6 % of |H|: the Hann window's leakage bias over 0.25-Hz lines (measured up to
        # 4.6 % at the 6-Hz peak, 2.4 Hz wide); the noise-free plant has no random error
        # beyond it (coherence > 0.97 says the same)
        assert_allclose(estimate, exact, rtol=0.06)
        assert frf.coherence()[inside, i].min() > 0.97


def test_output_noise_lowers_the_coherence_as_the_closed_form_says():
    # white measurement noise of PSD N on the achieved: gamma^2 = S / (S + N), S = |H|^2 S_dd
    b, a = second_order(12.0, 0.3)
    drive = pretest_drive(PretestSettings(duration=40.0), DT, 1)
    rng = np.random.default_rng(5)
    sigma = 0.4  # m/s2 RMS over 500 Hz: N = 2 sigma^2 dt
    achieved = lfilter(b, a, drive, axis=0) + sigma * rng.standard_normal(drive.shape)
    frf = pretest_estimate(drive, achieved, DT)
    lines = (frf.frequencies > 4.0) & (frf.frequencies < 6.0)
    _, h = freqz(b, a, worN=frf.frequencies[lines], fs=1 / DT)
    signal = np.abs(h) ** 2 * frf.drive_power[lines, 0]
    expected = np.mean(signal / (signal + 2 * sigma**2 * DT))
    # 0.04: the mean over 4-6 Hz (7 lines) of an estimate from 19 half-overlapping averages
    # (one line scatters by ~0.1; over seeds 0-3 the mean was within 0.025)
    assert np.mean(frf.coherence()[lines, 0]) == pytest.approx(expected, abs=0.04)
    assert expected < 0.8  # the noise matters there: the test can fail


def test_the_first_drive_is_the_target_through_the_inverse():
    # on the plant H the first drive D1 = T + Hinv (T - H T) plays the target: H D1 ~ T
    b, a = second_order(12.0, 0.3)
    drive = pretest_drive(PretestSettings(duration=40.0, band_hz=(0.2, 45.0)), DT, 1)
    frf = pretest_estimate(drive, lfilter(b, a, drive, axis=0), DT)
    rng = np.random.default_rng(3)
    t = np.arange(20000) * DT
    target = (np.sin(2 * np.pi * 3.0 * t) + 0.5 * np.sin(2 * np.pi * 9.0 * t + 1.0)
              + 0.3 * np.sin(2 * np.pi * 15.0 * t + rng.uniform(0, 6)))[:, None]
    target *= raised_cosine_fade(t.size, DT, 1.0)[:, None]
    first = inverse_corrected_target(target, frf, 0.01, 0.5, BAND)
    middle = slice(2000, -2000)  # away from the ends, which the inverse's spread reaches
    played = lfilter(b, a, first, axis=0)
    raw = lfilter(b, a, target, axis=0)
    error = np.sqrt(np.mean((played - target)[middle] ** 2) / np.mean(target[middle] ** 2))
    raw_error = np.sqrt(np.mean((raw - target)[middle] ** 2) / np.mean(target[middle] ** 2))
    assert raw_error > 0.2  # the raw target is played 20 % off (the plant's lag)
    assert error < 0.02  # the inverse-corrected one within 2 % (the FRF's bias)
    assert_allclose(predicted_response(target, frf, BAND, 0.5)[middle], raw[middle],
                    atol=0.02 * np.abs(raw).max())


def test_where_the_pretest_saw_nothing_the_first_drive_is_the_raw_target():
    b, a = second_order(12.0, 0.3)
    drive = pretest_drive(PretestSettings(duration=40.0, band_hz=(0.5, 5.0)), DT, 1)
    noise = 0.05 * np.random.default_rng(2).standard_normal(drive.shape)  # m/s2, sensors
    frf = pretest_estimate(drive, lfilter(b, a, drive, axis=0) + noise, DT)
    t = np.arange(20000) * DT
    target = (np.sin(2 * np.pi * 20.0 * t) * raised_cosine_fade(t.size, DT, 1.0))[:, None]
    first = inverse_corrected_target(target, frf, 0.01, 0.5, BAND)
    # no coherence at 20 Hz (the drive stops at 5 Hz, the sensors' noise remains): no
    # correction there (1e-5 of the peak: measured 5e-6, the fade's spectral spread towards 5 Hz)
    assert_allclose(first, target, atol=1e-5 * np.abs(target).max())


def test_the_pseudoinverse_drops_the_singular_values_below_the_cutoff():
    # H = U diag(2, 0.1) V^H at one line: cutoff 0.1 drops 0.1 (< 0.1 x 2), so
    # H^+ = V diag(1/2, 0) U^H; cutoff 0.01 keeps it: H^+ = H^-1
    u = np.array([[1, 1], [1, -1]]) / math.sqrt(2)
    v = np.array([[1, 1j], [1j, 1]]) / math.sqrt(2)
    h = (u @ np.diag([2.0, 0.1]) @ v.conj().T)[None]
    expected = v @ np.diag([0.5, 0.0]) @ u.conj().T
    assert_allclose(pseudoinverse(h, 0.1)[0], expected, atol=1e-12)
    assert_allclose(pseudoinverse(h, 0.01)[0], np.linalg.inv(h[0]), atol=1e-12)
    diag = diagonal_pseudoinverse(np.array([[2.0, 0.1j, -1.0]]), 0.1)
    assert_allclose(diag, [[0.5, 0.0, -1.0]], atol=1e-12)  # 0.1 < 0.1 * 2: dropped


def test_the_pseudoinverse_drive_recovers_a_known_drive():
    b, a = second_order(12.0, 0.3)
    noise = pretest_drive(PretestSettings(duration=40.0, band_hz=(0.2, 45.0)), DT, 1)
    frf = pretest_estimate(noise, lfilter(b, a, noise, axis=0), DT)
    t = np.arange(20000) * DT
    known = (np.sin(2 * np.pi * 2.0 * t) + np.sin(2 * np.pi * 11.0 * t))[:, None]
    known *= raised_cosine_fade(t.size, DT, 2.0)[:, None]
    target = lfilter(b, a, known, axis=0)
    drive = pseudoinverse_drive(target, DT, frf.frequencies, frf.response(), 0.01, BAND)
    middle = slice(3000, -3000)
    # 2 % of the drive's peak: the FRF's leakage bias (the plant needs no cutoff here)
    assert_allclose(drive[middle], known[middle], atol=0.02 * np.abs(known).max())
