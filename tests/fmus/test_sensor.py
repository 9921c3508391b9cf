"""Sensor standalone under fmpy: pass-through, bias, LSB, noise, drop/freeze, state, refusals."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description
from fmu_harness import InitializationRefused
from numpy.testing import assert_allclose, assert_array_equal

from ehst.control.sensor import noise_rms_tolerance

H = 5e-4  # s
PORTS = (("x_act", "x_meas"), ("v_act", "v_meas"), ("a_act", "a_meas"))


def _true(k):
    """(3, 8) smooth, distinct true values at step k (m, m/s, m/s^2)."""
    t = k * H
    phase = np.arange(8)[None, :] + np.array([[0.0], [0.3], [0.7]])
    scale = np.array([[1e-3], [2e-2], [1.0]])
    return scale * np.sin(2 * np.pi * 3.0 * t + phase)


def _run(fmu, steps, start=0):
    """Readings (steps, 3, 8) at steps start .. start+steps-1, stepping after each read."""
    rows = []
    for k in range(start, start + steps):
        true = _true(k)
        for (inp, _), values in zip(PORTS, true, strict=True):
            fmu.set(inp, values)
        rows.append(np.stack([fmu.get(out) for _, out in PORTS]))
        fmu.step(k * H, H)
    return np.array(rows)


def test_an_ideal_sensor_passes_the_true_values(harness):
    fmu = harness("Sensor")
    fmu.initialize()
    readings = _run(fmu, 20)
    assert_array_equal(readings, np.array([_true(k) for k in range(20)]))


def test_each_reading_depends_on_its_own_channel_only(built_fmus):
    md = read_model_description(str(built_fmus["Sensor"]))
    index = {v.name: k for k, v in enumerate(md.modelVariables)}
    for out in md.outputs:
        name = out.variable.name  # e.g. v_meas[3]
        source = name.replace("_meas", "_act")
        assert [index[d.name] for d in out.dependencies] == [index[source]], name


def test_bias_is_exact_and_quantisation_error_at_most_half_an_lsb(harness):
    fmu = harness("Sensor")
    fmu.initialize(x_bias=1e-4, v_bias=-2e-3, a_bias=0.25, x_lsb=2e-6, a_lsb=0.01)
    readings = _run(fmu, 200)
    true = np.array([_true(k) for k in range(200)])
    biased = true + np.array([1e-4, -2e-3, 0.25])[None, :, None]
    assert_array_equal(readings[:, 1], biased[:, 1])  # velocity: bias only, not quantised
    # half an LSB, plus the rounding of the product lsb * n (a few ulp of the reading)
    assert np.all(np.abs(readings[:, 0] - biased[:, 0]) <= 1e-6 * (1 + 1e-9))
    assert np.all(np.abs(readings[:, 2] - biased[:, 2]) <= 0.005 * (1 + 1e-9))
    assert_allclose(readings[:, 2] / 0.01, np.round(readings[:, 2] / 0.01), atol=1e-9)


def test_noise_has_its_rms_and_the_same_seed_repeats_it(harness):
    rms = np.array([5e-6, 1e-4, 0.03])
    settings = dict(x_noise_rms=rms[0], v_noise_rms=rms[1], a_noise_rms=rms[2], seed=11)
    first, again, other = harness("Sensor", "a"), harness("Sensor", "b"), harness("Sensor", "c")
    first.initialize(**settings)
    again.initialize(**settings)
    other.initialize(**{**settings, "seed": 12})
    steps = 1000
    true = np.array([_true(k) for k in range(steps)])
    noise = _run(first, steps) - true
    assert_array_equal(_run(again, steps) - true, noise)
    assert not np.any(_run(other, steps) - true == noise)
    # the sample RMS of N = 8000 draws per quantity: relative std 1/sqrt(2N), 5 of them
    assert_allclose(np.sqrt(np.mean(noise**2, axis=(0, 2))), rms,
                    rtol=noise_rms_tolerance(8 * steps))


@pytest.mark.parametrize("kind", ["drop", "freeze"])
def test_a_failed_channel_drops_or_freezes_from_its_fault_time(harness, kind):
    fmu = harness("Sensor")
    fmu.initialize(fault_channel=3, fault_kind=kind, fault_time=0.01, a_noise_rms=0.01,
                   seed=5)
    readings = _run(fmu, 60)
    failed_from = 20  # t = 20 * 0.5 ms = 10 ms is the first reading of the failed channel
    channel = readings[:, :, 2]
    expected = 0.0 if kind == "drop" else channel[failed_from - 1]
    assert_array_equal(channel[failed_from:], np.broadcast_to(expected, channel[20:].shape))
    assert np.all(channel[:failed_from, 0] == [_true(k)[0, 2] for k in range(failed_from)])
    # the other channels go on measuring (with noise on the acceleration)
    assert np.ptp(readings[failed_from:, 0, 3]) > 0 and np.ptp(readings[failed_from:, 2, 2]) \
        == 0.0


def test_a_channel_failed_from_the_start_freezes_at_its_first_reading(harness):
    fmu = harness("Sensor")
    fmu.initialize(fault_channel=8, fault_kind="freeze", fault_time=0.0)
    readings = _run(fmu, 10)
    assert_array_equal(readings[:, :, 7], np.broadcast_to(_true(0)[:, 7], (10, 3)))


def test_save_step_restore_step_is_bit_identical(harness):
    fmu = harness("Sensor")
    fmu.initialize(x_noise_rms=1e-6, v_noise_rms=1e-4, a_noise_rms=0.02, x_lsb=1e-6,
                   fault_channel=2, fault_kind="freeze", fault_time=0.006, seed=3)
    _run(fmu, 8)
    state = fmu.fmu.getFMUstate()
    blob = fmu.fmu.serializeFMUstate(state)
    first = _run(fmu, 10, start=8)  # crosses the fault time (step 12)
    fmu.fmu.setFMUstate(state)
    assert_array_equal(_run(fmu, 10, start=8), first)
    fmu.fmu.freeFMUstate(state)
    fresh = harness("Sensor", "fresh")
    fresh.initialize(x_noise_rms=1e-6, v_noise_rms=1e-4, a_noise_rms=0.02, x_lsb=1e-6,
                     fault_channel=2, fault_kind="freeze", fault_time=0.006, seed=3)
    fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(blob))
    assert_array_equal(_run(fresh, 10, start=8), first)


@pytest.mark.parametrize("name, value, expected", [
    ("fault_kind", "stuck", "expected one of none, drop, freeze"),
    ("x_noise_rms", -1e-6, "out of range"), ("fault_channel", 9, r"\[0, 8\]"),
    ("a_lsb", float("nan"), "out of range")],
    ids=["kind", "negative-noise", "channel-9", "nan-lsb"])
def test_a_bad_parameter_is_refused_naming_it(harness, name, value, expected):
    fmu = harness("Sensor")
    with pytest.raises(InitializationRefused, match=rf"'{name}'.*{expected}"):
        fmu.initialize(**{name: value})


def test_the_full_scale_limits_the_reading_of_its_quantity_only(harness):
    fmu = harness("Sensor")
    fmu.initialize(a_full_scale=0.5, x_full_scale=5e-4)
    readings = _run(fmu, 200)
    true = np.array([_true(k) for k in range(200)])
    assert_array_equal(readings[:, 0], np.clip(true[:, 0], -5e-4, 5e-4))
    assert_array_equal(readings[:, 1], true[:, 1])
    assert_array_equal(readings[:, 2], np.clip(true[:, 2], -0.5, 0.5))
    assert np.any(np.abs(true[:, 2]) > 0.5)  # the clip did act
