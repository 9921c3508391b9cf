"""Reference signals: exact derivatives, RMS and band, fade, validation."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import cumulative_simpson

from ehst.control.reference import ReferenceParameters, make_reference, smoothstep7
from ehst.control.validation import ReferenceSignalError

DATA = "tests/data/elcentro-1940/"


def _sample(ref, t):
    return np.array([np.stack(ref.at(ti)) for ti in t])  # (n, 4, 6)


CASES = {
    "random": dict(signal="random", period=10.0, fade=0.5, duration=4.0),
    "sine": dict(signal="sine", amplitude=2e-3, frequency=3.0, dofs=("Z", "Rx"), fade=0.3,
                 duration=3.0),
    "sweep": dict(signal="sweep", amplitude=1e-3, f_start=1.0, f_stop=8.0, sweep_rate=60.0,
                  fade=0.5),
    "record": dict(signal="record", record_x=DATA + "RSN6_IMPVALL.I_I-ELC180-hor1.AT2",
                   scale=0.5, lead_in=1.0, tail=1.0, fade=0.5, duration=4.0),
}


@pytest.mark.parametrize("name", list(CASES), ids=list(CASES))
def test_derivatives_are_consistent(name):
    ref = make_reference(**CASES[name])
    t = np.arange(0.0, 2.0, 1e-4)  # covers the fade-in and, for sine/sweep, more
    x = _sample(ref, t)
    for order in range(3):  # integrate derivative order+1 and compare with order
        integral = cumulative_simpson(x[:, order + 1], x=t, axis=0, initial=0.0)
        expected = x[:, order] - x[0, order]
        # Simpson's error ~ T h^4 max|d4f| / 180: with h = 0.1 ms and content below
        # ~30 Hz (w h < 0.02) it is below 1e-7 of the signal's range; 1e-6 leaves margin
        scale = np.abs(x[:, order]).max() + 1e-30
        assert_allclose(integral, expected, rtol=0, atol=1e-6 * scale)


def test_random_rms_band_and_flat_spectrum():
    ref = make_reference(signal="random", period=10.0, fade=0.0, f_min=0.5, f_max=10.0,
                         rms=1e-3)
    t = np.arange(1000) * 0.01  # one period at 100 Hz: no aliasing of sums below 20 Hz
    x = _sample(ref, t)[:, 0, :]
    assert_allclose(np.sqrt(np.mean(x[:, :3] ** 2, axis=0)), 1e-3, rtol=1e-10)
    assert_allclose(x[:, 3:], 0.0)  # rotations do not move
    spectrum = np.abs(np.fft.rfft(x[:, 0])) * 2 / t.size  # single-sided amplitude
    freqs = np.fft.rfftfreq(t.size, 0.01)
    band = (freqs >= 0.5 - 1e-9) & (freqs <= 10.0 + 1e-9)
    n = band.sum()  # 96 lines at 0.1 Hz spacing, each of amplitude rms sqrt(2/n)
    assert n == 96
    assert_allclose(spectrum[band], 1e-3 * math.sqrt(2 / n), rtol=1e-9)
    assert np.all(spectrum[~band] < 1e-12)


def test_random_is_gaussian_and_independent_per_dof():
    ref = make_reference(signal="random", fade=0.0)  # default: 991 lines, 100 s period
    t = np.arange(0.0, 100.0, 0.02)  # one period
    x = _sample(ref, t)[:, 0, :3]
    z = x / x.std(axis=0)
    kurtosis = np.mean(z**4, axis=0)
    # Gaussian: 3 (a sine: 1.5). Over phase draws, the kurtosis of a 991-line multisine
    # spreads with a standard deviation of 0.09 (measured with an independent FFT
    # synthesis over 300 seeds): 0.4 is more than 4 sigma
    assert_allclose(kurtosis, 3.0, atol=0.4)
    corr = np.corrcoef(x.T)
    # independent phases: correlation ~ 1/sqrt(N) = 0.03
    assert np.all(np.abs(corr[np.triu_indices(3, 1)]) < 0.15)
    same = make_reference(signal="random", fade=0.0, independent_dofs=False)
    xs = _sample(same, t[:200])[:, 0, :3]
    assert np.array_equal(xs[:, 0], xs[:, 1]) and np.array_equal(xs[:, 0], xs[:, 2])


def test_seed_reproducible_and_distinct():
    a = make_reference(seed=3).at(1.234)[0]
    b = make_reference(seed=3).at(1.234)[0]
    c = make_reference(seed=4).at(1.234)[0]
    assert np.array_equal(a, b)
    assert not np.allclose(a[:3], c[:3])


def test_sine_values_and_fade():
    ref = make_reference(signal="sine", amplitude=2e-3, frequency=2.0, fade=0.5,
                         duration=3.0, dofs=("Y",))
    pose, vel, acc, jerk = ref.at(1.1)  # inside the plateau
    w = 2 * math.pi * 2.0
    assert_allclose(pose[1], 2e-3 * math.sin(w * 1.1), rtol=1e-12)
    assert_allclose(vel[1], 2e-3 * w * math.cos(w * 1.1), rtol=1e-12)
    assert_allclose(acc[1], -2e-3 * w**2 * math.sin(w * 1.1), rtol=1e-12)
    assert_allclose(jerk[1], -2e-3 * w**3 * math.cos(w * 1.1), rtol=1e-12)
    for t in (0.0, 3.0, -1.0, 5.0):  # at rest at both ends and outside [0, duration]
        assert_allclose(np.stack(ref.at(t)), 0.0, atol=1e-18)


def test_smoothstep_values_by_hand():
    assert smoothstep7(0.5) == pytest.approx((0.5, 140 / 64, 0.0, 840 * 0.25 * (-0.25)))
    assert smoothstep7(0.0) == (0.0, 0.0, 0.0, 0.0)
    assert smoothstep7(1.0) == (1.0, 0.0, 0.0, 0.0)
    # C3 at the ends: near 0, S' ~ 140 x^3, S'' ~ 420 x^2, S''' ~ 840 x -> 0 continuously
    x = 1e-6
    assert_allclose(smoothstep7(x)[1:], [140 * x**3, 420 * x**2, 840 * x], rtol=1e-5)
    assert_allclose(smoothstep7(1 - x)[1:], [140 * x**3, -420 * x**2, 840 * x], rtol=1e-5)


def test_sweep_frequency_follows_the_octave_law():
    ref = make_reference(signal="sweep", amplitude=1e-3, f_start=1.0, f_stop=8.0,
                         sweep_rate=60.0, fade=0.2)
    assert ref.duration == pytest.approx(3.0)  # three octaves at one octave per second
    for t in (0.5, 1.3, 2.2):
        pose, vel = (v[0] for v in ref.at(t)[:2])
        # pose = a sin(phi), vel = a cos(phi) phi': |phi'| = |vel| / sqrt(a^2 - pose^2)
        rate = abs(vel) / math.sqrt(1e-6 - pose**2)
        assert_allclose(rate, 2 * math.pi * 2.0**t, rtol=1e-8)


def test_record_reference_follows_the_record():
    ref = make_reference(signal="record", record_z=DATA + "RSN6_IMPVALL.I_I-ELC-UP.AT2",
                         lead_in=2.0, tail=3.0, fade=0.5)
    assert ref.duration == pytest.approx(2.0 + 5378 * 0.01 + 3.0, abs=0.011)
    assert ref.peak_stroke.shape == (6,)
    assert ref.peak_stroke[2] > 0 and np.all(ref.peak_stroke[[0, 1, 3, 4, 5]] == 0)
    half = make_reference(signal="record", record_z=DATA + "RSN6_IMPVALL.I_I-ELC-UP.AT2",
                          lead_in=2.0, tail=3.0, fade=0.5, scale=0.5)
    assert_allclose(half.peak_stroke, 0.5 * ref.peak_stroke, rtol=1e-12)


@pytest.mark.parametrize("kwargs,match", [
    (dict(f_min=10.0, f_max=1.0), "'f_max'"),
    (dict(rms=0.0), "'rms'"),
    (dict(rms=-1e-3), "'rms'"),
    (dict(signal="chirp"), "'signal'"),
    (dict(dofs=("X", "Q")), "'dofs'"),
    (dict(dofs=()), "'dofs'"),
    (dict(fade=-1.0), "'fade'"),
    (dict(fade=1.0, duration=1.5), "'duration'"),
    (dict(period=0.05), "'period'"),
    (dict(seed=-1), "'seed'"),
    (dict(signal="sine", frequency=0.0), "'frequency'"),
    (dict(signal="sweep", f_start=2.0, f_stop=2.0), "'f_stop'"),
    (dict(signal="sweep", sweep_rate=0.0), "'sweep_rate'"),
    (dict(signal="sweep", duration=1e4), "'duration'"),
    (dict(signal="record"), "record_x"),
    (dict(signal="record", record_x=DATA + "RSN6_IMPVALL.I_I-ELC-UP.AT2", scale=-1.0),
     "'scale'"),
], ids=["band", "rms0", "rms-", "signal", "dof", "nodof", "fade", "duration", "period",
        "seed", "freq", "sweep-equal", "rate", "sweep-long", "no-file", "scale"])
def test_parameter_errors(kwargs, match):
    with pytest.raises(ReferenceSignalError, match=match):
        make_reference(**kwargs)


def test_error_message_gives_the_allowed_range():
    with pytest.raises(ValueError, match=r"'rms' = 0.0 is out of range: expected .*\(0, inf\)"):
        ReferenceParameters(rms=0.0)


def test_random_rms_over_the_run_equals_the_parameter_fades_included():
    # with a duration, each DOF is scaled so the RMS a run of that length measures (sampled
    # at the 0.5-ms scenario step, 0.5-s fades included) is `rms`; the normalisation samples
    # every 2 ms, so the two sampled RMS values agree to ~1e-4: allow 1e-3
    ref = make_reference(duration=10.0, fade=0.5, rms=0.881e-3)
    times = np.arange(0.0, 10.0 + 2.5e-4, 5e-4)
    pose = np.array([ref.at(t)[0] for t in times])
    assert_allclose(np.sqrt(np.mean(pose[:, :3] ** 2, axis=0)), 0.881e-3, rtol=1e-3)
    assert np.all(pose[:, 3:] == 0.0)
