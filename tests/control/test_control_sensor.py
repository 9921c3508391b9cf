"""The sensor chain against closed forms and measured statistics."""

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from ehst.control.sensor import (
    SensorParameters,
    faulty_reading,
    healthy_reading,
    noise_rms_tolerance,
    quantise,
    white_noise,
)
from ehst.control.validation import ControlParameterError

RMS = np.array([1e-5, 2e-4, 0.05])  # m, m/s, m/s^2
STEPS = 2000  # samples per channel: 16000 per quantity over the 8 channels


@pytest.fixture(scope="module")
def noise():
    """(STEPS, 3, 8) noise of steps 0 .. STEPS-1, seed 42."""
    return np.stack([white_noise(42, k, RMS) for k in range(STEPS)])


def test_the_same_seed_and_step_give_the_same_draws():
    assert_array_equal(white_noise(7, 123, RMS), white_noise(7, 123, RMS))
    assert not np.any(white_noise(7, 123, RMS) == white_noise(8, 123, RMS))
    assert not np.any(white_noise(7, 123, RMS) == white_noise(7, 124, RMS))


def test_noise_rms_within_the_chi_distribution_tolerance(noise):
    samples = STEPS * 8
    # N s^2/sigma^2 ~ chi^2(N): the sample RMS has relative std 1/sqrt(2N) = 0.56 % for
    # N = 16000; the tolerance is 5 of those (2.8 %), a 6e-7 chance of a false failure
    tolerance = noise_rms_tolerance(samples)
    assert 0.02 < tolerance < 0.03
    rms = np.sqrt(np.mean(noise**2, axis=(0, 2)))
    assert_allclose(rms, RMS, rtol=tolerance)
    # zero mean: the sample mean has std sigma/sqrt(N); 5 of those
    assert np.all(np.abs(noise.mean(axis=(0, 2))) < 5 * RMS / np.sqrt(samples))


def test_noise_is_white_and_uncorrelated_across_channels(noise):
    unit = noise[:, 2, :] / RMS[2]  # (STEPS, 8) standard normal
    # lag-1 autocorrelation and channel cross-correlation: std 1/sqrt(N) each, 5 sigma
    bound = 5 / np.sqrt(STEPS)
    for ch in range(8):
        lag1 = np.mean(unit[1:, ch] * unit[:-1, ch])
        assert abs(lag1) < bound
    corr = np.corrcoef(unit.T) - np.eye(8)
    assert np.abs(corr).max() < bound
    # neighbouring steps are not shifted copies of one stream (non-overlapping counters)
    assert not np.isin(noise[1].ravel(), noise[0].ravel()).any()


def test_quantisation_error_is_bounded_by_half_an_lsb():
    rng = np.random.default_rng(1)
    values = rng.uniform(-0.05, 0.05, (3, 10000))
    lsb = np.array([1e-6, 1e-4, 0.0])
    q = quantise(values, lsb)
    err = q - values
    assert np.all(np.abs(err[0]) <= 0.5e-6 * (1 + 1e-9))
    assert np.all(np.abs(err[1]) <= 0.5e-4 * (1 + 1e-9))
    assert_array_equal(q[2], values[2])  # lsb 0: not quantised
    # every reading is a whole number of steps (to the rounding of the product)
    assert_allclose(q[0] / 1e-6, np.round(q[0] / 1e-6), atol=1e-6)
    # the error of a fine uniform input is uniform on [-lsb/2, lsb/2]: RMS lsb/sqrt(12)
    assert_allclose(np.sqrt(np.mean(err[1] ** 2)), 1e-4 / np.sqrt(12), rtol=0.05)


def test_bias_is_added_exactly():
    true = np.arange(24.0).reshape(3, 8) * 1e-3
    bias = np.array([2e-4, -1e-3, 0.3])
    out = healthy_reading(true, np.zeros((3, 8)), bias, np.zeros(3))
    assert_array_equal(out, true + bias[:, None])


def test_drop_reads_zero_and_freeze_holds_on_one_channel_only():
    reading = np.arange(1.0, 25.0).reshape(3, 8)
    dropped = faulty_reading(reading, 3, "drop")
    assert_array_equal(dropped[:, 2], 0.0)
    assert_array_equal(np.delete(dropped, 2, axis=1), np.delete(reading, 2, axis=1))
    held = np.array([-1.0, -2.0, -3.0])
    frozen = faulty_reading(reading, 8, "freeze", held)
    assert_array_equal(frozen[:, 7], held)
    assert_array_equal(frozen[:, :7], reading[:, :7])
    assert_array_equal(faulty_reading(reading, 0, "drop"), reading)


def test_fault_activation_time():
    p = SensorParameters(fault_channel=2, fault_kind="freeze", fault_time=0.5)
    assert not p.fault_active(0.4995) and p.fault_active(0.5) and p.fault_active(1.0)
    assert not SensorParameters(fault_channel=2, fault_time=0.0).fault_active(1.0)  # "none"
    assert_array_equal(p.per_quantity("bias"), 0.0)


@pytest.mark.parametrize("name, value, expected", [
    ("x_noise_rms", -1e-6, "out of range"), ("a_lsb", float("nan"), "out of range"),
    ("v_bias", 1e4, "out of range"), ("fault_channel", 9, r"\[0, 8\]"),
    ("fault_kind", "stuck", "none, drop, freeze"), ("fault_time", -1.0, "out of range"),
    ("seed", -1, "integer"), ("fault_channel", 1.5, "integer")],
    ids=["negative-noise", "nan-lsb", "huge-bias", "channel-9", "kind", "negative-time",
         "negative-seed", "fractional-channel"])
def test_bad_parameters_are_refused_naming_them(name, value, expected):
    with pytest.raises(ControlParameterError, match=rf"'{name}'.*{expected}"):
        SensorParameters(**{name: value})


def test_the_full_scale_limits_each_quantity_before_quantising():
    true = np.array([[-3e-2, 1e-2, 6e-2], [0.5, -2.0, 1.0], [40.0, -39.0, 38.0]])
    fs = np.array([5e-2, 0.0, 4 * 9.80665])  # stroke +-50 mm, velocity unlimited, +-4 g
    lsb = np.array([0.0, 0.0, 8 * 9.80665 / 2**16])  # a 16-bit ADC over +-4 g
    out = healthy_reading(true, np.zeros((3, 3)), np.zeros(3), lsb, fs)
    assert_array_equal(out[0], [-3e-2, 1e-2, 5e-2])  # only the stroke beyond 50 mm is cut
    assert_array_equal(out[1], true[1])
    assert out[2, 0] == pytest.approx(4 * 9.80665) and out[2, 1] == pytest.approx(-39.0,
                                                                                  abs=lsb[2])
    # without a full scale (the default), nothing is limited
    assert_array_equal(healthy_reading(true, np.zeros((3, 3)), np.zeros(3), np.zeros(3)), true)


def test_a_negative_full_scale_is_refused_naming_it():
    with pytest.raises(ControlParameterError, match="'a_full_scale'.*out of range"):
        SensorParameters(a_full_scale=-1.0)
