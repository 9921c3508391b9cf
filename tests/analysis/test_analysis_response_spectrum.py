"""Response spectra (ehst.analysis.response_spectrum) against closed-form oscillator responses."""

import math

import numpy as np
import pytest
from eqsig.sdof import pseudo_response_spectra

from ehst.analysis.response_spectrum import (
    band_check,
    octave_frequencies,
    pseudo_acceleration_spectrum,
    response_spectra,
)

DT = 5e-4  # s, the paper loop's sample step


def ramped_sine(frequency, amplitude=1.0, ramp=10.0, hold=30.0, dt=DT):
    """amplitude sin(2 pi f t), its envelope raised by a C1 smoothstep over ``ramp`` s."""
    t = np.arange(0.0, ramp + hold, dt)
    x = np.minimum(t / ramp, 1.0)
    return amplitude * x * x * (3.0 - 2.0 * x) * np.sin(2.0 * math.pi * frequency * t)


def test_sine_at_the_oscillator_frequency_gives_amplitude_over_two_zeta():
    # started at rest, the resonant response grows as (1 - exp(-zeta w t)) towards the
    # steady amplitude A / (2 zeta w^2) without overshoot: after 40 s at 5 Hz, zeta w t = 63,
    # and 400 samples per cycle catch the peak to 1 - cos(pi/400) = 3e-5
    t = np.arange(0.0, 40.0, DT)
    for zeta in (0.02, 0.05, 0.2):
        psa = pseudo_acceleration_spectrum(0.7 * np.sin(2 * math.pi * 5.0 * t), DT, [5.0], zeta)
        assert psa[0] == pytest.approx(0.7 / (2 * zeta), rel=1e-4)


@pytest.mark.parametrize("f_osc", [2.5, 10.0, 20.0])
def test_sine_off_resonance_gives_the_steady_magnification(f_osc):
    # steady state of u'' + 2 zeta w u' + w^2 u = -A sin(W t): w^2 |u| = A / |1 - r^2 + 2 i
    # zeta r|, r = W / w; the slow ramp leaves a free-vibration transient below 0.2 %
    zeta, r = 0.05, 5.0 / f_osc
    expected = 1.0 / math.hypot(1.0 - r * r, 2.0 * zeta * r)
    psa = pseudo_acceleration_spectrum(ramped_sine(5.0), DT, [f_osc], zeta)
    assert psa[0] == pytest.approx(expected, rel=2e-3)


def test_matches_eqsig_nigam_jennings_loop():
    # the lfilter form is the same recursion as eqsig's own loop, to rounding
    rng = np.random.default_rng(3)
    acc = rng.standard_normal(4000)
    acc[0] = 0.0  # eqsig starts the oscillator at rest *at* the first sample
    f = octave_frequencies(1.0, 33.0)
    ours = pseudo_acceleration_spectrum(acc, DT, f, 0.05)
    _, _, theirs = pseudo_response_spectra(acc, DT, 1.0 / f, 0.05)
    # eqsig writes 2 pi as 6.2831853 (relative error 1e-8)
    np.testing.assert_allclose(ours, theirs, rtol=1e-6)


def test_octave_frequencies_are_twelfth_octaves_anchored_at_one_hertz():
    f = octave_frequencies(1.0, 33.0)
    assert f.size == 61 and f[0] == 1.0 and f[-1] == pytest.approx(32.0)
    np.testing.assert_allclose(f[1:] / f[:-1], 2 ** (1 / 12))
    g = octave_frequencies(1.5, 10.0)
    assert set(np.round(g, 9)) <= set(np.round(f, 9)) and g[0] >= 1.5 and g[-1] <= 10.0


def test_perfect_response_gives_trs_equal_to_rrs_and_passes():
    rng = np.random.default_rng(4)
    acc = np.convolve(rng.standard_normal(20000), np.ones(20) / 20, mode="same")
    out = response_spectra(acc, acc.copy(), DT, octave_frequencies(1, 33))
    assert out["trs"] == out["rrs"]
    assert out["passed"] and out["max_pct"] == 0.0 and out["min_pct"] == 0.0


@pytest.mark.parametrize("gain, passed", [(1.29, True), (1.31, False), (0.91, True),
                                          (0.89, False)])
def test_band_check_edges(gain, passed):
    rrs = np.array([1.0, 2.0, 3.0])
    trs = rrs * np.array([1.0, gain, 1.05])
    check = band_check(rrs, trs, (-10.0, 30.0))
    assert check["passed"] is passed
    assert check["worst_pct"] == pytest.approx(100 * (gain - 1))
    assert check["worst_index"] == 1


def test_band_check_worst_is_measured_against_each_side():
    # -9 % uses 90 % of the lower side, +25 % only 83 % of the upper: -9 is the worst
    check = band_check(np.ones(2), np.array([0.91, 1.25]), (-10.0, 30.0))
    assert check["worst_pct"] == pytest.approx(-9.0) and check["passed"]


def test_spectrum_scales_with_the_record():
    acc = ramped_sine(3.0, ramp=2.0, hold=3.0)
    f = octave_frequencies(1, 33)
    np.testing.assert_allclose(pseudo_acceleration_spectrum(2.5 * acc, DT, f),
                               2.5 * pseudo_acceleration_spectrum(acc, DT, f), rtol=1e-10)


@pytest.mark.parametrize("damping", [0.0, 1.0, -0.05, 1.5])
def test_damping_outside_zero_one_is_refused(damping):
    with pytest.raises(ValueError, match="damping"):
        pseudo_acceleration_spectrum(np.zeros(10), DT, [1.0], damping)


@pytest.mark.parametrize("band", [(33.0, 1.0), (5.0, 5.0), (0.0, 10.0)])
def test_band_with_min_not_below_max_is_refused(band):
    with pytest.raises(ValueError, match="band"):
        octave_frequencies(*band)


def test_frequency_above_nyquist_is_refused():
    with pytest.raises(ValueError, match="Nyquist"):
        pseudo_acceleration_spectrum(np.zeros(10), 0.02, [30.0])
